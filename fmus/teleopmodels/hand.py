"""The operator's hand as an impedance that tracks a reference hand trajectory.

The hand is a point mass ``m`` (kg) pulled towards the reference ``x_r(t)`` by the arm's
muscles, a spring ``k`` (N/m) and damper ``b`` (N s/m), and holding the master's handle
(its tip ``x_m``) through the grip, a stiffer spring ``kg`` and damper ``bg``:

    m x_h'' = k (x_r - x_h) + b (x_r' - x_h') - F,    F = kg (x_h - x_m) + bg (x_h' - x_m')

``F`` (N) is the force the hand applies to the master tip, the same in x and y (an
isotropic impedance). So the operator reacts: when the slave stops at a wall and the
master is held back, the hand lags its reference and pushes harder, as a person does.
Typical values of the human arm's endpoint impedance in maintained posture are of the
order of 1-2 kg, 5-20 N s/m and 100-1000 N/m (Mussa-Ivaldi, Hogan and Bizzi, "Neural,
mechanical, and geometric factors subserving arm posture in humans", J. Neuroscience,
1985; Tsuji, Morasso, Goto and Ito, "Human hand impedance characteristics during
maintained posture", Biological Cybernetics, 1995); the defaults are ours, within them.

The reference starts at the master's initial tip and makes minimum-jerk moves
(Flash and Hogan, "The coordination of arm movements", J. Neuroscience, 1985): from where
it is to a target, ``x = x0 + (x1 - x0)(10 s^3 - 15 s^4 + 6 s^5)``, ``s = (t - start) /
duration``; a move of duration 0 is a step.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from .arm import Vec2


@dataclass(frozen=True)
class HandParams:
    """Mass (kg), muscle stiffness and damping, grip stiffness and damping (N/m, N s/m)."""

    m: float = 1.5
    k: float = 300.0
    b: float = 15.0
    kg: float = 2000.0
    bg: float = 20.0


@dataclass(frozen=True)
class Move:
    """A minimum-jerk move of the reference to ``(x, y)`` (m) over ``[start, start + duration]`` (s)."""

    start: float
    duration: float
    x: float
    y: float


def _min_jerk(s: float) -> tuple[float, float]:
    """Shape ``10 s^3 - 15 s^4 + 6 s^5`` and its derivative in s."""
    s2 = s * s
    return s2 * s * (10.0 + s * (-15.0 + 6.0 * s)), 30.0 * s2 * (1.0 + s * (-2.0 + s))


def reference(moves: Sequence[Move], x0: Vec2, t: float) -> tuple[Vec2, Vec2]:
    """Position (m) and velocity (m/s) of the reference at t; ``moves`` in time order."""
    px, py = x0
    for mv in moves:
        if t < mv.start:
            break
        if mv.duration > 0.0 and t < mv.start + mv.duration:
            f, df = _min_jerk((t - mv.start) / mv.duration)
            dx, dy = mv.x - px, mv.y - py
            return (px + dx * f, py + dy * f), (dx * df / mv.duration, dy * df / mv.duration)
        px, py = mv.x, mv.y
    return (px, py), (0.0, 0.0)


def grip_force(p: HandParams, xh: Vec2, vh: Vec2, xm: Vec2, vm: Vec2) -> Vec2:
    """Force (N) of the hand on the master tip."""
    return (p.kg * (xh[0] - xm[0]) + p.bg * (vh[0] - vm[0]), p.kg * (xh[1] - xm[1]) + p.bg * (vh[1] - vm[1]))


def _rates(p: HandParams, moves: Sequence[Move], x0: Vec2, t: float, xh: Vec2, vh: Vec2,
           xm: Vec2, vm: Vec2) -> tuple[Vec2, Vec2]:
    """The hand's velocity and acceleration at t, the master tip ``xm``, ``vm`` held."""
    (rx, ry), (rvx, rvy) = reference(moves, x0, t)
    fx, fy = grip_force(p, xh, vh, xm, vm)
    return vh, ((p.k * (rx - xh[0]) + p.b * (rvx - vh[0]) - fx) / p.m,
                (p.k * (ry - xh[1]) + p.b * (rvy - vh[1]) - fy) / p.m)


def hand_step(p: HandParams, moves: Sequence[Move], x0: Vec2, t: float, h: float, xh: Vec2, vh: Vec2,
              xm: Vec2, vm: Vec2, substeps: int = 1) -> tuple[Vec2, Vec2]:
    """The hand's position and velocity at ``t + h``, by classical RK4 over ``substeps``
    equal substeps, the master tip's position ``xm`` and velocity ``vm`` held."""
    dt = h / substeps
    x, v = xh, vh
    for i in range(substeps):
        ts = t + i * dt
        k1x, k1v = _rates(p, moves, x0, ts, x, v, xm, vm)
        k2x, k2v = _rates(p, moves, x0, ts + dt / 2, _axpy(x, dt / 2, k1x), _axpy(v, dt / 2, k1v), xm, vm)
        k3x, k3v = _rates(p, moves, x0, ts + dt / 2, _axpy(x, dt / 2, k2x), _axpy(v, dt / 2, k2v), xm, vm)
        k4x, k4v = _rates(p, moves, x0, ts + dt, _axpy(x, dt, k3x), _axpy(v, dt, k3v), xm, vm)
        x = _rk4_sum(x, dt, k1x, k2x, k3x, k4x)
        v = _rk4_sum(v, dt, k1v, k2v, k3v, k4v)
    return x, v


def _axpy(a: Vec2, h: float, d: Vec2) -> Vec2:
    return a[0] + h * d[0], a[1] + h * d[1]


def _rk4_sum(a: Vec2, h: float, k1: Vec2, k2: Vec2, k3: Vec2, k4: Vec2) -> Vec2:
    s = h / 6.0
    return (a[0] + s * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]),
            a[1] + s * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]))
