"""Real-time pacing: simulated time never ahead of the wall clock times a factor.

A paced run holds each communication point back until its wall time: after the step
to tick ``n`` is computed, the loop waits until ``wall0 + (n - start) / rtf`` (s, on
the monotonic clock; ``wall0`` is the clock when the loop began stepping), and only
then takes the point as reached, hands its row on and steps again. So the values of
simulated time ``t`` exist no earlier than wall time ``t / rtf`` after the start, and
an input set between steps (a person at the master) takes effect at the point whose
wall time has come. Pacing only waits: a paced run gives the same bytes as an unpaced
one.

After each step the loop measures its *lag*: how far past the point's wall time it
took the point (the sleep's own overshoot included). A step whose computation ended
past its wall time is *late*; consecutive late steps are one *overrun*, whose length is
the wall time from the first late point's due time to the last one's taking. With a
``strict`` bound (s), the run ends as failed at the first point whose lag exceeds it.
A run held between two points (a person pressed Pause: :func:`held`) resumes with every
later point due that much later.

:class:`Pace` holds the settings and the statistics; the Python loop updates it through
:func:`wait`, the C loop (``native.c``, ``pace_point``) through the same structure, by
the same rules. Lags go into a histogram of :data:`BINS` bins, 100 per decade from
:data:`FLOOR` s (the first bin: a lag at or below it), from which :func:`summary` takes
the 99th percentile (the upper edge of its bin: within 2.3 %).
"""
from __future__ import annotations

import ctypes
import math
import time

from teleopmodels.timebase import TICKS_PER_SECOND

#: How often (s of wall time) a paced run hands its rows over: often, so that what the
#: observers do with them (a CSV formats every row) is a little at a time, never a
#: stall of many points at once.
HANDOVER = 1 / 120
#: Lags at or below this (s) are the first bin; above, 100 bins per decade.
FLOOR = 1e-7
PER_DECADE = 100
#: Bins of the lag histogram: the first, then 10 decades (to 1000 s; longer lags in the last).
BINS = 1 + 10 * PER_DECADE


class FellBehind(RuntimeError):
    """A strictly paced run whose lag passed its bound."""


class Pace(ctypes.Structure):
    """The settings and statistics of a paced run (shared with ``native.c``): the
    real-time factor ``rtf`` (simulated seconds per wall second), the ``strict`` lag
    bound (s; 0: none), and what the loop measured."""

    _fields_ = [("rtf", ctypes.c_double), ("strict", ctypes.c_double),
                ("started", ctypes.c_int32), ("in_overrun", ctypes.c_int32), ("wall0", ctypes.c_double),
                ("points", ctypes.c_int64), ("lag_sum", ctypes.c_double), ("lag_max", ctypes.c_double),
                ("late", ctypes.c_int64), ("overruns", ctypes.c_int64), ("overrun_due", ctypes.c_double),
                ("longest_overrun", ctypes.c_double), ("last_wall", ctypes.c_double),
                ("behind_tick", ctypes.c_int64), ("behind_by", ctypes.c_double),
                ("histogram", ctypes.c_int64 * BINS)]

    @classmethod
    def of(cls, rtf: float = 1.0, strict: float | None = None) -> "Pace":
        """Pacing at ``rtf`` times real time, failing past a lag of ``strict`` s if given."""
        if not (rtf > 0 and math.isfinite(rtf)):
            raise ValueError(f"the real-time factor must be positive and finite, got {rtf!r}")
        if strict is not None and not (strict > 0 and math.isfinite(strict)):
            raise ValueError(f"the strict lag bound must be positive and finite (s), got {strict!r}")
        return cls(rtf=rtf, strict=strict or 0.0)


def asked(realtime: float | None, strict: float | None) -> Pace | None:
    """The pacing the Python API's ``realtime`` (factor; None: unpaced) and ``strict``
    (lag bound, s) ask for; a bound without a factor is a :class:`ValueError`."""
    if strict is not None and realtime is None:
        raise ValueError("strict bounds the lag of a paced run: give realtime too")
    return Pace.of(realtime, strict) if realtime is not None else None


def _bin(lag: float) -> int:
    if lag <= FLOOR:
        return 0
    return min(1 + int(PER_DECADE * math.log10(lag / FLOOR)), BINS - 1)


def wait(pace: Pace, start: int, tick: int, clock=time.monotonic) -> bool:
    """Hold the point ``tick`` (the run began at ``start``) back until its wall time,
    then record its lag; False when a strict bound is passed (``behind_tick`` and
    ``behind_by`` say where and by how much)."""
    now = clock()
    if not pace.started:
        pace.started, pace.wall0 = 1, now
    due = pace.wall0 + (tick - start) / TICKS_PER_SECOND / pace.rtf
    late = now > due
    if not late:
        time.sleep(due - now)
        now = clock()
    lag = max(now - due, 0.0)
    pace.points += 1
    pace.lag_sum += lag
    pace.lag_max = max(pace.lag_max, lag)
    pace.histogram[_bin(lag)] += 1
    if late:
        pace.late += 1
        if not pace.in_overrun:
            pace.in_overrun, pace.overruns, pace.overrun_due = 1, pace.overruns + 1, due
        pace.longest_overrun = max(pace.longest_overrun, now - pace.overrun_due)
    else:
        pace.in_overrun = 0
    pace.last_wall = now
    if pace.strict > 0 and lag > pace.strict:
        pace.behind_tick, pace.behind_by = tick, lag
        return False
    return True


def retime(pace: Pace, start: int, tick: int, rtf: float) -> None:
    """Pace at ``rtf`` from the point ``tick`` on (the run began at ``start``): that
    point stays due when it was, the later ones come at the new factor."""
    if not (rtf > 0 and math.isfinite(rtf)):
        raise ValueError(f"the real-time factor must be positive and finite, got {rtf!r}")
    if pace.started:
        span = (tick - start) / TICKS_PER_SECOND
        pace.wall0 += span / pace.rtf - span / rtf
    pace.rtf = rtf


def held(pace: Pace, seconds: float) -> None:
    """The run was held ``seconds`` of wall time between two points (paused): every
    later point is due that much later."""
    if pace.started:
        pace.wall0 += seconds


def behind(pace: Pace) -> FellBehind:
    """The error of a strictly paced run that passed its bound."""
    return FellBehind(f"fell behind real time by {pace.behind_by:.6g} s at t = "
                      f"{pace.behind_tick / TICKS_PER_SECOND:.9g} s (the strict bound is {pace.strict:.6g} s)")


def summary(pace: Pace, start: int, reached: int) -> dict:
    """What ``run.json`` says of a paced run: the factor asked and achieved (simulated
    over wall time since the loop began), the lag's mean, 99th percentile and maximum
    (s), the late points, the overruns and the longest (s), the strict bound."""
    counts = list(pace.histogram)
    p99 = 0.0
    if pace.points:
        need, seen = math.ceil(0.99 * pace.points), 0
        for k, c in enumerate(counts):
            seen += c
            if seen >= need:
                p99 = FLOOR * 10 ** (k / PER_DECADE)
                break
    wall = pace.last_wall - pace.wall0 if pace.started else 0.0
    return {"rtf": pace.rtf, "achieved_rtf": (reached - start) / TICKS_PER_SECOND / wall if wall > 0 else None,
            "points": pace.points, "lag_mean_s": pace.lag_sum / pace.points if pace.points else 0.0,
            "lag_p99_s": p99, "lag_max_s": pace.lag_max, "late_points": pace.late, "overruns": pace.overruns,
            "longest_overrun_s": pace.longest_overrun, "strict_s": pace.strict or None}
