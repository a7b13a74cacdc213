"""Performance metrics of a teleoperation run, accumulated at every communication
point by an observer, whatever the recording keeps.

Integrals over time use the trapezoidal rule on the communication points, so a
variable step weighs every sample by the time it covers. A window ``[a, b]`` uses
the samples with ``a <= t <= b``. The signals are read from the controllers and
plants named in the scenario's ``analysis`` section (``e[j]``, ``tau[j]``, ``W_norm``,
``omega_hat``; ``q[j]``, ``dq[j]``); see the README for each entry of ``metrics.json``.
A controller that has no adaptive estimates (no such output, or one declared
``constant``, as the PD and wave-variable laws do) gets ``null`` for their final
values and slopes: a missing value, not a zero.

*Quiet windows* are the stretches without operator force where absolute motion is
measured (an oscillation that the synchronization error does not show): from
:data:`QUIET_AFTER` s after the start or the end of a force window to the start of the
next one or the stop time, when that leaves more than a second; or the scenario's
``analysis.quiet_windows``. The *late slope* of ``omega_hat`` and ``W_norm`` is their
change per second over the last :data:`LATE` s of the run: near zero when the
adaptation has levelled off.
"""
from __future__ import annotations

from math import inf, sqrt
from typing import Mapping

import numpy as np

from teleopmodels.timebase import to_seconds

from ..observers.blocks import FixedBlocks
from .contact import ContactMeter, OperatorMeter
from .energy import EnergyMeter, GravityModel, tip
from .accumulators import Slope, Threshold, TotalVariation, WindowIntegral, WindowPeak, WindowRange
from ..scenario import System

SIDES = ("master", "slave")
JOINTS = (1, 2)
#: The adaptive estimates read from a controller that has them.
ADAPTIVE = ("omega_hat", "W_norm")
#: Rows of the needed signals processed together.
BLOCK = 4096
#: Seconds after the start or a force window before a quiet window begins (transients).
QUIET_AFTER = 2.0
#: Length (s) of the late window of the adaptive estimates' slope.
LATE = 5.0


def operator_windows(system: System, operator: str) -> list[tuple[float, float]]:
    """The force windows ``[start, end)`` of the operator's active pulses (s)."""
    inst = system.instances[operator]
    windows = []
    i = 1
    while f"start[{i}]" in inst.variables:
        a, b = float(inst.value(f"start[{i}]")), float(inst.value(f"end[{i}]"))
        if b > a:
            windows.append((a, b))
        i += 1
    return sorted(windows)


def quiet_windows(forces: list[tuple[float, float]], start: float, stop: float) -> list[tuple[float, float]]:
    """The stretches without force (see the module doc): ``[end + QUIET_AFTER, next start]``."""
    edges = [start] + [b for _, b in forces]
    ends = [a for a, _ in forces] + [stop]
    return [(a + QUIET_AFTER, b) for a, b in zip(edges, ends) if b - (a + QUIET_AFTER) > 1.0]


def _key(a: float, b: float) -> str:
    return f"{a:g}-{b:g}"


class _Joint:
    """Every statistic of one joint of one side."""

    def __init__(self, windows: list[tuple[float, float]], forces: list[tuple[float, float]], threshold: float,
                 quiet: list[tuple[float, float]]) -> None:
        self.first_force = forces[0][0] if forces else inf
        self.e_before_force = Threshold(threshold)
        self.dq_sq = {w: WindowIntegral(*w) for w in quiet}
        self.q_range = {w: WindowRange(*w) for w in quiet}
        self.e_sq = WindowIntegral()
        self.e_sq_windows = {w: WindowIntegral(*w) for w in windows + forces}
        self.e_peak = {w: WindowPeak(*w) for w in forces}
        self.e_threshold = Threshold(threshold)
        self.tau_sq = WindowIntegral()
        self.tau_peak = 0.0
        self.tau_tv = TotalVariation()

    def add(self, t: np.ndarray, e: np.ndarray, tau: np.ndarray, q: np.ndarray, dq: np.ndarray) -> None:
        before = t < self.first_force
        if before.any():
            self.e_before_force.add(t[before], e[before])
        dq2 = dq * dq
        for acc in self.dq_sq.values():
            acc.add(t, dq2)
        for acc in self.q_range.values():
            acc.add(t, q)
        e2 = e * e
        self.e_sq.add(t, e2)
        for acc in self.e_sq_windows.values():
            acc.add(t, e2)
        for acc in self.e_peak.values():
            acc.add(t, e)
        self.e_threshold.add(t, e)
        self.tau_sq.add(t, tau * tau)
        self.tau_peak = max(self.tau_peak, float(np.abs(tau).max()))
        self.tau_tv.add(tau)


