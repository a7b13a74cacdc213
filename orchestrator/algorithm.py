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
from typing import Sequence

import numpy as np

from teleopmodels.timebase import TICKS_PER_SECOND, ticks_at_or_after, to_seconds

from . import coupling
from .execution import Execution
from .layout import ValueLayout
from .observers import Observer
from .scenario import System

LOG = logging.getLogger("orchestrator")
#: The FMI 2.0 status fmi2Discard: a step not done, or (with fmi2Terminated) a model's end.
FMI2_DISCARD = 2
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


class ModelTerminated(Exception):
    """An FMU ended its own simulation: a step returned fmi2Discard and the FMU reports
    ``fmi2Terminated``. Not an error: the run ends at the communication point before
    that step (``instance``, its ``fmi2LastSuccessfulTime`` ``last_successful_time``
    (s), and the time ``t`` (s) the step started at)."""

    def __init__(self, instance: str, last_successful_time: float, t: float) -> None:
        super().__init__(f"{instance} ended its simulation (fmi2Terminated) at t = {last_successful_time:.9g} s; "
                         f"the run ends at the communication point before, t = {t:.9g} s")
        self.instance, self.last_successful_time, self.t = instance, last_successful_time, t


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
    """Runs a :class:`System` with ``observers``; ``profile`` times every FMI call of
    the step loop per instance (slower: for ``bench``)."""

    def __init__(self, system: System, observers: Sequence[Observer] = (), profile: bool = False) -> None:
        self.system = system
        self.observers = list(observers)
        self.profile = profile
        self.stages = coupling.stages(system)
        self.layout = ValueLayout.of(system, [name for obs in self.observers for name in obs.needs])
        self._halt = [False]
        self._signal = 0
        #: the tick reached and the steps taken so far (kept when a run fails)
        self.ticks, self.steps = system.experiment.start, 0

    def request_stop(self, signal: int = 0) -> None:
        """End the run after the step in progress (safe from a signal handler; the
        signal's number goes into the :class:`RunInterrupted` raised)."""
        self._halt[0] = True
        self._signal = signal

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
            if previous is not None and np.array_equal(previous, values, equal_nan=True):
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
        self.ticks, self.steps = ex.start, 0
        with Execution(self.system, self.layout) as execution:
            self._initialize(execution)
            started: list[Observer] = []
            error: BaseException | None = None
            ended_by: ModelTerminated | None = None
            try:
                for obs in self.observers:
                    obs.on_start(self.layout.index, self.ticks, execution.values)
                    started.append(obs)
                try:
                    self._step_loop(self._stage_plan(execution, fmu_time), execution.values)
                except ModelTerminated as end:  # a normal end: every FMU is terminated below
                    LOG.info("%s", end)
                    ended_by = end
                if self._halt[0]:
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
        return RunStats(self.steps, time.perf_counter() - wall0, self.ticks, fmu_time, ended_by)

    def _step_loop(self, plan, values: np.ndarray) -> None:
        ex, observers, halt = self.system.experiment, self.observers, self._halt
        take = values.take  # the method: numpy's module-level take adds a Python layer
        copyto = np.copyto
        events = self.layout.events if ex.variable_step and len(self.layout.events) else None
        start, stop, step, min_step = ex.start, ex.stop, ex.step, ex.min_step
        ticks, steps = start, 0
        last_event, event_tick = None, None
        try:
            while ticks < stop and not halt[0]:
                nxt = min(start + ((ticks - start) // step + 1) * step, stop)
                if events is not None:
                    ev = min(values[i] for i in events)
                    if ev != last_event:
                        last_event, event_tick = ev, ticks_at_or_after(ev)
                    if event_tick is not None and ticks < event_tick < nxt:
                        nxt = event_tick
                if nxt - ticks < min_step and nxt != stop:
                    nxt = min(ticks + min_step, stop)
                t, h = ticks / TICKS_PER_SECOND, (nxt - ticks) / TICKS_PER_SECOND
                for _, fills, casts_in, sets, stepping, gets, casts_out in plan:
                    for buf, idx in fills:
                        take(idx, out=buf, mode="clip")
                    for dst, src in casts_in:
                        copyto(dst, src, casting="unsafe")
                    for fn, args, name, slave in sets:
                        status = fn(*args)
                        if status > 1:
                            slave.fail(name, status, t)
                    for fn, comp, slave in stepping:
                        status = fn(comp, t, h, 1)
                        if status > 1:
                            last = slave.ended_itself() if status == FMI2_DISCARD else None
                            if last is not None:
                                raise ModelTerminated(slave.name, last, t)
                            slave.fail(f"fmi2DoStep(h = {h:.9g} s)", status, t)
                    for fn, args, name, slave in gets:
                        status = fn(*args)
                        if status > 1:
                            slave.fail(name, status, t + h)
                    for dst, src in casts_out:
                        copyto(dst, src, casting="unsafe")
                ticks = nxt
                steps += 1
                for obs in observers:
                    obs.on_step(ticks, values)
        finally:
            self.ticks, self.steps = ticks, steps
