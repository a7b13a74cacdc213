"""Performance metrics of a teleoperation run, accumulated at every communication
point by an observer, whatever the recording keeps.

Integrals over time use the trapezoidal rule on the communication points, so a
variable step weighs every sample by the time it covers. A window ``[a, b]`` uses
the samples with ``a <= t <= b``. The signals are read from the controllers named in
the scenario's ``analysis`` section (``e[j]``, ``tau[j]``, ``W_norm``,
``omega_hat``); see the README for each entry of ``metrics.json``.
"""
from __future__ import annotations

from math import inf, nan, sqrt
from typing import Mapping

import numpy as np

from teleopmodels.timebase import to_seconds

from ..scenario import System

SIDES = ("master", "slave")
JOINTS = (1, 2)
#: Rows of the needed signals processed together.
BLOCK = 4096


class WindowIntegral:
    """The trapezoid integral of a signal over the samples in ``[a, b]``, block by
    block (the last sample of a block joins the first of the next)."""

    def __init__(self, a: float = -inf, b: float = inf) -> None:
        self.a, self.b = a, b
        self.integral, self.first, self.last = 0.0, None, None
        self._y_last = 0.0

    def add(self, t: np.ndarray, y: np.ndarray) -> None:
        m = (t >= self.a) & (t <= self.b)
        if not m.any():
            return
        tw, yw = t[m], y[m]
        if self.last is not None:
            tw, yw = np.concatenate(([self.last], tw)), np.concatenate(([self._y_last], yw))
        else:
            self.first = float(tw[0])
        self.integral += float(np.trapezoid(yw, tw))
        self.last, self._y_last = float(tw[-1]), float(yw[-1])

    def mean(self) -> float:
        """The time average over the window; NaN with fewer than two samples."""
        if self.first is None or self.last == self.first:
            return nan
        return self.integral / (self.last - self.first)


class WindowPeak:
    """The largest ``|x|`` over the samples in ``[a, b]`` (NaN if none)."""

    def __init__(self, a: float, b: float) -> None:
        self.a, self.b, self.peak = a, b, nan

    def add(self, t: np.ndarray, x: np.ndarray) -> None:
        m = (t >= self.a) & (t <= self.b)
        if m.any():
            block = float(np.abs(x[m]).max())
            self.peak = block if self.peak != self.peak else max(self.peak, block)


class Threshold:
    """When ``|x|`` is first below ``threshold`` (reaching time), and the time after
    which it stays below it to the end (settling time: the first sample after the
    last one at or above it; the start if there is none; ``None`` if the last is)."""

    def __init__(self, threshold: float) -> None:
        self.threshold = threshold
        self.reaching: float | None = None
        self._start: float | None = None
        self._settle: float | None = None
        self._above_at_end = False

    def add(self, t: np.ndarray, x: np.ndarray) -> None:
        if self._start is None:
            self._start = float(t[0])
            self._settle = self._start
        above = np.abs(x) >= self.threshold
        if self.reaching is None:
            below = np.flatnonzero(~above)
            if len(below):
                self.reaching = float(t[below[0]])
        hits = np.flatnonzero(above)
        if self._above_at_end:  # the previous block ended above: its settling candidate is here
            self._settle = float(t[0])
        if len(hits):
            last = hits[-1]
            self._above_at_end = last == len(t) - 1
            if not self._above_at_end:
                self._settle = float(t[last + 1])
        elif self._above_at_end:
            self._above_at_end = False

    @property
    def settling(self) -> float | None:
        return None if self._above_at_end else self._settle


class TotalVariation:
    """Sum of ``|x[k+1] - x[k]|`` over the run: how much a signal moves, chattering
    included."""

    def __init__(self) -> None:
        self.value, self._last = 0.0, None

    def add(self, x: np.ndarray) -> None:
        if self._last is not None:
            x = np.concatenate(([self._last], x))
        self.value += float(np.abs(np.diff(x)).sum())
        self._last = float(x[-1])


