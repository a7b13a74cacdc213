"""An in-memory table of the recorded rows: the writer for scripts and tests that
want the time series as arrays rather than files (not a result format)."""
from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from teleopmodels.timebase import to_seconds

from . import Column


class Table:
    """Keeps every block; :meth:`table` joins them."""

    format = "memory"

    def __init__(self) -> None:
        self.columns: list[str] = []
        self._ticks: list[np.ndarray] = []
        self._blocks: list[np.ndarray] = []

    def open(self, columns: Sequence[Column], metadata: Mapping[str, str]) -> None:
        self.columns = [c.name for c in columns]

    def write(self, ticks: np.ndarray, values: np.ndarray) -> None:
        self._ticks.append(ticks.copy())
        self._blocks.append(values.copy())

    def flush(self) -> None:
        """Nothing to do."""

    def close(self, complete: bool) -> None:
        """Nothing to do: the rows stay readable."""

    def ticks(self) -> np.ndarray:
        """The recorded instants in 1 ns ticks (int64)."""
        return np.concatenate(self._ticks) if self._ticks else np.empty(0, np.int64)

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        """Times (s) and the recorded values, one row per recorded point."""
        data = np.concatenate(self._blocks) if self._blocks else np.empty((0, len(self.columns)))
        return to_seconds(self.ticks()), data
