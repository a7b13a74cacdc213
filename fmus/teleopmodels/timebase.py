"""The one time base of the project: simulation time as an integer count of 1 ns ticks.

The master algorithm and the FMUs that schedule events (the packet network) count
time in the same ticks, so that a packet sent at ``s`` with delay ``d`` is delivered,
and the master's step ends, on exactly the tick ``s + d``. Time is never accumulated
by floating ``+=``: a tick count is converted to seconds by one correctly rounded
division, so 30 000 steps of 1 ms end exactly on 30.0 s.

Three conversions from seconds, each for its own kind of value:

* :func:`to_ticks` - a duration or instant *given* in a scenario: it must be a whole
  number of ticks (its decimal text, read exactly, within :data:`SAME_TICK`);
* :func:`nearest_tick` - an instant or duration a model *computed* (a random jitter,
  a trace row): the nearest tick;
* :func:`ticks_at_or_after` - an instant an FMU *announced* (``next_event_time``): the
  first tick at or after it, or the tick it is within :data:`SAME_TICK` of.
"""
from __future__ import annotations

from fractions import Fraction
from math import ceil, isfinite

#: Ticks per second: 1 ns resolution, like libcosim.
TICKS_PER_SECOND = 1_000_000_000

#: A value this close to a tick (in ticks) is that tick: a double holds a whole number
#: of nanoseconds only to within its rounding (0.207405307 s is stored a hair above or
#: below), and a delivery announced at ``n / 1e9`` must land on tick n.
SAME_TICK = Fraction(1, 1000)


class NotWholeTicks(ValueError):
    """A time given in seconds that is not a whole number of ticks."""


def to_seconds(ticks: int) -> float:
    """The double nearest to ``ticks`` ticks, in seconds."""
    return ticks / TICKS_PER_SECOND


def to_ticks(seconds: float) -> int:
    """Ticks of a duration or instant given in seconds; it must be whole ticks
    (:class:`NotWholeTicks` otherwise)."""
    exact = Fraction(repr(seconds)) * TICKS_PER_SECOND
    ticks = round(exact)
    if abs(ticks - exact) > SAME_TICK:
        raise NotWholeTicks(f"{seconds!r} s is not a whole number of {1e9 / TICKS_PER_SECOND:g} ns ticks")
    return ticks


def nearest_tick(seconds: float) -> int:
    """The tick nearest to a computed instant or duration (s)."""
    return round(seconds * TICKS_PER_SECOND)


def ticks_at_or_after(seconds: float) -> int | None:
    """The first tick at or after an instant an FMU announced (the nearest tick when
    the instant is within :data:`SAME_TICK` of it); ``None`` if not finite."""
    if not isfinite(seconds):
        return None
    exact = Fraction(seconds) * TICKS_PER_SECOND
    nearest = round(exact)
    return nearest if abs(exact - nearest) <= SAME_TICK else ceil(exact)
