"""The human operator as a schedule of rectangular force pulses."""
from __future__ import annotations

from dataclasses import dataclass
from math import inf
from typing import Sequence, Tuple

from .arm import Vec2


@dataclass(frozen=True)
class Pulse:
    """A force ``(fx, fy)`` (N) held on the half-open window ``[start, end)`` (s)."""

    start: float
    end: float
    fx: float
    fy: float

    @property
    def active(self) -> bool:
        """A pulse with ``end <= start`` is an unused slot."""
        return self.end > self.start


#: MODEL-NOTES default: 30 N in y on [10, 12) s and 40 N on [20, 22) s.
PAPER_PULSES: Tuple[Pulse, ...] = (Pulse(10.0, 12.0, 0.0, 30.0), Pulse(20.0, 22.0, 0.0, 40.0))


def pulse_force(pulses: Sequence[Pulse], t: float) -> Vec2:
    """Sum of the forces of the pulses whose window contains t (right-continuous)."""
    fx = fy = 0.0
    for p in pulses:
        if p.active and p.start <= t < p.end:
            fx += p.fx
            fy += p.fy
    return fx, fy


def next_edge(pulses: Sequence[Pulse], t: float) -> float:
    """The first pulse edge strictly after t (s), ``inf`` if there is none."""
    return min((x for p in pulses if p.active for x in (p.start, p.end) if x > t), default=inf)
