"""Stepping loops: the hot loop of the master algorithm, in Python or in C.

The master algorithm (:mod:`orchestrator.algorithm`) initializes, builds the *plan* of
one communication step (per stage: the input fills, the casts into typed input
buffers, the ``fmi2Set*`` calls, the ``fmi2DoStep`` calls, the ``fmi2Get*`` calls, the
casts out of typed output buffers) and hands it to a loop, which steps from the
start to the stop time:

* ``python`` (:mod:`.reference`): the reference, in plain Python over ctypes;
* ``native`` (:mod:`.native`): the same loop in C (``native.c``), compiled on first use
  into the per-user cache (:mod:`..cache`; a C compiler is needed), calling the FMI functions that fmpy
  loaded through their addresses.

Both make the same FMI calls, in the same order, with the same arguments (the same
time points, to the bit: a tick count becomes seconds by one division, an announced
event time becomes a tick by the exact rule of
:func:`teleopmodels.timebase.ticks_at_or_after`), so a run gives the same bytes with
either. ``auto`` (the default) is ``native`` where it can be built, else ``python``.

A loop hands the observers its rows in blocks (:class:`Block`): after every step the
tick and the whole value vector become one row, and the block goes to every
observer's ``on_steps`` when it holds :data:`BLOCK` rows, when :data:`HANDOVER_SECONDS`
(or the run's ``Stepping.handover``: a live console asks for more) of wall time have
passed since the last hand-over (read every 64 steps), and when the
loop ends for any reason (stop time, interrupt, failed call), before that is
reported. So the observers never make the loop return to Python per step.

A paced run (:mod:`.pacing`) holds each communication point back until its wall
time, in either loop (the C loop without returning to Python).
"""
from __future__ import annotations

import ctypes
import logging
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from .pacing import Pace

LOG = logging.getLogger("orchestrator")

#: The loops a run can use (``auto`` picks one, see the module doc).
LOOPS = ("auto", "python", "native")
#: Rows in a block handed to the observers.
BLOCK = 4096
#: Longest wall time (s) between two hand-overs of rows to the observers.
HANDOVER_SECONDS = 0.5
#: A ``pause_at`` that no run reaches.
NEVER = (1 << 63) - 1


class ModelTerminated(Exception):
    """An FMU ended its own simulation: a step returned fmi2Discard and the FMU reports
    ``fmi2Terminated`` (FMI 3.0: ``terminateSimulation``, the ``flag`` named). Not an error: the run ends at the communication point before
    that step (``instance``, its ``fmi2LastSuccessfulTime`` ``last_successful_time``
    (s), and the time ``t`` (s) the step started at)."""

    def __init__(self, instance: str, last_successful_time: float, t: float, flag: str = "fmi2Terminated") -> None:
        super().__init__(f"{instance} ended its simulation ({flag}) at t = {last_successful_time:.9g} s; "
                         f"the run ends at the communication point before, t = {t:.9g} s")
        self.instance, self.last_successful_time, self.t = instance, last_successful_time, t


@dataclass
class Stepping:
    """Where a loop steps and where it is: the experiment's ``start``, ``stop``,
    nominal ``step`` and ``min_step`` (ticks), the value-vector entries of the
    ``next_event_time`` outputs that shorten a step (``events``; empty: the nominal
    grid only), the flag that ends the run after the step in progress (``halt``, set
    from a signal handler), the tick reached and the steps taken so far, the
    real-time pacing (:class:`.pacing.Pace`; None: as fast as it goes), and the tick
    at whose first point at or after it the loop returns (``pause_at``: live inputs are
    due there; another thread may lower it)."""

    start: int
    stop: int
    step: int
    min_step: int
    events: list[int]
    halt: ctypes.c_int32 = field(default_factory=ctypes.c_int32)
    ticks: int = 0
    steps: int = 0
    pace: "Pace | None" = None
    pause_at: ctypes.c_int64 = field(default_factory=lambda: ctypes.c_int64(NEVER))
    #: Longest wall time (s) between two hand-overs of rows to the observers.
    handover: float = HANDOVER_SECONDS


class Block:
    """The rows a loop fills and hands to the observers: ``ticks`` (int64) and
    ``rows`` (float64, one value vector per row), :data:`BLOCK` rows each."""

    def __init__(self, width: int, observers: Sequence) -> None:
        self.ticks = np.zeros(BLOCK, dtype=np.int64)
        self.rows = np.zeros((BLOCK, width))
        self._observers = list(observers)

    def deliver(self, n: int) -> None:
        """Hand the first ``n`` rows to every observer, also when one of them fails
        (a full disk under one result file leaves the metrics whole): the first
        failure is raised after the others have seen the rows."""
        if not n:
            return
        ticks, rows = self.ticks[:n], self.rows[:n]
        failures = []
        for obs in self._observers:
            try:
                obs.on_steps(ticks, rows)
            except Exception as exc:  # noqa: BLE001 - raised below, after the others
                failures.append(exc)
        if failures:
            raise failures[0]


def choose(name: str) -> str:
    """The loop ``name`` stands for: ``auto`` is ``native`` when its library can be
    built and loaded (else ``python``, saying why in the log); ``native`` raises
    :class:`~orchestrator.build.BuildError` when it cannot be."""
    from . import native

    if name == "python":
        return name
    reason = native.unavailable()
    if reason is None:
        return "native"
    if name == "native":
        from ..build import BuildError
        raise BuildError(f"the native loop is not available: {reason}")
    LOG.info("the native loop is not available (%s): stepping in Python", reason.splitlines()[0])
    return "python"


def dry(plan):
    """``plan`` with every FMI call replaced by one that does nothing (a C function
    where the native library builds, so the Python loop still pays its ctypes call):
    stepped, it measures a loop's own cost (``bench``)."""
    from .native import no_ops

    c = no_ops()
    transfer, step = c if c is not None else ((lambda *args: 0), (lambda *args: 0))
    return [(stage, fills, casts_in, [(transfer, *rest) for _, *rest in sets],
             [(step, *rest) for _, *rest in steps], [(transfer, *rest) for _, *rest in gets], casts_out)
            for stage, fills, casts_in, sets, steps, gets, casts_out in plan]


def fallback_note(asked: str, chosen: str) -> str:
    """Why ``auto`` stepped in Python (``""`` when it did not)."""
    if asked != "auto" or chosen != "python":
        return ""
    from . import native
    return f" (the native loop is not available: {(native.unavailable() or '').splitlines()[0]})"


def run(name: str, plan, values: np.ndarray, stepping: Stepping, block: Block, profile: dict | None) -> None:
    """Step with the loop ``name`` (``python`` or ``native``) until the stop time, a halt,
    the first point at or after ``stepping.pause_at``, or a failure (raised: :class:`~orchestrator.slave.SlaveError`,
    :class:`ModelTerminated`); ``profile`` (instance -> s), when
    given, gathers the time inside each instance's calls."""
    if name == "native":
        from . import native
        native.run(plan, values, stepping, block, profile)
    else:
        from . import reference
        reference.run(plan, values, stepping, block)
