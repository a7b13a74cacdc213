"""The master algorithm: coupling order, variable communication step, stepping.

Coupling
--------
Every FMU follows the conventions of :mod:`teleopmodels.fmi`: inputs set before
``doStep(t, h)`` are held over the step, and afterwards the outputs are the values
at ``t + h``. A step is a sequence of *stages*; in a stage every FMU gets its
connected inputs from the current values, then every FMU of the stage is stepped,
then their outputs are read.

* ``gauss-seidel`` (default): the first stage holds the FMUs without direct
  feedthrough (``ModelStructure`` says none of their outputs depends on an input:
  arms, channels, operator); they see every input as it was at ``t_k``. Then each
  FMU with direct feedthrough (controllers, environment) is a stage of its own, in
  topological order of the connections among them, and sees the values at
  ``t_{k+1}``: a controller reads its plant's outputs of the same instant, and the
  plant holds that torque over the next step. A cycle among feedthrough FMUs is
  an algebraic loop and is rejected.
* ``jacobi``: one stage with every FMU; each sees the others as they were at
  ``t_k`` (one step of lag on every connection, like libcosim's fixed-step
  algorithm).

Time and steps
--------------
Time is an integer tick count (:mod:`.timebase`). The next communication point
is the next point of the nominal grid ``start + n step``, or, if earlier, the first
tick at or after the smallest ``next_event_time`` output of any FMU (when
``variable_step`` is on), or the stop time. A step shorter than ``min_step`` is
lengthened to ``min_step`` (so an event closer than that is passed, not hit).

Initialization
--------------
All FMUs are instantiated, their parameters set, and they enter initialization
mode. The stages are then swept (inputs set, outputs read, in stage order) until
no value changes, at most 10 times; then every FMU exits initialization mode.
"""
from __future__ import annotations

import logging
import shutil
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, Sequence

import numpy as np
from fmpy import extract

from .scenario import ScenarioError, System
from .slave import Slave
from .timebase import TICKS_PER_SECOND, ticks_at_or_after, to_seconds

LOG = logging.getLogger("orchestrator")
EVENT_OUTPUT = "next_event_time"
MAX_INIT_SWEEPS = 10


class Observer(Protocol):
    """Something that watches a run: a recorder, a progress bar."""

    def on_start(self, ticks: int, values: np.ndarray) -> None: ...
    def on_step(self, ticks: int, values: np.ndarray) -> None: ...
    def on_end(self) -> None: ...


@dataclass
class RunStats:
    """What a run did: steps taken, wall time of set-up and stepping (s), stop tick,
    and (profiled runs) the time spent inside each instance's FMI calls (s)."""

    steps: int
    wall_time: float
    stop_ticks: int
    fmu_time: dict[str, float] | None = None


def coupling_order(system: System) -> list[list[str]]:
    """The stages of one step for the system's coupling scheme (see module doc)."""
    names = list(system.instances)
    if system.experiment.coupling == "jacobi":
        return [names]
    first = [n for n in names if not system.instances[n].feedthrough]
    rest = [n for n in names if system.instances[n].feedthrough]
    deps = {n: {c.source for c in system.connections if c.destination == n and c.source in rest and c.source != n}
            for n in rest}
    stages: list[list[str]] = [first] if first else []
    while deps:
        ready = [n for n in rest if n in deps and not deps[n]]
        if not ready:
            loop = " -> ".join(sorted(deps))
            raise ScenarioError(system.file, "$.connections",
                                f"algebraic loop among direct-feedthrough FMUs: {loop}")
        for n in ready:
            stages.append([n])
            del deps[n]
            for d in deps.values():
                d.discard(n)
    return stages


def _timed(fn, name: str, totals: dict[str, float]):
    """``fn`` with the wall time of each call added to ``totals[name]`` (bench only)."""
    clock = time.perf_counter

    def call(*args):
        t0 = clock()
        status = fn(*args)
        totals[name] += clock() - t0
        return status
    return call


