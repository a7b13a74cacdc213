"""The master algorithm: initialization, the variable communication step, stepping.

What is connected comes from the :class:`~orchestrator.scenario.System`; in which
order the FMUs are stepped within a step from its coupling scheme
(:mod:`orchestrator.coupling`); what is read where from the value layout
(:mod:`orchestrator.layout`); the live instances from an
:class:`~orchestrator.execution.Execution`; what is recorded from the observers
(:mod:`orchestrator.observers`).

Coupling
--------
Every FMU follows the conventions of :mod:`teleopmodels.fmi`: inputs set before
``doStep(t, h)`` are held over the step, and afterwards the outputs are the values
at ``t + h``. A step is the scheme's sequence of *stages*; in a stage every FMU gets
its connected inputs from the current values, then every FMU of the stage is
stepped, then their outputs are read.

Time and steps
--------------
Time is an integer tick count (:mod:`teleopmodels.timebase`). The next communication
point is the next point of the nominal grid ``start + n step``, or, if earlier, the
first tick at or after the smallest ``next_event_time`` output of any FMU (when
``variable_step`` is on), or the stop time. A step shorter than ``min_step`` is
lengthened to ``min_step`` (so an event closer than that is passed, not hit).

Initialization
--------------
All FMUs are instantiated, their parameters set, and they enter initialization
mode. The stages are then swept (inputs set, outputs read, in stage order) until
no value changes, at most 10 times; then every FMU exits initialization mode, in
stage order, and every output is read once more.

The run, and its end
--------------------
Observers see the start values, every step, and the end (:mod:`.observers`). A run
ends at its stop time (every FMU gets ``fmi2Terminate``); when an FMU ends its own
simulation (a step returns fmi2Discard and the FMU reports ``fmi2Terminated``), at the
communication point before that step, a normal end too (:class:`ModelTerminated`,
``RunStats.ended_by``): the whole system stops there, since the others' outputs past
it would mix times and the model that ended defines the experiment's end; at a failed FMU call
(:class:`~orchestrator.slave.SlaveError`), or after :meth:`MasterAlgorithm.request_stop`
(a signal): the step in progress is finished, then :class:`RunInterrupted` is raised.
Either way every observer's ``on_end`` runs first, and the instances are freed.
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from teleopmodels.timebase import to_seconds

from . import coupling, loops
from .execution import Execution, settable
from .layout import ValueLayout
from .live_inputs import InputSource
from .loops import ModelTerminated
from .observers import Observer
from .scenario import System

LOG = logging.getLogger("orchestrator")
MAX_INIT_SWEEPS = 10


class RunInterrupted(RuntimeError):
    """The run was asked to stop (a signal) before its stop time; ``signal`` is the
    signal's number (0 if none)."""

    def __init__(self, message: str, signal: int = 0) -> None:
        super().__init__(message)
        self.signal = signal


@dataclass
class RunStats:
    """What a run did: steps taken, wall time (s: set-up, stepping and the observers),
    the tick reached, and (profiled runs) the time spent inside each instance's FMI
    calls (s)."""

    steps: int
    wall_time: float
    stop_ticks: int
    fmu_time: dict[str, float] | None = None
    #: The FMU that ended the run by ending its own simulation, if one did.
    ended_by: "ModelTerminated | None" = None
    #: Wall time (s) of the stepping loop alone: the FMI calls, the loop, the observers'
    #: blocks; not instantiation, initialization or termination.
    loop_time: float = 0.0
    #: A paced run's lag and achieved factor (:func:`.loops.pacing.summary`; None: unpaced).
    realtime: dict | None = None


def _timed(fn, name: str, totals: dict[str, float]):
    """``fn`` with the wall time of each call added to ``totals[name]`` (profiling)."""
    clock = time.perf_counter

    def call(*args):
        t0 = clock()
        status = fn(*args)
        totals[name] += clock() - t0
        return status
    return call


