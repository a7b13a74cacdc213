"""Time-varying delay models and the sample history of a delay channel.

A channel outputs ``y(t) = u(t - d(t))``: the received signal is the sent signal as
it was ``d(t)`` seconds ago, ``d(t)`` being the age of the sample output at t.
"""
from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
from math import cos, sin
from typing import List, Sequence, Tuple

from .kinds import DelayKind



@dataclass(frozen=True)
class DelayModel:
    """``d(t) = d0 + sum_i a_i sin(w_i t)`` (s); ``kind = DelayKind.CONSTANT`` gives ``d0``.

    Defaults: the paper's master-to-slave profile ``0.2 + 0.05 sin t + 0.06 sin 3t +
    0.02 sin 6t`` (the slave-to-master profile has ``w3 = 8``).
    """

    kind: int = DelayKind.SUM_OF_SINES
    d0: float = 0.2
    a: Tuple[float, ...] = (0.05, 0.06, 0.02)
    w: Tuple[float, ...] = (1.0, 3.0, 6.0)

    def derivatives(self, t: float) -> Tuple[float, float, float]:
        """``(d, d', d'')`` at time t, in s, 1 and 1/s."""
        if self.kind == DelayKind.CONSTANT:
            return self.d0, 0.0, 0.0
        d, dd, ddd = self.d0, 0.0, 0.0
        for ai, wi in zip(self.a, self.w):
            s, c = sin(wi * t), cos(wi * t)
            d += ai * s
            dd += ai * wi * c
            ddd -= ai * wi * wi * s
        return d, dd, ddd

    def upper_bound(self) -> float:
        """A bound D >= d(t) for all t (s), used to forget samples no longer needed."""
        if self.kind == DelayKind.CONSTANT:
            return self.d0
        return self.d0 + sum(abs(ai) for ai in self.a)


class SampleHistory:
    """Time-stamped samples of a vector signal with linear interpolation.

    Samples must come in non-decreasing time order; a sample at the time of the
    newest one replaces it (an input set twice at one communication point).
    """

    def __init__(self) -> None:
        self.times: List[float] = []
        self.values: List[Sequence[float]] = []

    def append(self, t: float, value: Sequence[float]) -> None:
        times = self.times
        if times and t <= times[-1]:
            if t < times[-1]:
                raise ValueError(f"sample at t={t} is older than the newest at t={times[-1]}")
            self.values[-1] = tuple(value)
            return
        times.append(t)
        self.values.append(tuple(value))

    def at(self, t: float) -> Sequence[float] | None:
        """The signal at time t: interpolated between the two samples around t, the
        newest sample if t is later than it, ``None`` if t is before the first."""
        times = self.times
        i = bisect_right(times, t)
        if i == 0:
            return None
        if i == len(times):
            return self.values[-1]
        t0 = times[i - 1]
        w = (t - t0) / (times[i] - t0)
        a, b = self.values[i - 1], self.values[i]
        return tuple([x + w * (y - x) for x, y in zip(a, b)])  # a list is built faster than a generator runs

    def forget_before(self, t: float) -> None:
        """Drop samples that no query at or after time t can need (keeps one before t)."""
        i = bisect_right(self.times, t) - 1
        if i > 0:
            del self.times[:i]
            del self.values[:i]
