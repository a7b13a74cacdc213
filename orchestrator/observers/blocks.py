"""Fixed blocks of rows: what an observer gathers from the loop's variable hand-overs.

The stepping loop hands rows over in blocks whose ends depend on the wall clock
(:mod:`orchestrator.loops`); an observer whose output must not depend on them (a sum
accumulated block by block, a file's row groups) gathers the rows it keeps into
blocks of its own, of a fixed size, and works on each when it is full.
"""
from __future__ import annotations

from typing import Callable

import numpy as np


class FixedBlocks:
    """Rows of ``width`` values with their int64 ticks, gathered into blocks of
    ``size`` rows; ``full(ticks, rows)`` gets each block when it is full and the rest
    at :meth:`drain` (views of this buffer: it may not keep them)."""

    def __init__(self, size: int, width: int, full: Callable[[np.ndarray, np.ndarray], None]) -> None:
        self.ticks = np.empty(size, np.int64)
        self.rows = np.empty((size, width))
        self.n = 0
        self._full = full

    def add(self, ticks: np.ndarray, rows: np.ndarray) -> None:
        """Append ``rows`` (one per tick of ``ticks``), handing over every block filled."""
        size, i = len(self.ticks), 0
        while i < len(ticks):
            k = min(size - self.n, len(ticks) - i)
            self.ticks[self.n:self.n + k] = ticks[i:i + k]
            self.rows[self.n:self.n + k] = rows[i:i + k]
            self.n += k
            i += k
            if self.n == size:
                self.drain()

    def drain(self) -> None:
        """Hand over the rows gathered so far (nothing if none)."""
        n, self.n = self.n, 0
        if n:
            self._full(self.ticks[:n], self.rows[:n])