def operator_windows(system: System, operator: str) -> list[tuple[float, float]]:
    """The force windows ``[start, end)`` of the operator's active pulses (s)."""
    inst = system.instances[operator]

    def value(name: str) -> float:
        if name in inst.parameters:
            return float(inst.parameters[name][2])
        return float(inst.variables[name].start)

    windows = []
    i = 1
    while f"start[{i}]" in inst.variables:
        a, b = value(f"start[{i}]"), value(f"end[{i}]")
        if b > a:
            windows.append((a, b))
        i += 1
    return sorted(windows)


def _key(a: float, b: float) -> str:
    return f"{a:g}-{b:g}"


class _Joint:
    """Every statistic of one joint of one side."""

    def __init__(self, windows: list[tuple[float, float]], forces: list[tuple[float, float]], threshold: float) -> None:
        self.e_sq = WindowIntegral()
        self.e_sq_windows = {w: WindowIntegral(*w) for w in windows + forces}
        self.e_peak = {w: WindowPeak(*w) for w in forces}
        self.e_threshold = Threshold(threshold)
        self.tau_sq = WindowIntegral()
        self.tau_peak = 0.0
        self.tau_tv = TotalVariation()

    def add(self, t: np.ndarray, e: np.ndarray, tau: np.ndarray) -> None:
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
        self._system = system
        self._forces = operator_windows(system, an["operator"]) if an.get("operator") else []
        self._extra = [tuple(w) for w in an.get("windows", [])]
        self._threshold = an.get("settle_threshold", 0.01)
        self._controllers = {side: an[side]["controller"] for side in SIDES}
        self.needs = tuple(f"{ctrl}.{name}" for ctrl in self._controllers.values()
                           for name in [f"e[{j}]" for j in JOINTS] + [f"tau[{j}]" for j in JOINTS] + ["W_norm", "omega_hat"])
        self._joints = {(side, j): _Joint(self._extra, self._forces, self._threshold) for side in SIDES for j in JOINTS}
        self._t = np.empty(BLOCK)
        self._rows = np.empty((BLOCK, len(self.needs)))
        self._n = 0
        self._t0: float | None = None
        self._last: np.ndarray | None = None

    def on_start(self, index: Mapping[str, int], ticks: int, values: np.ndarray) -> None:
        self._pick = np.array([index[name] for name in self.needs], dtype=np.intp)
        self._col = {name: k for k, name in enumerate(self.needs)}
        self._t0 = to_seconds(ticks)
        self.on_step(ticks, values)

    def on_step(self, ticks: int, values: np.ndarray) -> None:
        n = self._n
        self._t[n] = to_seconds(ticks)
        values.take(self._pick, out=self._rows[n], mode="clip")
        self._n = n + 1
        if self._n == BLOCK:
            self._process()

    def _process(self) -> None:
        n = self._n
        if not n:
            return
        t, rows = self._t[:n], self._rows[:n]
        for (side, j), joint in self._joints.items():
            ctrl = self._controllers[side]
            joint.add(t, rows[:, self._col[f"{ctrl}.e[{j}]"]], rows[:, self._col[f"{ctrl}.tau[{j}]"]])
        self._t1, self._last = float(t[-1]), rows[-1].copy()
        self._n = 0

    def on_end(self, error: BaseException | None) -> None:
        self._process()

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
        out: dict = {"time_span": [t0, t1], "force_windows": [list(w) for w in forces],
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
                    "rms_torque": sqrt(acc.tau_sq.mean()),
                    "peak_torque": acc.tau_peak,
                    "torque_total_variation": acc.tau_tv.value,
                }
            out["sides"][side] = {"controller": ctrl, "joints": joints,
                                  "final_W_norm": float(self._last[self._col[f"{ctrl}.W_norm"]]),
                                  "final_omega_hat": float(self._last[self._col[f"{ctrl}.omega_hat"]])}
        return out
