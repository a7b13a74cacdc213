"""Performance metrics of a teleoperation run, computed from its time series.

Integrals over time use the trapezoidal rule on the communication points, so a
variable step weighs every sample by the time it covers. A window ``[a, b]`` uses
the samples with ``a <= t <= b``.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np

from .scenario import System

SIDES = ("master", "slave")
JOINTS = (1, 2)


def window_rms(t: np.ndarray, x: np.ndarray, a: float, b: float) -> float:
    """Root mean square of x over [a, b] (time-weighted)."""
    m = (t >= a) & (t <= b)
    tw, xw = t[m], x[m]
    if len(tw) < 2:
        return float("nan")
    return float(np.sqrt(np.trapezoid(xw * xw, tw) / (tw[-1] - tw[0])))


def window_peak(t: np.ndarray, x: np.ndarray, a: float, b: float) -> float:
    """Largest |x| over [a, b]."""
    m = (t >= a) & (t <= b)
    return float(np.abs(x[m]).max()) if m.any() else float("nan")


def settling_time(t: np.ndarray, x: np.ndarray, threshold: float) -> float | None:
    """First time after which |x| stays below ``threshold`` to the end; None if never."""
    above = np.nonzero(np.abs(x) >= threshold)[0]
    if len(above) == 0:
        return float(t[0])
    if above[-1] == len(t) - 1:
        return None
    return float(t[above[-1] + 1])


def reaching_time(t: np.ndarray, x: np.ndarray, threshold: float) -> float | None:
    """First time at which |x| is below ``threshold``; None if never."""
    below = np.nonzero(np.abs(x) < threshold)[0]
    return float(t[below[0]]) if len(below) else None


def total_variation(x: np.ndarray) -> float:
    """Sum of |x[k+1] - x[k]|: how much a signal moves, chattering included."""
    return float(np.abs(np.diff(x)).sum())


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


def compute(system: System, t: np.ndarray, data: np.ndarray, columns: Sequence[str],
            steps: int, wall_time: float) -> dict:
    """The metrics of a run (see the README for each entry)."""
    an = system.analysis
    col = {c: i for i, c in enumerate(columns)}

    def series(name: str) -> np.ndarray:
        if name not in col:
            raise KeyError(f"metrics need '{name}' in the recording")
        return data[:, col[name]]

    t0, t1 = float(t[0]), float(t[-1])
    # windows that start after the run (a run cut short by --stop) have no samples
    forces = [w for w in operator_windows(system, an["operator"]) if w[0] < t1] if an.get("operator") else []
    extra = [tuple(w) for w in an.get("windows", []) if w[0] < t1]
    threshold = an.get("settle_threshold", 0.01)
    out: dict = {"time_span": [t0, t1], "force_windows": [list(w) for w in forces],
                 "settle_threshold": threshold, "sides": {}}
    for side in SIDES:
        ctrl = an[side]["controller"]
        joints = {}
        for j in JOINTS:
            e, tau = series(f"{ctrl}.e[{j}]"), series(f"{ctrl}.tau[{j}]")
            rms = {f"{t0:g}-{t1:g}": window_rms(t, e, t0, t1)}
            rms.update({f"{a:g}-{b:g}": window_rms(t, e, a, b) for a, b in extra + forces})
            joints[f"joint{j}"] = {
                "rms_error": rms,
                "peak_error_in_force_window": {f"{a:g}-{b:g}": window_peak(t, e, a, b) for a, b in forces},
                "reaching_time": reaching_time(t, e, threshold),
                "settling_time": settling_time(t, e, threshold),
                "rms_torque": window_rms(t, tau, t0, t1),
                "peak_torque": float(np.abs(tau).max()),
                "torque_total_variation": total_variation(tau),
            }
        out["sides"][side] = {"controller": ctrl, "joints": joints,
                              "final_W_norm": float(series(f"{ctrl}.W_norm")[-1]),
                              "final_omega_hat": float(series(f"{ctrl}.omega_hat")[-1])}
    out["steps"] = steps
    out["wall_time_s"] = wall_time
    return out
