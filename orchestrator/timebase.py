"""Simulation time as an exact integer count of ticks.

The master algorithm never accumulates time by floating ``+=``: it keeps an integer
tick count and converts to seconds by one correctly rounded division, so 30 000
steps of 1 ms end exactly on 30.0 s and a time that is a whole number of ticks
(10.0 s, 0.001 s) is represented exactly as far as a double allows.
"""
from __future__ import annotations

from fractions import Fraction
from math import ceil, isfinite

#: Ticks per second: 1 ns resolution, like libcosim.
TICKS_PER_SECOND = 1_000_000_000


def to_seconds(ticks: int) -> float:
    """The double nearest to ``ticks`` ticks, in seconds."""
    return ticks / TICKS_PER_SECOND


def to_ticks(seconds: float, what: str) -> int:
    """Ticks of a duration or instant given in a scenario; it must be whole ticks.

    ``what`` names the value in the error (for example the scenario's JSON path).
    """
    ticks = round(Fraction(repr(seconds)) * TICKS_PER_SECOND)
    if abs(ticks - Fraction(repr(seconds)) * TICKS_PER_SECOND) > Fraction(1, 1000):
        raise ValueError(f"{what}: {seconds!r} s is not a whole number of {1e9 / TICKS_PER_SECOND:g} ns ticks")
    return ticks


#: An announced instant this close to a tick (in ticks) is that tick: a double holds
#: a whole number of nanoseconds only to within its rounding (0.207405307 s is stored
#: a hair above or below), and a delivery announced at ``n / 1e9`` must land on tick n.
_SAME_TICK = Fraction(1, 1000)


def ticks_at_or_after(seconds: float) -> int | None:
    """The first tick at or after an instant an FMU announced (the nearest tick when
    the instant is within a thousandth of a tick of it); ``None`` if not finite."""
    if not isfinite(seconds):
        return None
    exact = Fraction(seconds) * TICKS_PER_SECOND
    nearest = round(exact)
    return nearest if abs(exact - nearest) <= _SAME_TICK else ceil(exact)
