"""The slave's environment: free space, or a spring-damper wall.

The wall is the half-plane ``n . x >= c`` (``n`` a unit normal pointing into the
wall, ``x`` the tip position). Inside it the tip feels ``F = -(k p + b p') n`` with
penetration ``p = n . x - c`` (m), clamped so that the wall pushes and never pulls.
``F`` is the force the environment applies to the tip (N), i.e. ``-f_e`` of eq. (1).
"""
from __future__ import annotations

from dataclasses import dataclass
from math import sqrt

from .arm import Vec2, jacobian, tip_position


@dataclass(frozen=True)
class Wall:
    """Spring-damper wall: stiffness k (N/m), damping b (N s/m), plane ``n . x = c``."""

    enabled: bool = False
    n: Vec2 = (1.0, 0.0)
    c: float = 1.2
    k: float = 1000.0
    b: float = 10.0


def wall_force(w: Wall, l1: float, l2: float, q: Vec2, dq: Vec2) -> Vec2:
    """Force on the tip (N) for the joint state ``(q, q')``; zero in free space."""
    if not w.enabled:
        return 0.0, 0.0
    # not math.hypot: CPython's own algorithm, which the C twin's libm does not match to the bit
    nn = sqrt(w.n[0] * w.n[0] + w.n[1] * w.n[1])
    n1, n2 = w.n[0] / nn, w.n[1] / nn
    x, y = tip_position(l1, l2, q[0], q[1])
    pen = n1 * x + n2 * y - w.c
    if pen <= 0.0:
        return 0.0, 0.0
    j11, j12, j21, j22 = jacobian(l1, l2, q[0], q[1])
    vx, vy = j11 * dq[0] + j12 * dq[1], j21 * dq[0] + j22 * dq[1]
    push = max(0.0, w.k * pen + w.b * (n1 * vx + n2 * vy))
    return -push * n1, -push * n2
