"""The recorder: the chosen outputs at the recorded points, streamed to result writers.

Which points: every communication point, or with an ``interval`` the first
communication point at or after each instant ``start + k interval`` (the grid
instant itself whenever the interval is a whole number of nominal steps, since the
master's step always returns to its grid), and always the stop time. Rows are kept
in a block of :data:`BLOCK` rows and handed to every writer when the block is full
and at least once per :data:`FLUSH_SECONDS` of wall time, then at the end of the run
(also when it failed), so a run that is killed leaves every row up to its last flush.
"""
from __future__ import annotations

import time
from typing import Mapping, Sequence

import numpy as np

from ..writers import Column, Writer

#: Rows per block handed to the writers.
BLOCK = 8192
#: Longest wall time (s) a recorded row waits before it is written.
FLUSH_SECONDS = 1.0


class Recorder:
    """Records ``columns`` (``instance.variable``) to ``writers``."""

    def __init__(self, columns: Sequence[Column], writers: Sequence[Writer], start: int, stop: int,
                 interval: int | None = None, metadata: Mapping[str, str] | None = None) -> None:
        self.needs = tuple(c.name for c in columns)
        self._columns, self._writers = list(columns), list(writers)
        self._start, self._stop, self._interval = start, stop, interval
        self._metadata = dict(metadata or {})
        self._ticks = np.empty(BLOCK, np.int64)
        self._rows = np.empty((BLOCK, len(columns)))
        self._n = 0
        self._steps = 0
        self._next = start  # the next grid instant to record at
        self._flushed = time.monotonic()

    def on_start(self, index: Mapping[str, int], ticks: int, values: np.ndarray) -> None:
        self._pick = np.array([index[name] for name in self.needs], dtype=np.intp)
        for w in self._writers:
            w.open(self._columns, self._metadata)
        self.on_step(ticks, values)

    def on_step(self, ticks: int, values: np.ndarray) -> None:
        if ticks >= self._next or ticks == self._stop:
            if self._interval is not None:
                self._next = self._start + ((ticks - self._start) // self._interval + 1) * self._interval
            n = self._n
            self._ticks[n] = ticks
            values.take(self._pick, out=self._rows[n], mode="clip")
            self._n = n + 1
            if self._n == BLOCK:
                self._flush()
                return
        self._steps += 1
        # the wall clock is read every 64 steps: a row waits at most a second and 64 steps
        if not self._steps & 63 and self._n and time.monotonic() - self._flushed >= FLUSH_SECONDS:
            self._flush()

    def _flush(self) -> None:
        n = self._n
        if n:
            for w in self._writers:
                w.write(self._ticks[:n], self._rows[:n])
                w.flush()
        self._n = 0
        self._flushed = time.monotonic()

    def on_end(self, error: BaseException | None) -> None:
        try:
            self._flush()
        finally:
            for w in self._writers:
                w.close(error is None)