class MetricsObserver:
    """Accumulates the metrics of the system's ``analysis`` section at every
    communication point; :meth:`result` gives ``metrics.json``'s content."""

    def __init__(self, system: System) -> None:
        an = system.analysis
        self._forces = operator_windows(system, an["operator"]) if an.get("operator") else []
        self._extra = [tuple(w) for w in an.get("windows", [])]
        self._threshold = an.get("settle_threshold", 0.01)
        self._controllers = {side: an[side]["controller"] for side in SIDES}
        self._plants = {side: an[side]["plant"] for side in SIDES}
        ex = system.experiment
        start, stop = to_seconds(ex.start), to_seconds(ex.stop)
        self._quiet = [tuple(w) for w in an["quiet_windows"]] if "quiet_windows" in an \
            else quiet_windows(self._forces, start, stop)
        self._late = max(stop - LATE, start)
        #: (side, estimate) pairs the side's controller has.
        self._adaptive = [(side, name) for side in SIDES for name in ADAPTIVE
                          if _has_state(system, self._controllers[side], name)]
        self.needs = tuple(f"{ctrl}.{name}" for ctrl in self._controllers.values()
                           for name in [f"e[{j}]" for j in JOINTS] + [f"tau[{j}]" for j in JOINTS])
        self.needs += tuple(f"{self._controllers[side]}.{name}" for side, name in self._adaptive)
        self.needs += tuple(f"{plant}.{name}[{j}]" for plant in self._plants.values() for name in ("q", "dq") for j in JOINTS)
        self._operator, self._environment = an.get("operator"), an.get("environment")
        self.needs += tuple(f"{inst}.F[{j}]" for inst in (self._operator, self._environment) if inst for j in JOINTS)
        #: Each plant's link lengths, for its tip.
        self._links = {side: (float(system.instances[self._plants[side]].value("l1")),
                              float(system.instances[self._plants[side]].value("l2")))
                       for side in SIDES} if self._operator or self._environment else {}
        self._energy = EnergyMeter(*(_gravity_model(system, self._controllers[s]) for s in SIDES),
                                   start, stop, bool(self._operator), bool(self._environment))
        self.contact = _contact_meter(system, self._environment, self._extra) if self._environment else None
        self._push = OperatorMeter(self._extra) if self._operator and self._extra else None
        self._joints = {(side, j): _Joint(self._extra, self._forces, self._threshold, self._quiet)
                        for side in SIDES for j in JOINTS}
        self._slopes = {key: Slope(self._late) for key in self._adaptive}
        self._block = FixedBlocks(BLOCK, len(self.needs), self._process)
        self._t0: float | None = None
        self._last: np.ndarray | None = None

    def on_start(self, index: Mapping[str, int], ticks: int, values: np.ndarray) -> None:
        self._pick = np.array([index[name] for name in self.needs], dtype=np.intp)
        self._col = {name: k for k, name in enumerate(self.needs)}
        self._t0 = to_seconds(ticks)
        self.on_steps(np.array([ticks], np.int64), values[np.newaxis])

    def on_steps(self, ticks: np.ndarray, rows: np.ndarray) -> None:
        self._block.add(ticks, rows[:, self._pick])

    def _process(self, ticks: np.ndarray, rows: np.ndarray) -> None:
        t = to_seconds(ticks)  # elementwise, one division each, as for a single tick
        col = self._col
        for (side, j), joint in self._joints.items():
            ctrl, plant = self._controllers[side], self._plants[side]
            joint.add(t, rows[:, col[f"{ctrl}.e[{j}]"]], rows[:, col[f"{ctrl}.tau[{j}]"]],
                      rows[:, col[f"{plant}.q[{j}]"]], rows[:, col[f"{plant}.dq[{j}]"]])
        for (side, name), slope in self._slopes.items():
            slope.add(t, rows[:, col[f"{self._controllers[side]}.{name}"]])

        def pair(inst: str | None, name: str) -> np.ndarray | None:
            return rows[:, [col[f"{inst}.{name}[{j}]"] for j in JOINTS]] if inst else None

        qm, qs = pair(self._plants["master"], "q"), pair(self._plants["slave"], "q")
        f_h, f_e = pair(self._operator, "F"), pair(self._environment, "F")
        # each tip once a block, for the ports' energy and the contact
        xm = tip(*self._links["master"], qm) if self._links else None
        xs = tip(*self._links["slave"], qs) if f_e is not None else None
        self._energy.add(t, qm, qs, pair(self._controllers["master"], "tau"), pair(self._controllers["slave"], "tau"),
                         f_h, xm, f_e, xs)
        if self.contact:
            self.contact.add(t, qs, f_e, f_h, xm)
        if self._push:
            self._push.add(t, f_h, xm)
        self._t1, self._last = float(t[-1]), rows[-1].copy()

    def drain(self) -> None:
        """Process every row held now (a step-wise run reading its metrics)."""
        self._block.drain()

    def on_end(self, error: BaseException | None) -> None:
        self._block.drain()

    @property
    def started(self) -> bool:
        """Whether the run got as far as its start values."""
        return self._t0 is not None

    def result(self) -> dict:
        """The metrics of the run so far (see the README for each entry)."""
        t0, t1 = self._t0, self._t1
        # windows that start after the run (a run cut short by --stop) have no samples
        forces = [w for w in self._forces if w[0] < t1]
        extra = [w for w in self._extra if w[0] < t1]
        quiet = [w for w in self._quiet if w[0] < t1]
        out: dict = {"time_span": [t0, t1], "force_windows": [list(w) for w in forces],
                     "quiet_windows": [list(w) for w in quiet], "late_window": [self._late, t1],
                     "settle_threshold": self._threshold, "sides": {}}
        for side in SIDES:
            ctrl = self._controllers[side]
            joints = {}
            for j in JOINTS:
                acc = self._joints[(side, j)]
                rms = {_key(t0, t1): sqrt(acc.e_sq.mean())}
                rms.update({_key(*w): sqrt(acc.e_sq_windows[w].mean()) for w in extra + forces})
                joints[f"joint{j}"] = {
                    "rms_error": rms,
                    "peak_error_in_force_window": {_key(*w): acc.e_peak[w].peak for w in forces},
                    "reaching_time": acc.e_threshold.reaching,
                    "settling_time": acc.e_threshold.settling,
                    "settling_time_before_force": acc.e_before_force.settling,
                    "quiet": {_key(*w): {"rms_dq": sqrt(acc.dq_sq[w].mean()), "peak_to_peak_q": acc.q_range[w].range}
                              for w in quiet},
                    "rms_torque": sqrt(acc.tau_sq.mean()),
                    "peak_torque": acc.tau_peak,
                    "torque_total_variation": acc.tau_tv.value,
                }
            final = {name: float(self._last[self._col[f"{ctrl}.{name}"]]) if (side, name) in self._slopes else None
                     for name in ADAPTIVE}
            out["sides"][side] = {"controller": ctrl, "joints": joints,
                                  "final_W_norm": final["W_norm"], "final_omega_hat": final["omega_hat"],
                                  "late_slope": {name: self._slopes[(side, name)].value
                                                 if (side, name) in self._slopes else None for name in ADAPTIVE}}
        out["energy"] = self._energy.result()
        if self._push:
            out["operator"] = self._push.result()
        if self.contact:
            out["contact"] = self.contact.result()
        return out

    def energy_table(self) -> tuple[list[str], np.ndarray]:
        """energy.csv's columns and rows (:meth:`.energy.EnergyMeter.table`)."""
        return self._energy.table()


def _has_state(system: System, controller: str, name: str) -> bool:
    """Whether the controller has the estimate ``name``: an output that is not constant."""
    var = system.instances[controller].variables.get(name)
    return var is not None and var.causality == "output" and var.variability != "constant"


def _gravity_model(system: System, controller: str) -> GravityModel:
    """A controller's nominal gravity model (``z_nom[1..5]``, ``g``; none if it has not
    those parameters)."""
    c = system.instances[controller]
    names = [f"z_nom[{i}]" for i in range(1, 6)]
    if not all(n in c.variables for n in names + ["g"]):
        return GravityModel(None, 0.0)
    return GravityModel(tuple(float(c.value(n)) for n in names), float(c.value("g")))


def _contact_meter(system: System, environment: str, windows: list[tuple[float, float]]) -> ContactMeter | None:
    """The contact statistics of an environment whose ``wall`` is on (None otherwise)."""
    env = system.instances[environment]
    if "wall" not in env.variables or not env.value("wall"):
        return None
    return ContactMeter((float(env.value("n[1]")), float(env.value("n[2]"))), float(env.value("c")),
                        float(env.value("l1")), float(env.value("l2")), windows)
