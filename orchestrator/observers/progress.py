"""Progress of a run: the fraction of its span done, reported with each block of steps.

One observer for every place that shows progress; where it goes is the ``report``
callback: :class:`TerminalBar` (a run on a terminal) or a study's per-variant bars.
"""
from __future__ import annotations

import sys
import time
from typing import Callable, Mapping

import numpy as np

from teleopmodels.timebase import to_seconds

class Progress:
    """Calls ``report(fraction)`` at the start (0), with every block of steps the loop
    hands over (at least every half second), and at the end (1 if the run reached its
    stop time); then ``done()`` if given."""

    needs = ()

    def __init__(self, start: int, stop: int, report: Callable[[float], None],
                 done: Callable[[], None] | None = None) -> None:
        self._start, self._span = start, stop - start
        self._report, self._done = report, done
        self._ticks = start

    def on_start(self, index: Mapping[str, int], ticks: int, values: np.ndarray) -> None:
        self._report(0.0)

    def on_steps(self, ticks: np.ndarray, rows: np.ndarray) -> None:
        self._ticks = int(ticks[-1])
        self._report((self._ticks - self._start) / self._span)

    def on_end(self, error: BaseException | None) -> None:
        self._report(1.0 if error is None else (self._ticks - self._start) / self._span)
        if self._done is not None:
            self._done()


class TerminalBar:
    """A rich progress bar on standard error when it is a terminal, shown once the run
    has taken a second (short runs print nothing); a ``report`` for :class:`Progress`.
    ``note()``, when given, is shown after the label (a paced run's lag)."""

    def __init__(self, label: str, stop_seconds: float, note: Callable[[], str] | None = None) -> None:
        self._label, self._end, self._note = label, stop_seconds, note
        self._enabled = sys.stderr.isatty()
        self._t0 = time.perf_counter()
        self._progress = None
        self._task = None

    def __call__(self, fraction: float) -> None:
        if not self._enabled:
            return
        if self._progress is None:
            if time.perf_counter() - self._t0 < 1.0:
                return
            from rich.progress import BarColumn, Progress as RichProgress, TextColumn, TimeRemainingColumn
            self._progress = RichProgress(TextColumn("{task.description}"), BarColumn(),
                                          TextColumn("{task.percentage:.0f} % of {task.fields[end]:g} s"),
                                          TimeRemainingColumn(), transient=True)
            self._progress.start()
            self._task = self._progress.add_task(self._label, total=1.0, end=self._end)
        label = f"{self._label} {self._note()}" if self._note else self._label
        self._progress.update(self._task, completed=fraction, description=label)

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()


def terminal_progress(label: str, start: int, stop: int, note: Callable[[], str] | None = None) -> Progress:
    """The :class:`Progress` of a run shown as a :class:`TerminalBar` (with ``note()``)."""
    bar = TerminalBar(label, to_seconds(stop), note)
    return Progress(start, stop, bar, bar.close)
