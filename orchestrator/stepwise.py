"""A system stepped from Python, the way libcosim's execution is: open, initialize,
step or simulate until a time, read and set values between steps, close.

    with orchestrator.Simulation("paper_1ms", stop=10.0) as sim:
        sim.initialize()
        sim.simulate_until(2.0)
        sim.get("master_plant.q[1]")
        sim.set("master_plant.F[2]", 5.0)   # an unconnected input: held from here on
        sim.simulate_until(4.0)
        result = sim.result()               # the recording so far, as orchestrator.run gives it

The master algorithm is the run's own (:class:`~orchestrator.algorithm.MasterAlgorithm`,
either stepping loop): each ``simulate_until`` runs the loop to that time, so stepping
to grid points in any number of calls gives the communication points, and the bytes,
of one run (tested). ``set`` writes an unconnected input or a tunable parameter of an
FMU between steps; a connected input (which the master overwrites at every step) or
any other variable is refused, naming it. ``save_state`` keeps every FMU's state
(``fmi2GetFMUstate``; an FMU that cannot is refused, naming it), the value vector, the
time and the observers (recording and metrics); ``restore_state`` puts all of them back,
so stepping on from there replays the same bits.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

from teleopmodels.timebase import to_seconds

from . import enumerations, loops
from .algorithm import MasterAlgorithm
from .analysis.metrics import MetricsObserver
from .execution import Execution, settable
from .loops import pacing
from .runner import _missing_as_null, columns, table_recorder
from .scenario import ticks as to_ticks
from .variables import NUMBER_TYPES, decoded, is_fmi3


@dataclass
class SavedState:
    """What :meth:`Simulation.save_state` keeps: each FMU's state, the values, the tick
    and step count reached, and copies of the observers."""

    fmus: dict
    values: Any
    ticks: int
    steps: int
    observers: list


class Simulation:
    """A scenario (a file, a bundled name or a document; ``stop``, ``step``,
    ``parameters``, ``record``, ``realtime`` and ``strict`` as for
    :func:`orchestrator.run`) to step from Python. Paced, simulated time never runs
    ahead of the wall clock (times the factor) from the first step on."""

    def __init__(self, scenario: str | Path | Mapping, *, stop: float | None = None, step: float | None = None,
                 parameters: Mapping[str, Any] | None = None, record: Sequence[str] | None = None,
                 loop: str = "auto", realtime: float | None = None, strict: float | None = None) -> None:
        from .api import _system

        pace = pacing.asked(realtime, strict)
        self.system = _system(scenario, stop, step, parameters, record)
        recorder, self._table = table_recorder(self.system, self.system.recording.columns)
        self._metrics = MetricsObserver(self.system) if self.system.declared else None
        self._algorithm = MasterAlgorithm(self.system, [recorder, *([self._metrics] if self._metrics else [])],
                                          loop=loop, pace=pace)
        self._execution: Execution | None = None

    def __enter__(self) -> "Simulation":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def time(self) -> float:
        """The simulation time reached (s)."""
        return to_seconds(self._algorithm.ticks)

    @property
    def realtime(self) -> dict | None:
        """A paced simulation's lag and achieved factor so far (None: unpaced)."""
        return self._algorithm.realtime()

    def initialize(self) -> None:
        """Instantiate and initialize every FMU (the master's initialization sweeps)."""
        if self._execution is not None:
            raise RuntimeError("the simulation is initialized already")
        algo, ex = self._algorithm, self.system.experiment
        self._execution = Execution(self.system, algo.layout).__enter__()
        algo._stepping.ticks, algo._stepping.steps = ex.start, 0
        algo._initialize(self._execution)
        for obs in algo.observers:
            obs.on_start(algo.layout.index, algo.ticks, self._execution.values)
        self._block = loops.Block(len(self._execution.values), algo.observers)
        self._plan = algo._stage_plan(self._execution)

    def simulate_until(self, t: float) -> None:
        """Step to the time ``t`` (s; whole nanoseconds, after the time reached, at most
        the stop time)."""
        self._alive()
        algo, ex = self._algorithm, self.system.experiment
        target = to_ticks(self.system.file, "simulate_until", t)
        if not algo.ticks < target <= ex.stop:
            raise ValueError(f"simulate_until({t!r}): the time must be after {self.time:g} s and at most the stop "
                             f"time {to_seconds(ex.stop):g} s")
        algo._stepping.stop = target
        try:
            loops.run(algo.loop, self._plan, self._execution.values, algo._stepping, self._block, None)
        finally:
            algo._stepping.stop = ex.stop

    def step(self) -> None:
        """One nominal step: to the next point of the nominal grid (or the stop time)."""
        ex = self.system.experiment
        nxt = ex.start + ((self._algorithm.ticks - ex.start) // ex.step + 1) * ex.step
        self.simulate_until(to_seconds(min(nxt, ex.stop)))

    def _variable(self, name: str):
        instance, dot, variable = name.partition(".")
        inst = self.system.instances.get(instance)
        if not dot or inst is None or variable not in inst.variables:
            raise KeyError(f"'{name}' names no instance.variable of the system")
        return instance, inst.variables[variable]

    def get(self, name: str) -> float | int | bool:
        """The value of ``instance.variable`` now."""
        self._alive()
        instance, var = self._variable(name)
        index = self._algorithm.layout.index
        if name in index:
            return decoded(self._execution.values[index[name]:index[name] + 1], var.type)[0].item()
        if var.type not in NUMBER_TYPES:
            raise TypeError(f"'{name}' is a {var.type}: get reads variables of a number type")
        return self._execution.slaves[instance].read(var)

    def set(self, name: str, value: float | int | bool | str) -> None:
        """Write an unconnected input or a tunable parameter before the next step (an
        Enumeration by its item's name or value)."""
        self._alive()
        _, var = settable(self.system, name)
        if var.type == "Enumeration":
            try:
                value = enumerations.value_of(var, value)
            except ValueError as exc:
                raise ValueError(f"'{name}' {exc}") from None
        self._execution.set(name, value)

    def save_state(self) -> SavedState:
        """The state of the whole system now (see the module doc)."""
        self._alive()
        fmi3 = [n for n, inst in self.system.instances.items() if is_fmi3(inst.md)]
        if fmi3:
            raise RuntimeError(f"{', '.join(fmi3)} is an FMI 3.0 instance: saved states are FMI 2.0 only")
        cannot = [n for n, inst in self.system.instances.items() if not inst.md.coSimulation.canGetAndSetFMUstate]
        if cannot:
            raise RuntimeError(f"{', '.join(cannot)} cannot get and set its FMU state (canGetAndSetFMUstate)")
        algo = self._algorithm
        # the observers are copied with the rows they hold: the metrics sum in fixed blocks
        # of rows, and handing a part of one over now would round the sums differently
        fmus = {n: s._fmu.getFMUstate() for n, s in self._execution.slaves.items()}
        return SavedState(fmus, self._execution.values.copy(), algo._stepping.ticks, algo._stepping.steps,
                          copy.deepcopy(algo.observers))

    def restore_state(self, saved: SavedState) -> None:
        """Put the system back into ``saved`` (a state this simulation saved)."""
        self._alive()
        for n, state in saved.fmus.items():
            self._execution.slaves[n]._fmu.setFMUstate(state)
        self._execution.values[:] = saved.values
        algo = self._algorithm
        algo._stepping.ticks, algo._stepping.steps = saved.ticks, saved.steps
        observers = copy.deepcopy(saved.observers)  # the saved copies stay for another restore
        algo.observers[:] = observers
        self._block = loops.Block(len(self._execution.values), observers)
        self._table = observers[0]._writers[0]
        self._metrics = observers[1] if self._metrics is not None else None

    def result(self):
        """The recording and metrics so far, as :func:`orchestrator.run` returns them."""
        from .api import Result
        from .provenance import provenance

        if self._execution is not None:
            self._algorithm.observers[0].drain()  # the recorder's rows held: into the table now
        t, data = self._table.table()
        names = self.system.recording.columns
        metrics = None
        if self._metrics is not None and self._metrics.started:
            # from a copy: the run's own metrics keep summing in their fixed blocks of rows
            snapshot = copy.deepcopy(self._metrics)
            snapshot.drain()
            metrics = _missing_as_null(snapshot.report())
        return Result(t, list(names), data, {c.name: c.unit for c in columns(self.system, names)}, metrics,
                      provenance(self.system, ["Simulation"]), None)

    def close(self) -> None:
        """Terminate and free every FMU (also after a failure; a second call does nothing)."""
        if self._execution is None:
            return
        execution, self._execution = self._execution, None
        try:
            for s in execution.slaves.values():
                s.terminate()  # the FMU states saved are freed with their instances
            for obs in self._algorithm.observers:
                obs.on_end(None)
        finally:
            execution.__exit__(None, None, None)

    def _alive(self) -> None:
        if self._execution is None:
            raise RuntimeError("initialize() the simulation first (or it is closed)")
