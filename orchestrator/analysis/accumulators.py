"""Accumulators of a signal's statistics, fed block by block in time order: each
gives the same result whatever the blocks' boundaries (the last sample of a block
joins the first of the next).

Integrals over time use the trapezoidal rule on the samples, so a variable step
weighs every sample by the time it covers. A window ``[a, b]`` uses the samples with
``a <= t <= b``.
"""
from __future__ import annotations

from math import inf, nan

import numpy as np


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


class WindowRange:
    """The peak-to-peak range ``max x - min x`` over the samples in ``[a, b]`` (NaN if none)."""

    def __init__(self, a: float, b: float) -> None:
        self.a, self.b, self.low, self.high = a, b, inf, -inf

    def add(self, t: np.ndarray, x: np.ndarray) -> None:
        m = (t >= self.a) & (t <= self.b)
        if m.any():
            self.low, self.high = min(self.low, float(x[m].min())), max(self.high, float(x[m].max()))

    @property
    def range(self) -> float:
        return self.high - self.low if self.high >= self.low else nan


class Slope:
    """``(x(t_last) - x(t_a)) / (t_last - t_a)``, ``t_a`` the first sample at or after
    ``a``: the average rate of change from ``a`` to the end (None before two samples)."""

    def __init__(self, a: float) -> None:
        self.a = a
        self._first: tuple[float, float] | None = None
        self._last: tuple[float, float] | None = None

    def add(self, t: np.ndarray, x: np.ndarray) -> None:
        m = np.flatnonzero(t >= self.a)
        if not len(m):
            return
        if self._first is None:
            self._first = (float(t[m[0]]), float(x[m[0]]))
        self._last = (float(t[-1]), float(x[-1]))

    @property
    def value(self) -> float | None:
        if self._first is None or self._last[0] == self._first[0]:
            return None
        return (self._last[1] - self._first[1]) / (self._last[0] - self._first[0])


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