class MasterAlgorithm:
    """Runs a :class:`System` with ``observers``, stepped by the loop ``loop``
    (:data:`orchestrator.loops.LOOPS`; ``auto`` picks ``native`` where it can be built);
    ``profile`` times every FMI call of the step loop per instance (slower: for
    ``bench``); ``dry`` steps with FMI calls that do nothing (the loop's own cost, for
    ``bench``: the FMUs are instantiated and initialized, never stepped); ``pace`` paces
    the run to the wall clock (:mod:`.loops.pacing`); ``inputs`` sets unconnected
    inputs between steps (:mod:`.live_inputs`), each change applied handed to
    ``applied(ticks, changes)``; ``handover`` (s) is the longest wall time between two
    hand-overs of rows to the observers."""

    def __init__(self, system: System, observers: Sequence[Observer] = (), profile: bool = False,
                 loop: str = "auto", dry: bool = False, pace: loops.Pace | None = None,
                 inputs: InputSource | None = None,
                 applied: Callable[[int, list[tuple[str, float]]], None] | None = None,
                 handover: float = loops.HANDOVER_SECONDS) -> None:
        self.system = system
        self.observers = list(observers)
        self.profile, self.dry = profile, dry
        self.stages = coupling.stages(system)
        self.layout = ValueLayout.of(system, [name for obs in self.observers for name in obs.needs])
        #: the loop that steps the run: ``python`` or ``native``
        self.loop = loops.choose(loop)
        ex = system.experiment
        self._stepping = loops.Stepping(ex.start, ex.stop, ex.step, ex.min_step,
                                        self.layout.events if ex.variable_step else [], ticks=ex.start, pace=pace,
                                        handover=handover)
        self._signal = 0
        self._rtf: float | None = None  # a real-time factor asked for, taken at the next point
        self.inputs, self._applied = inputs, applied
        for name in sorted(inputs.names()) if inputs is not None else ():
            settable(system, name)  # an input it cannot set is refused before the run
        if inputs is not None and hasattr(inputs, "wake"):
            inputs.wake = self._stepping.pause_at

    @property
    def ticks(self) -> int:
        """The tick reached so far (kept when a run fails)."""
        return self._stepping.ticks

    @property
    def steps(self) -> int:
        """The steps taken so far (kept when a run fails)."""
        return self._stepping.steps

    def realtime(self) -> dict | None:
        """A paced run's lag and achieved factor so far (None: unpaced)."""
        pace = self._stepping.pace
        return None if pace is None else loops.pacing.summary(pace, self.system.experiment.start, self.ticks)

    def request_rtf(self, rtf: float) -> None:
        """Pace at ``rtf`` from the next communication point on (a paced run with an
        input source, which takes it there: a live run; safe from another thread)."""
        if self._stepping.pace is None or self.inputs is None:
            raise ValueError("only a paced run with inputs changes its real-time factor while it runs")
        loops.pacing.Pace.of(rtf)  # the same check, here, in the caller's thread
        self._rtf = rtf
        self._stepping.pause_at.value = 0

    def request_stop(self, signal: int = 0) -> None:
        """End the run after the step in progress (safe from a signal handler; the
        signal's number goes into the :class:`RunInterrupted` raised)."""
        self._stepping.halt.value = 1
        self._signal = signal
        if self.inputs is not None and hasattr(self.inputs, "release"):
            self.inputs.release()  # a run held by its inputs (paused) steps on to its end

    def _stage_plan(self, execution: Execution, fmu_time: dict[str, float] | None = None):
        """Per stage: the input fills, the casts into the typed input buffers, the raw
        FMI calls of the hot loop, and the casts out of the typed output buffers (each
        call timed per instance into ``fmu_time`` when it is given)."""
        plan = []
        for stage in self.stages:
            fills = [execution.fills[n] for n in stage if len(execution.fills[n][1])]
            casts_in, sets, steps, gets, casts_out = [], [], [], [], []
            for n in stage:
                slave = execution.slaves[n]
                set_calls, (step_fn, comp), get_calls = slave.calls()
                if fmu_time is not None:
                    fmu_time.setdefault(n, 0.0)
                    set_calls = [(_timed(fn, n, fmu_time), *rest) for fn, *rest in set_calls]
                    get_calls = [(_timed(fn, n, fmu_time), *rest) for fn, *rest in get_calls]
                    step_fn = _timed(step_fn, n, fmu_time)
                for fn, args, name, cast in set_calls:
                    sets.append((fn, args, name, slave))
                    if cast is not None:
                        casts_in.append(cast)
                steps.append((step_fn, comp, slave))
                for fn, args, name, cast in get_calls:
                    gets.append((fn, args, name, slave))
                    if cast is not None:
                        casts_out.append(cast)
            plan.append((stage, fills, casts_in, sets, steps, gets, casts_out))
        return plan

    def _step(self, execution: Execution, plan, block: loops.Block, fmu_time: dict | None) -> None:
        """Step to the stop time (or a halt), pausing where inputs are due to set them."""
        stepping = self._stepping
        while True:
            if self.inputs is not None:
                self._take_inputs(execution)
            loops.run(self.loop, plan, execution.values, stepping, block, fmu_time)
            if self.inputs is None or stepping.ticks >= stepping.stop or stepping.halt.value:
                return

    def _take_inputs(self, execution: Execution) -> None:
        """Set the inputs due at the point reached, and when the loop pauses next. A
        source may hold the run (a person pressed Pause): the wall time it held it is
        not the paced run's lag (:func:`.loops.pacing.held`)."""
        t0 = time.monotonic()
        changes = self.inputs.take(self.ticks)
        pace = self._stepping.pace
        if pace is not None:
            loops.pacing.held(pace, time.monotonic() - t0)
            rtf, self._rtf = self._rtf, None
            if rtf is not None:
                loops.pacing.retime(pace, self.system.experiment.start, self.ticks, rtf)
        for name, value in changes:
            execution.set(name, value)
        if changes and self._applied is not None:
            self._applied(self.ticks, changes)
        pause = self._stepping.pause_at
        pause.value = loops.NEVER
        due = self.inputs.due()  # after NEVER: a change pushed meanwhile lowers it again
        if self._rtf is not None:  # a factor asked for meanwhile: at the next point
            due = 0
        if due != loops.NEVER:
            pause.value = due

    def _initialize(self, execution: Execution) -> None:
        slaves, values = execution.slaves, execution.values
        for s in slaves.values():
            s.enter_initialization_mode()
        previous = None
        for _ in range(MAX_INIT_SWEEPS):
            for stage in self.stages:
                for n in stage:
                    buf, idx = execution.fills[n]
                    values.take(idx, out=buf, mode="clip")
                    slaves[n].set_inputs()
                for n in stage:
                    slaves[n].get_outputs()
            raw = self.layout.raw  # a 64-bit integer's entry is its bytes, which no float comparison sees whole
            if previous is not None and np.array_equal(previous, values, equal_nan=True) and \
                    np.array_equal(previous.view(np.int64)[raw], values.view(np.int64)[raw]):
                break
            previous = values.copy()
        else:
            LOG.warning("initial values still changed after %d sweeps", MAX_INIT_SWEEPS)
        for stage in self.stages:
            for n in stage:
                slaves[n].exit_initialization_mode()
        for s in slaves.values():
            s.get_outputs()

    def run(self) -> RunStats:
        ex = self.system.experiment
        wall0 = time.perf_counter()
        fmu_time: dict[str, float] | None = {} if self.profile else None
        self._stepping.ticks, self._stepping.steps = ex.start, 0
        with Execution(self.system, self.layout) as execution:
            self._initialize(execution)
            started: list[Observer] = []
            error: BaseException | None = None
            ended_by: ModelTerminated | None = None
            try:
                for obs in self.observers:
                    obs.on_start(self.layout.index, self.ticks, execution.values)
                    started.append(obs)
                timed = fmu_time if self.loop == "python" else None  # the C loop times its own calls
                block = loops.Block(len(execution.values), self.observers)
                plan = self._stage_plan(execution, timed)
                loop0 = time.perf_counter()
                try:
                    self._step(execution, loops.dry(plan) if self.dry else plan, block, fmu_time)
                except ModelTerminated as end:  # a normal end: every FMU is terminated below
                    LOG.info("%s", end)
                    ended_by = end
                loop_time = time.perf_counter() - loop0
                if self._stepping.halt.value:
                    raise RunInterrupted(f"interrupted at t = {to_seconds(self.ticks):.9g} s", self._signal)
                for s in execution.slaves.values():
                    s.terminate()
            except BaseException as exc:
                error = exc
                raise
            finally:
                failures = []
                for obs in started:  # every observer ends, even when one of them fails to
                    try:
                        obs.on_end(error)
                    except Exception as exc:  # noqa: BLE001 - raised below, after the others
                        failures.append(exc)
                if failures and error is None:
                    raise failures[0]
        return RunStats(self.steps, time.perf_counter() - wall0, self.ticks, fmu_time, ended_by, loop_time,
                        self.realtime())