class MasterAlgorithm:
    """Runs a :class:`System`: instantiation, initialization, stepping, termination.

    ``values`` holds every output read from the FMUs; :attr:`columns` names its
    entries (``instance.variable``) so observers can pick what they record.
    """

    def __init__(self, system: System, observers: Sequence[Observer] = (), profile: bool = False) -> None:
        self.system = system
        self.observers = list(observers)
        self.profile = profile
        self.stages = coupling_order(system)
        reads: dict[str, list[str]] = {n: [] for n in system.instances}
        for c in system.connections:
            reads[c.source].append(c.output)
        for inst, var in system.recorded:
            reads[inst].append(var)
        for n, inst in system.instances.items():
            if EVENT_OUTPUT in inst.variables and inst.variables[EVENT_OUTPUT].causality == "output":
                reads[n].append(EVENT_OUTPUT)
        self.columns: list[str] = []
        self._read = {n: list(dict.fromkeys(v)) for n, v in reads.items()}
        for n, names in self._read.items():
            self.columns += [f"{n}.{v}" for v in names]
        self.index = {c: i for i, c in enumerate(self.columns)}
        self.events = [self.index[f"{n}.{EVENT_OUTPUT}"] for n in self._read if EVENT_OUTPUT in self._read[n]]
        self.values = np.zeros(len(self.columns))
        self._fills: dict[str, tuple[np.ndarray, np.ndarray]] = {}

    # -- set-up -------------------------------------------------------------------
    def _instantiate(self, workdir: Path) -> dict[str, Slave]:
        ex = self.system.experiment
        unzipped: dict[Path, Path] = {}
        slaves: dict[str, Slave] = {}
        offset = 0
        for name, inst in self.system.instances.items():
            if inst.fmu not in unzipped:
                unzipped[inst.fmu] = Path(extract(str(inst.fmu), str(workdir / f"{len(unzipped)}_{inst.fmu.stem}")))
            slave = Slave(name, inst.md, unzipped[inst.fmu])
            slaves[name] = slave
            slave.instantiate(to_seconds(ex.start), to_seconds(ex.stop))
            slave.set_parameters(inst.parameters)
            ins = [c for c in self.system.connections if c.destination == name]
            out_names = self._read[name]
            inputs = np.zeros(len(ins))
            slave.bind([inst.variables[c.input].valueReference for c in ins], inputs,
                       [inst.variables[v].valueReference for v in out_names],
                       self.values[offset:offset + len(out_names)])
            # where each connected input takes its value from, in the value vector
            self._fills[name] = (inputs, np.array([self.index[f"{c.source}.{c.output}"] for c in ins], dtype=np.intp))
            offset += len(out_names)
        return slaves

    def _stage_plan(self, slaves: dict[str, Slave], fmu_time: dict[str, float] | None = None):
        """Per stage: the input fills and the raw FMI calls of the hot loop (timed
        per instance into ``fmu_time`` when it is given)."""
        plan = []
        for stage in self.stages:
            fills = [self._fills[n] for n in stage if len(self._fills[n][1])]
            sets, steps, gets = [], [], []
            for n in stage:
                slave = slaves[n]
                set_call, (step_fn, comp), get_call = slave.calls()
                if fmu_time is not None:
                    fmu_time.setdefault(n, 0.0)
                    wrap = lambda c: None if c is None else (_timed(c[0], n, fmu_time), c[1])  # noqa: E731
                    set_call, get_call = wrap(set_call), wrap(get_call)
                    step_fn = _timed(step_fn, n, fmu_time)
                if set_call:
                    sets.append((*set_call, slave))
                steps.append((step_fn, comp, slave))
                if get_call:
                    gets.append((*get_call, slave))
            plan.append((stage, fills, sets, steps, gets))
        return plan

    def _initialize(self, plan, slaves: dict[str, Slave]) -> None:
        take = np.take
        previous = None
        for sweep in range(MAX_INIT_SWEEPS):
            for stage, fills, *_ in plan:
                for buf, idx in fills:
                    take(self.values, idx, out=buf, mode="clip")
                for n in stage:
                    slaves[n].set_inputs()
                for n in stage:
                    slaves[n].get_outputs()
            if previous is not None and np.array_equal(previous, self.values, equal_nan=True):
                break
            previous = self.values.copy()
        else:
            LOG.warning("initial values still changed after %d sweeps", MAX_INIT_SWEEPS)

    # -- the run ------------------------------------------------------------------
    def run(self) -> RunStats:
        ex = self.system.experiment
        workdir = Path(tempfile.mkdtemp(prefix="teleop_run_"))
        slaves: dict[str, Slave] = {}
        wall0 = time.perf_counter()
        ticks, steps, ok = ex.start, 0, False
        fmu_time: dict[str, float] | None = {} if self.profile else None
        try:
            slaves = self._instantiate(workdir)
            for s in slaves.values():
                s.enter_initialization_mode()
            self._initialize(self._stage_plan(slaves), slaves)
            for stage in self.stages:
                for n in stage:
                    slaves[n].exit_initialization_mode()
            for s in slaves.values():
                s.get_outputs()
            for obs in self.observers:
                obs.on_start(ticks, self.values)
            ticks, steps = self._step_loop(self._stage_plan(slaves, fmu_time), ex)
            wall = time.perf_counter() - wall0  # set-up and stepping; not the observers' writing
            for s in slaves.values():
                s.terminate()
            ok = True
        finally:
            for obs in self.observers:
                obs.on_end()
            for s in slaves.values():
                try:
                    s.free()
                except Exception:  # noqa: BLE001 - freeing after a failure must not mask it
                    LOG.debug("could not free %s", s.name, exc_info=not ok)
            shutil.rmtree(workdir, ignore_errors=True)
        return RunStats(steps, wall, ticks, fmu_time)

    def _step_loop(self, plan, ex) -> tuple[int, int]:
        values, observers = self.values, self.observers
        take = values.take  # the method: numpy's module-level take adds a Python layer
        events = self.events if ex.variable_step and len(self.events) else None
        start, stop, step, min_step = ex.start, ex.stop, ex.step, ex.min_step
        ticks, steps = start, 0
        last_event, event_tick = None, None
        while ticks < stop:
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
            for _, fills, sets, stepping, gets in plan:
                for buf, idx in fills:
                    take(idx, out=buf, mode="clip")
                for fn, args, slave in sets:
                    status = fn(*args)
                    if status > 1:
                        slave.fail("fmi2SetReal", status, t)
                for fn, comp, slave in stepping:
                    status = fn(comp, t, h, 1)
                    if status > 1:
                        slave.fail(f"fmi2DoStep(h = {h:.9g} s)", status, t)
                for fn, args, slave in gets:
                    status = fn(*args)
                    if status > 1:
                        slave.fail("fmi2GetReal", status, t + h)
            ticks = nxt
            steps += 1
            for obs in observers:
                obs.on_step(ticks, values)
        return ticks, steps
