"""Time-varying delay models and the sample history of a delay channel.

A channel outputs ``y(t) = u(t - d(t))``: the received signal is the sent signal as
it was ``d(t)`` seconds ago, ``d(t)`` being the age of the sample output at t.
"""
from __future__ import annotations

from bisect import bisect_right
from dataclasses import dataclass
from math import copysign, cos, sin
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

    def derivatives(self, t: float, d0: float | None = None) -> Tuple[float, float, float]:
        """``(d, d', d'')`` at time t, in s, 1 and 1/s; ``d0`` in place of the model's
        own constant part when given (a retuned channel's, :class:`Retune`)."""
        d = self.d0 if d0 is None else d0
        if self.kind == DelayKind.CONSTANT:
            return d, 0.0, 0.0
        dd, ddd = 0.0, 0.0
        for ai, wi in zip(self.a, self.w):
            s, c = sin(wi * t), cos(wi * t)
            d += ai * s
            dd += ai * wi * c
            ddd -= ai * wi * wi * s
        return d, dd, ddd

    def upper_bound(self) -> float:
        """A bound D >= d(t) for all t (s), used to forget samples no longer needed."""
        return self.d0 + self.amplitude()

    def amplitude(self) -> float:
        """``sum |a_i|`` (s): how far the profile swings about ``d0`` (0 for a constant)."""
        return 0.0 if self.kind == DelayKind.CONSTANT else sum(abs(ai) for ai in self.a)

    def retune_rate(self) -> float:
        """The rate (s/s) at which a retuned ``d0`` moves: ``(1 - sum |a_i w_i|) / 2``,
        so that ``|d'|`` stays below 1 during the move as it is without one."""
        slope = 0.0 if self.kind == DelayKind.CONSTANT else sum(abs(ai * wi) for ai, wi in zip(self.a, self.w))
        return (1.0 - slope) / 2.0


@dataclass(frozen=True)
class Retune:
    """The constant part of a delay, ``d0``, moving from ``origin`` (at time ``start``)
    to ``target`` at ``rate`` (s/s, signed), then staying there.

    A delay set to a new value mid-run (a tunable ``d0``) does not jump: a jump up
    would have the receiver see the sent signal run backwards, as no network does.
    It moves at :meth:`DelayModel.retune_rate`: the image of the other side plays
    slower while the delay grows, faster while it shrinks, and is never reversed.
    """

    start: float
    origin: float
    target: float
    rate: float
    end: float

    @classmethod
    def move(cls, origin: float, target: float, start: float, speed: float) -> "Retune":
        """From ``origin`` at ``start`` (s) to ``target`` at ``speed`` (s/s, > 0)."""
        rate = copysign(speed, target - origin)
        return cls(start, origin, target, rate, start + (target - origin) / rate)

    def at(self, t: float) -> Tuple[float, float]:
        """``(d0, d0')`` at time t (s, 1)."""
        if t >= self.end:
            return self.target, 0.0
        return self.origin + self.rate * (t - self.start), self.rate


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
