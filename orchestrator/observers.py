"""What is recorded during a run: the time series, and a progress bar.

Observers are called by the master algorithm at the start, after every step and
at the end (also when a run fails, so what was recorded so far is written).
"""
from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Sequence

import numpy as np

from .timebase import to_seconds

_CHUNK = 8192


def write_atomically(path: Path, data: str | bytes) -> None:
    """Write ``path`` through a temporary file in the same folder and a rename, so a
    reader never sees a half-written file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        umask = os.umask(0)
        os.umask(umask)
        os.fchmod(fd, 0o666 & ~umask)  # mkstemp makes 0600; results are ordinary files
        with os.fdopen(fd, "wb") as f:
            f.write(data.encode() if isinstance(data, str) else data)
        os.replace(tmp, path)
    except BaseException:
        os.unlink(tmp)
        raise


class TimeSeriesRecorder:
    """Records the chosen columns of the value vector at every communication point.

    :meth:`table` returns ``(time, values)``; if ``csv_path`` is given the series is
    written there at the end of the run (column ``time``, then one column per
    variable), each number in shortest round-trip form so the file is exact.
    """

    def __init__(self, columns: Sequence[str], all_columns: Sequence[str], csv_path: Path | None = None) -> None:
        index = {c: i for i, c in enumerate(all_columns)}
        self.columns = list(columns)
        self._pick = np.array([index[c] for c in columns], dtype=np.intp)
        self._chunks: list[np.ndarray] = []
        self._ticks: list[int] = []
        self._row = _CHUNK
        self.csv_path = csv_path

    def on_start(self, ticks: int, values: np.ndarray) -> None:
        self.on_step(ticks, values)

    def on_step(self, ticks: int, values: np.ndarray) -> None:
        if self._row == _CHUNK:
            self._chunks.append(np.empty((_CHUNK, len(self._pick))))
            self._row = 0
        np.take(values, self._pick, out=self._chunks[-1][self._row], mode="clip")
        self._row += 1
        self._ticks.append(ticks)

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        """Times (s) and the recorded values, one row per communication point."""
        n = len(self._ticks)
        data = np.concatenate(self._chunks)[:n] if self._chunks else np.empty((0, len(self._pick)))
        return np.array([to_seconds(k) for k in self._ticks]), data

    def on_end(self) -> None:
        if self.csv_path is not None:
            t, data = self.table()
            lines = [",".join(["time"] + self.columns)]
            lines += [",".join(map(repr, row)) for row in np.column_stack([t, data]).tolist()]
            write_atomically(self.csv_path, "\n".join(lines) + "\n")


class ProgressBar:
    """A rich progress bar on a terminal, shown once a run has taken a second."""

    def __init__(self, start_ticks: int, stop_ticks: int, label: str) -> None:
        self._start, self._stop, self._label = start_ticks, stop_ticks, label
        self._progress = None
        self._task = None
        self._enabled = sys.stderr.isatty()
        self._n = 0

    def on_start(self, ticks: int, values: np.ndarray) -> None:
        self._t0 = time.perf_counter()

    def on_step(self, ticks: int, values: np.ndarray) -> None:
        self._n += 1
        if not self._enabled or self._n & 255:
            return
        if self._progress is None:
            if time.perf_counter() - self._t0 < 1.0:
                return
            from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
            self._progress = Progress(TextColumn("{task.description}"), BarColumn(),
                                      TextColumn("{task.fields[now]:.2f} / {task.fields[end]:.2f} s"),
                                      TimeRemainingColumn(), transient=True)
            self._progress.start()
            self._task = self._progress.add_task(self._label, total=self._stop - self._start,
                                                 now=0.0, end=to_seconds(self._stop))
        self._progress.update(self._task, completed=ticks - self._start, now=to_seconds(ticks))

    def on_end(self) -> None:
        if self._progress is not None:
            self._progress.stop()
