"""The reference stepping loop, in Python (see :mod:`orchestrator.loops`).

Per communication step: the next communication point (the nominal grid, or an
earlier announced event, at least ``min_step`` on unless that passes the stop time);
then per stage the input fills, the casts in, the sets, the steps, the gets and the
casts out, each call's status checked; then, paced, the wait for the point's wall
time (:func:`.pacing.wait`); then the row. The native loop
(``native.c``) is this loop in C, and must stay so.
"""
from __future__ import annotations

from time import monotonic as clock  # the hand-over interval's clock

import numpy as np

from teleopmodels.timebase import TICKS_PER_SECOND, ticks_at_or_after

from . import BLOCK, Block, ModelTerminated, Stepping, pacing

#: The status Discard (fmi2Discard, fmi3Discard): a step not done, or a model's end
#: (FMI 2.0: with fmi2Terminated; FMI 3.0: ``terminateSimulation``, :mod:`..slave3`).
DISCARD = 2


def step_failed(slave, status: int, t: float, h: float) -> None:
    """Raise what a failed step of ``slave`` from ``t`` over ``h`` (s) means: the
    model's own end (:class:`ModelTerminated`), or an error."""
    last = slave.ended_itself() if status == DISCARD else None
    if last is not None:
        raise ModelTerminated(slave.name, last, t, slave.END_FLAG)
    slave.fail(slave.step_call(h), status, t)


def run(plan, values: np.ndarray, s: Stepping, block: Block) -> None:
    take = values.take  # the method: numpy's module-level take adds a Python layer
    copyto = np.copyto
    events = s.events or None
    start, stop, step, min_step, halt, pace, pause_at = s.start, s.stop, s.step, s.min_step, s.halt, s.pace, s.pause_at
    block_ticks, block_rows = block.ticks, block.rows
    ticks, steps, r = s.ticks, s.steps, 0
    last_event, event_tick = None, None
    handover = s.handover
    deadline = clock() + handover
    try:
        while ticks < stop and not halt.value:
            nxt = min(start + ((ticks - start) // step + 1) * step, stop)
            if events is not None:
                ev = min(values[i] for i in events)
                if ev != last_event:
                    last_event, event_tick = ev, ticks_at_or_after(ev)
                if event_tick is not None and ticks < event_tick < nxt:
                    nxt = event_tick
            if nxt - ticks < min_step and nxt != stop:
                nxt = min(ticks + min_step, stop)
            t, h = ticks / TICKS_PER_SECOND, (nxt - ticks) / TICKS_PER_SECOND
            for _, fills, casts_in, sets, stepping, gets, casts_out in plan:
                for buf, idx in fills:
                    take(idx, out=buf, mode="clip")
                for dst, src in casts_in:
                    copyto(dst, src, casting="unsafe")
                for fn, args, name, slave in sets:
                    status = fn(*args)
                    if status > 1:
                        slave.fail(name, status, t)
                for fn, comp, slave in stepping:
                    status = fn(comp, t, h, 1)
                    if status > 1:
                        step_failed(slave, status, t, h)
                for fn, args, name, slave in gets:
                    status = fn(*args)
                    if status > 1:
                        slave.fail(name, status, t + h)
                for dst, src in casts_out:
                    copyto(dst, src, casting="unsafe")
            on_time = pace is None or pacing.wait(pace, start, nxt)
            ticks = nxt
            steps += 1
            block_ticks[r] = ticks
            block_rows[r] = values
            r += 1
            if not on_time:
                raise pacing.behind(pace)
            if ticks >= pause_at.value and ticks < stop:
                break
            if r == BLOCK or (not r & 63 and clock() >= deadline):
                n, r, deadline = r, 0, clock() + handover  # reset first: a failed hand-over is not redone
                block.deliver(n)
    finally:
        s.ticks, s.steps = ticks, steps
        block.deliver(r)
