"""Energy through the ports of a teleoperator, and the passivity observer of its
communication block, at every communication point.

Every effort a run exchanges is held over a communication step (inputs set at
``t_k`` hold until ``t_{k+1}``), so the work of a held effort ``f_k`` on a position ``x``
over a step is exactly ``f_k . (x_{k+1} - x_k)``: these energies carry no integration
error. Ports, with the power counted into what follows the arrow:

* operator -> master: the operator's force on the master tip ``F_h . x_m'`` (``x_m`` from
  the master plant's joint positions and link lengths);
* environment -> slave: ``F_e . x_s'``, negative while the slave pushes into a wall;
* controller -> arm, each side: ``tau . q'``.

The *communication block* is the two-port between the arms: both controllers and
both channels. Its time-domain passivity observer (Hannaford and Ryu 2002) is the
energy that has flowed into it from the arms,

    E_obs(t) = - sum over sides of  integral_0^t (tau - G0(q)) . q' dt   (J),

negative when the block has generated energy (it is *active*). ``G0`` is the side's
controller's own gravity compensation (its ``z_nom[1..5]`` and ``g``), counted with the
arm as the conservative field of the nominal model that it is: otherwise an arm that is
raised would look as if the network had spent energy, and one that sags as if it had
absorbed some. A controller without those parameters is taken to compensate nothing.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from teleopmodels.arm import Z

#: Buckets of the run's time span in which each energy's range is kept for the figures.
BUCKETS = 1000


def tip(l1: float, l2: float, q: np.ndarray) -> np.ndarray:
    """Tip positions (m), rows of ``(x, y)``, of the joint positions ``q`` (rows of ``(q1, q2)``)."""
    q1, q12 = q[:, 0], q[:, 0] + q[:, 1]
    return np.column_stack((l1 * np.cos(q1) + l2 * np.cos(q12), l1 * np.sin(q1) + l2 * np.sin(q12)))


def nominal_gravity(z: Z | None, g: float, q: np.ndarray) -> np.ndarray:
    """``G0(q)`` (N m), rows, of the nominal model ``z`` (zero when ``z`` is None)."""
    if z is None:
        return np.zeros_like(q)
    g12 = z[4] * g * np.cos(q[:, 0] + q[:, 1])
    return np.column_stack((z[3] * g * np.cos(q[:, 0]) + g12, g12))


class HeldWork:
    """The work of a held effort on a position, summed step by step: the cumulative
    work at every row (J)."""

    def __init__(self) -> None:
        self.total = 0.0
        self._last: tuple[np.ndarray, np.ndarray] | None = None

    def add(self, effort: np.ndarray, position: np.ndarray) -> np.ndarray:
        """The cumulative work at each of the rows (``effort``, ``position``: rows of two)."""
        # the first row of a run has no step before it: it joins itself, a step of length 0
        before = self._last if self._last is not None else (effort[:1], position[:1])
        effort, position = np.concatenate((before[0], effort)), np.concatenate((before[1], position))
        steps = np.einsum("ij,ij->i", effort[:-1], np.diff(position, axis=0))
        self._last = effort[-1:].copy(), position[-1:].copy()
        cumulative = self.total + np.cumsum(steps)
        self.total = float(cumulative[-1])
        return cumulative


class Envelope:
    """The least and greatest value of a series in each of :data:`BUCKETS` equal
    buckets of ``[start, stop]`` (NaN where a bucket has no sample)."""

    def __init__(self, start: float, stop: float) -> None:
        self.start, self.width = start, max(stop - start, 1e-300) / BUCKETS
        self.low = np.full(BUCKETS, np.inf)
        self.high = np.full(BUCKETS, -np.inf)

    def add(self, t: np.ndarray, x: np.ndarray) -> None:
        """Samples in time order (so each bucket's are one run of them)."""
        k = np.clip(((t - self.start) / self.width).astype(np.intp), 0, BUCKETS - 1)
        starts = np.flatnonzero(np.concatenate(([True], k[1:] != k[:-1])))
        b = k[starts]
        self.low[b] = np.minimum(self.low[b], np.minimum.reduceat(x, starts))
        self.high[b] = np.maximum(self.high[b], np.maximum.reduceat(x, starts))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Bucket centres (s), lows and highs."""
        seen = self.high >= self.low
        t = self.start + (np.arange(BUCKETS) + 0.5) * self.width
        return t[seen], self.low[seen], self.high[seen]


@dataclass(frozen=True)
class GravityModel:
    """A side's controller's nominal gravity model (``z_nom``, ``g``; ``z_nom`` None: none)."""

    z_nom: Z | None
    g: float


#: The energies kept over time, in the order of energy.csv's columns.
SERIES = ("E_obs", "operator", "environment", "master_controller", "slave_controller")


class EnergyMeter:
    """Port energies and the block's passivity observer of one run, block by block."""

    def __init__(self, master: GravityModel, slave: GravityModel, start: float, stop: float,
                 operator: bool, environment: bool) -> None:
        self.master, self.slave = master, slave
        self.operator, self.environment = operator, environment
        self._work = {name: HeldWork() for name in SERIES[1:] + ("master_coupling", "slave_coupling")}
        self._envelopes = {name: Envelope(start, stop) for name in SERIES}
        self.obs_min, self.obs_min_time, self.obs = 0.0, start, 0.0

    def add(self, t: np.ndarray, qm: np.ndarray, qs: np.ndarray, tau_m: np.ndarray, tau_s: np.ndarray,
            f_h: np.ndarray | None, xm: np.ndarray | None, f_e: np.ndarray | None, xs: np.ndarray | None) -> None:
        """Rows of one block (rows of two): joint positions and controller torques of
        both sides, the operator's force and the master's tip, the environment's force and
        the slave's tip (None where there is no such port)."""
        w = self._work
        cum = {"master_controller": w["master_controller"].add(tau_m, qm),
               "slave_controller": w["slave_controller"].add(tau_s, qs)}
        coupling_m = w["master_coupling"].add(tau_m - nominal_gravity(self.master.z_nom, self.master.g, qm), qm)
        coupling_s = w["slave_coupling"].add(tau_s - nominal_gravity(self.slave.z_nom, self.slave.g, qs), qs)
        cum["E_obs"] = obs = 0.0 - (coupling_m + coupling_s)  # 0.0 - : no negative zero
        zero = np.zeros(len(t))
        cum["operator"] = w["operator"].add(f_h, xm) if f_h is not None else zero
        cum["environment"] = w["environment"].add(f_e, xs) if f_e is not None else zero
        for name, series in cum.items():
            self._envelopes[name].add(t, series)
        k = int(np.argmin(obs))
        if obs[k] < self.obs_min:
            self.obs_min, self.obs_min_time = float(obs[k]), float(t[k])
        self.obs = float(obs[-1])

    def result(self) -> dict:
        """metrics.json's ``energy`` section (J; see the README)."""
        w = self._work
        return {
            "operator": w["operator"].total if self.operator else None,
            "environment": w["environment"].total if self.environment else None,
            "controllers": {"master": w["master_controller"].total, "slave": w["slave_controller"].total},
            "block": {"final": self.obs, "min": self.obs_min, "min_time": self.obs_min_time,
                      "generated": max(0.0, -self.obs_min),
                      "gravity_compensation": {"master": self.master.z_nom is not None,
                                               "slave": self.slave.z_nom is not None}},
        }

    def table(self) -> tuple[list[str], np.ndarray]:
        """energy.csv: per bucket, its centre and the low and high of every series."""
        t = self._envelopes["E_obs"].arrays()[0]
        cols, data = ["time"], [t]
        for name in SERIES:
            _, low, high = self._envelopes[name].arrays()
            cols += [f"{name}_min", f"{name}_max"]
            data += [low, high]
        return cols, np.column_stack(data)
