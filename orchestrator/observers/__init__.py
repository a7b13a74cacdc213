"""Observers: what watches a run, and what it may assume.

The master algorithm (:mod:`orchestrator.algorithm`) calls every observer, in the
order given, at these points and no others:

1. ``needs`` is read when the algorithm is made: the outputs (``instance.variable``)
   the observer reads. The master reads them from the FMUs at every communication
   point, beside what the connections need.
2. ``on_start(index, ticks, values)`` once, after initialization: ``index`` maps each
   output read to its place in ``values``, the master's value vector, which holds
   the values at the start time ``ticks``.
3. ``on_steps(ticks, rows)`` with the communication steps done since the last call,
   in time order, each with every stage of the step done: ``ticks`` (int64) the
   communication points reached, ``rows`` (one row per tick) the value vector at
   each. The stepping loop hands them over in blocks (:mod:`orchestrator.loops`: at
   most 4096 rows, at least every half second of wall time, and at the end), so an
   observer's work is per block, not per step, and its results must not depend on
   where the blocks end. Both arrays are the loop's own buffers: read them, copy from
   them, never keep or change them.
4. ``on_end(error)`` once for every observer whose ``on_start`` was called, at the
   end of the run: ``error`` is ``None`` when the run reached its stop time, else
   the exception that ended it (a failed FMU call, an interrupt), which the master
   raises again after every ``on_end``. What an observer wrote must then be
   complete and on disk.

Ticks are 1 ns integers (:mod:`teleopmodels.timebase`). The observers here: the
:class:`~.recorder.Recorder` (the time series, to result writers), the
:class:`~.progress.Progress` reporter, and the metrics accumulator
(:class:`orchestrator.analysis.metrics.MetricsObserver`). A new observer is one new
module, handed to :func:`orchestrator.runner.simulate` or ``run_scenario``.
"""
from __future__ import annotations

from typing import Mapping, Protocol, Sequence

import numpy as np


class Observer(Protocol):
    """Something that watches a run (see the module doc for the call order)."""

    needs: Sequence[str]

    def on_start(self, index: Mapping[str, int], ticks: int, values: np.ndarray) -> None: ...
    def on_steps(self, ticks: np.ndarray, rows: np.ndarray) -> None: ...
    def on_end(self, error: BaseException | None) -> None: ...
