"""The recorder: the chosen outputs at the recorded points, streamed to result writers.

Which points: every communication point, or with an ``interval`` the first
communication point at or after each instant ``start + k interval`` (the grid
instant itself whenever the interval is a whole number of nominal steps, since the
master's step always returns to its grid), and always the last point: the stop time,
or where a run that was stopped or failed ended (so a stopped run and its replay to
that point end on the same row). Rows are kept
in a block of :data:`BLOCK` rows and handed to every writer when the block is full
and at least about once a second of wall time (:data:`FLUSH_SECONDS`; a paced run
asks for every hand-over, so that no hand-over formats much at once), then at the
end of the run (also when it failed), so a run that is killed leaves every row up to
its last flush.
"""
from __future__ import annotations

import time
from typing import Mapping, Sequence

import numpy as np

from ..writers import Column, Writer
from .blocks import FixedBlocks

#: Rows per block handed to the writers.
BLOCK = 8192
#: Wall time (s) after which recorded rows are written at the next hand-over of the
#: loop (at most half a second later: a row waits at most a second).
FLUSH_SECONDS = 0.5


class Recorder:
    """Records ``columns`` (``instance.variable``) to ``writers``, handing them rows
    when ``flush`` s of wall time have passed since the last time (at a hand-over)."""

    def __init__(self, columns: Sequence[Column], writers: Sequence[Writer], start: int, stop: int,
                 interval: int | None = None, metadata: Mapping[str, str] | None = None,
                 flush: float = FLUSH_SECONDS) -> None:
        self.needs = tuple(c.name for c in columns)
        self._columns, self._writers = list(columns), list(writers)
        self._start, self._stop, self._interval = start, stop, interval
        self._metadata = dict(metadata or {})
        self._block = FixedBlocks(BLOCK, len(columns), self._write)
        self._key = -1  # the recording interval a row was last taken in (the first is 0)
        self._untaken: tuple[np.ndarray, np.ndarray] | None = None  # the last point, when not recorded
        self._flush, self._flushed = flush, time.monotonic()

    def on_start(self, index: Mapping[str, int], ticks: int, values: np.ndarray) -> None:
        self._pick = np.array([index[name] for name in self.needs], dtype=np.intp)
        for w in self._writers:
            w.open(self._columns, self._metadata)
        self.on_steps(np.array([ticks], np.int64), values[np.newaxis])

    def on_steps(self, ticks: np.ndarray, rows: np.ndarray) -> None:
        if self._interval is None:
            self._block.add(ticks, rows[:, self._pick])
        else:
            # a row is recorded when it is the first in a new interval (or the stop time)
            keys = (ticks - self._start) // self._interval
            previous = np.concatenate(([self._key], keys[:-1]))
            taken = np.flatnonzero((keys != previous) | (ticks == self._stop))
            self._key = int(keys[-1])
            if len(taken):
                self._block.add(ticks[taken], rows[np.ix_(taken, self._pick)])
            last = len(ticks) - 1
            self._untaken = None if len(taken) and taken[-1] == last else (ticks[last:].copy(), rows[last:, self._pick])
        if self._block.n and time.monotonic() - self._flushed >= self._flush:
            self._block.drain()

    def _write(self, ticks: np.ndarray, rows: np.ndarray) -> None:
        for w in self._writers:
            w.write(ticks, rows)
            w.flush()
        self._flushed = time.monotonic()

    def drain(self) -> None:
        """Hand every row held to the writers now (a step-wise run reading its table)."""
        self._block.drain()

    def on_end(self, error: BaseException | None) -> None:
        try:
            if self._untaken is not None:
                self._block.add(*self._untaken)
            self._block.drain()
        finally:
            for w in self._writers:
                w.close(error is None)
