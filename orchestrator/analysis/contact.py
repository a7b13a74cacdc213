"""Contact and transparency at a wall, at every communication point.

A contact (:mod:`.declarations`) is a wall ``n . x >= c`` that a port's position meets
under the port's effort (the environment's force on the slave tip). The slave is *in
contact* while its tip is inside the wall, penetration ``p = n . x_s - c > 0`` (m; ``n``
the unit normal into the wall, ``x_s`` where the wall sees the slave tip: the
Environment's own link lengths in the teleoperation preset). Along the normal:

* the contact force ``f_e = -F_e . n`` (N, >= 0: how hard the wall pushes back);
* the operator's push ``f_h = F_h . n`` (N): the force the operator exerts on the master
  and so feels from it (for a force source such as the pulses, the force it imposes);
* force tracking: ``f_h - f_e``, zero for a transparent teleoperator at rest against
  the wall;
* the master's depth ``n . x_m - c`` (m), the master tip against the wall's plane: 0 for
  a master that stops where the slave does, positive when it sinks past the wall that
  the slave meets (position drift at contact).

A *stable contact* is the first contact that lasts :data:`STABLE` s or more; the
contacts before it are *bounces*; a *contact loss* is every end of contact.

Whatever the environment, wall or free space, :class:`PortWindows` measures per
analysis window what goes through a port: the mean magnitude of its effort (the
operator's force on the master tip ``|F_h|``, N) and how far its position is from where
it started (``|x_m - x_m(0)|``, m). Compared across environments (free space, floors at other depths) they
show whether the operator feels the environment: a transparent teleoperator makes the
operator push harder where the slave meets a wall, one that rejects the operator's
force as a disturbance does not.
"""
from __future__ import annotations

from math import nan, sqrt

import numpy as np

from .accumulators import WindowIntegral

#: Seconds a contact must last to count as stable.
STABLE = 0.5
#: The time averages kept per window.
_AVERAGES = ("operator_force", "contact_force", "force_tracking_error_sq", "penetration", "contact_fraction",
             "master_depth")


class ContactMeter:
    """Contact statistics of one run over the whole of it and over ``windows``."""

    def __init__(self, normal: tuple[float, ...], offset: float, windows: list[tuple[float, float]]) -> None:
        """The wall ``n . x >= offset`` and the analysis windows."""
        norm = sqrt(sum(v ** 2 for v in normal))
        self.n = np.array([v / norm for v in normal])
        self.c = offset
        self.first: float | None = None
        self.stable: float | None = None
        self.bounces = 0
        self.losses = 0
        self.peak_force = 0.0
        self.peak_penetration = 0.0
        self._onset: float | None = None  # start of the current contact
        self._in = False
        self._windows = {w: {name: WindowIntegral(*w) for name in _AVERAGES} for w in windows}

    def normal(self, xs: np.ndarray, f_e: np.ndarray, f_h: np.ndarray | None) -> tuple[np.ndarray, ...]:
        """Penetration ``p`` (m), contact force ``f_e`` and operator push ``f_h`` (N) along
        the normal, from rows of the slave's tip positions and the two tip forces."""
        fh = f_h @ self.n if f_h is not None else np.zeros(len(xs))
        return xs @ self.n - self.c, -(f_e @ self.n), fh

    def add(self, t: np.ndarray, xs: np.ndarray, f_e: np.ndarray, f_h: np.ndarray | None,
            xm: np.ndarray | None = None) -> None:
        """Rows of one block: the slave's tip positions, the environment's and the
        operator's tip forces, the master's tip positions (None: the depth is 0)."""
        pen, fe, fh = self.normal(xs, f_e, f_h)
        depth = xm @ self.n - self.c if xm is not None else np.zeros(len(t))
        inside = pen > 0.0
        if inside.any():
            self.peak_force = max(self.peak_force, float(fe[inside].max()))
            self.peak_penetration = max(self.peak_penetration, float(pen[inside].max()))
        # contact onsets and ends, the state before this block included
        state = np.concatenate(([self._in], inside))
        for k in np.flatnonzero(state[1:] != state[:-1]):
            if inside[k]:
                self._onset = float(t[k])
                if self.first is None:
                    self.first = self._onset
            else:
                self._end(float(t[k]))
        self._in = bool(inside[-1])
        if self._in and self.stable is None and float(t[-1]) - self._onset >= STABLE:
            self.stable = self._onset
        fe_in = np.where(inside, fe, 0.0)
        signals = {"operator_force": fh, "contact_force": fe_in, "force_tracking_error_sq": (fh - fe_in) ** 2,
                   "penetration": np.where(inside, pen, 0.0), "contact_fraction": inside.astype(float),
                   "master_depth": depth}
        for acc in self._windows.values():
            for name, x in signals.items():
                acc[name].add(t, x)

    def _end(self, t: float) -> None:
        self.losses += 1
        if self.stable is None:
            if t - self._onset >= STABLE:
                self.stable = self._onset
            else:
                self.bounces += 1

    def result(self) -> dict:
        """metrics.json's ``contact`` section (see the README)."""
        windows = {}
        for (a, b), acc in self._windows.items():
            means = {name: acc[name].mean() for name in _AVERAGES}
            fh, fe = means["operator_force"], means["contact_force"]
            windows[f"{a:g}-{b:g}"] = {
                "mean_operator_force": fh, "mean_contact_force": fe,
                "rms_force_tracking_error": sqrt(means["force_tracking_error_sq"]),
                "force_ratio": fe / fh if fh else nan,
                "mean_penetration": means["penetration"], "contact_fraction": means["contact_fraction"],
                "mean_master_depth": means["master_depth"]}
        return {"first_contact": self.first, "stable_contact": self.stable,
                "time_to_stable_contact": None if self.stable is None else self.stable - self.first,
                "bounces": self.bounces, "contact_losses": self.losses,
                "peak_contact_force": self.peak_force, "peak_penetration": self.peak_penetration,
                "windows": windows}


def magnitude(rows: np.ndarray) -> np.ndarray:
    """The Euclidean norm of each row."""
    return np.hypot(rows[:, 0], rows[:, 1]) if rows.shape[1] == 2 else np.sqrt(np.einsum("ij,ij->i", rows, rows))


class PortWindows:
    """A port's mean effort magnitude and its position's mean distance from its start,
    over each analysis window."""

    def __init__(self, windows: list[tuple[float, float]]) -> None:
        self._start: np.ndarray | None = None
        self._windows = {w: (WindowIntegral(*w), WindowIntegral(*w)) for w in windows}

    def add(self, t: np.ndarray, effort: np.ndarray, position: np.ndarray) -> None:
        """Rows of one block: the port's effort and position."""
        if self._start is None:
            self._start = position[0].copy()
        push, travel = magnitude(effort), magnitude(position - self._start)
        for force, distance in self._windows.values():
            force.add(t, push)
            distance.add(t, travel)

    def result(self) -> dict:
        """Per window ``"a-b"``: ``mean_effort`` and ``mean_travel``."""
        return {f"{a:g}-{b:g}": {"mean_effort": force.mean(), "mean_travel": distance.mean()}
                for (a, b), (force, distance) in self._windows.items()}
