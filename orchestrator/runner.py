"""One run of a scenario and what it writes under ``results/``.

``results/<scenario>/`` receives ``run.json`` (provenance, rewritten with how the
run ended), ``run.log``, the time series in every format of the recording
(``timeseries.csv`` by default; streamed, so it holds what was recorded so far when
the run fails, is interrupted or is killed) and, for a scenario with an ``analysis``
section, ``metrics.json`` and the figures ``fig2``-``fig9``. SIGINT and SIGTERM end a
run after the step in progress, with every result of the steps so far written.
"""
from __future__ import annotations

import io
import json
import logging
import math
import signal
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator, Sequence

import numpy as np

from teleopmodels.timebase import to_seconds

from . import build, loops, provenance, resolved, ssp
from .algorithm import MasterAlgorithm, RunInterrupted, RunStats
from .analysis.metrics import MetricsObserver
from .analysis.summary import print_summary, write_summary
from .files import GrowingFile, clear, locked, write_atomically
from .live_inputs import FILE as INPUTS_FILE, AppliedInputs, InputSource, RecordedInputs
from .loops import pacing
from .loops.pacing import Pace
from .observers import Observer
from .observers.progress import terminal_progress
from .observers.recorder import FLUSH_SECONDS, Recorder
from .scenario import ScenarioError, System, from_document, load, read_json, with_overrides
from .writers import FORMATS, Column
from .writers.memory import Table

LOG = logging.getLogger("orchestrator")


def load_system(file: Path | str, stop: float | None = None, step: float | None = None,
                coupling: str | None = None, record_interval: float | None = None,
                formats: Sequence[str] | None = None, c_twins: bool = False) -> System:
    """Read a scenario (building the project's FMUs it needs), or an SSP archive or
    folder, with the overrides of :func:`~orchestrator.scenario.with_overrides`.
    ``c_twins``: every model of a scenario file that has a C twin runs the twin
    (:func:`~orchestrator.build.with_c_twins`)."""
    file = Path(file)
    if file.suffix == ".ssp" or file.is_dir():
        system = ssp.load(file, build.resolve_model, step)
    elif c_twins:
        system = from_document(file, build.with_c_twins(read_json(file)), build.resolve_model)
    else:
        system = load(file, build.resolve_model)
    return with_overrides(system, stop, step, coupling, record_interval, formats)


def columns(system: System, names: Sequence[str]) -> list[Column]:
    """The recorded outputs ``names`` (``instance.variable``) described from the FMUs'
    model descriptions."""
    out = []
    for name in names:
        inst, _, var = name.partition(".")
        v = system.instances[inst].variables[var]
        declared = v.declaredType
        out.append(Column(name, v.unit or (declared.unit if declared else None) or "", v.description or "",
                          v.causality, v.type, v.displayUnit or (declared.displayUnit if declared else None) or ""))
    return out


def table_recorder(system: System, names: Sequence[str]) -> tuple[Recorder, Table]:
    """A recorder of the outputs ``names`` at the system's recording interval into an
    in-memory :class:`~orchestrator.writers.memory.Table`."""
    ex, table = system.experiment, Table()
    return Recorder(columns(system, names), [table], ex.start, ex.stop, system.recording.interval), table


def simulate(system: System, progress: bool = False, profile: bool = False,
             observers: Sequence[Observer] = (), loop: str = "auto", dry: bool = False,
             pace: Pace | None = None, inputs: InputSource | None = None) -> tuple[RunStats, Table]:
    """Run the system with its recording kept in memory (no file written), stepped by
    ``loop`` (:data:`orchestrator.loops.LOOPS`); ``observers`` watch it too; ``profile``,
    ``dry``, ``pace`` and ``inputs`` as for :class:`~orchestrator.algorithm.MasterAlgorithm`.
    Returns the run's figures and the recorded table."""
    recorder, table = table_recorder(system, system.recording.columns)
    watchers = [recorder, *observers]
    if progress:
        ex = system.experiment
        watchers.append(terminal_progress(system.file.stem, ex.start, ex.stop))
    return MasterAlgorithm(system, watchers, profile=profile, loop=loop, dry=dry, pace=pace, inputs=inputs).run(), table


#: The SIGINT and SIGTERM got while no run was stepping, in a process that holds them
#: (:func:`hold_signals`): the next run stops before its first step.
_held: list[int] = []


def hold_signals() -> None:
    """From now on, a SIGINT or SIGTERM that comes while no run steps is kept for the
    next run, which then stops before its first step (a study's worker: a signal sent on
    to it while a run sets up is not lost). Main thread only."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, lambda signum, _: _held.append(signum))


@contextmanager
def _stop_on_signals(algorithm: MasterAlgorithm) -> Iterator[None]:
    """SIGINT and SIGTERM ask ``algorithm`` to stop after its step, and one held for it
    (:func:`hold_signals`) before its first (main thread only; elsewhere the signals
    keep their handlers)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    signals = (signal.SIGINT, signal.SIGTERM)
    previous = {s: signal.signal(s, lambda signum, _: algorithm.request_stop(signum)) for s in signals}
    if _held:
        algorithm.request_stop(_held[0])
        _held.clear()
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


#: What a run writes into its folder (and removes, from an earlier run, when it starts).
RESULT_FILES = ("run.json", "resolved.json", "run.log", "metrics.json", "summary.txt", "energy.csv", "fig*_*.png",
                "timeseries.*", ".reserve", INPUTS_FILE, "replay.json")
#: The scenario a run with input changes writes: its own, applying them again.
REPLAY = "replay.json"
#: Bytes a run holds in its results folder (``.reserve``) and gives back when it ends,
#: so that a full disk still leaves room to say how it ended (run.json, metrics.json).
RESERVE = 1 << 16


def results_folder(file: Path) -> Path:
    """``results/<name of the scenario or study file>`` under the working directory; a
    name that is no folder name (``.``, ``..``, empty) is a :class:`ScenarioError`
    (give ``--out``)."""
    name = Path(file).stem
    if name in ("", ".", ".."):  # a stem holds no separator
        raise ScenarioError(file, "$", f"the file name gives no results folder name ('{name}'): give --out")
    return Path.cwd() / "results" / name


class _RunLog(logging.Handler):
    """``run.log``: a :class:`GrowingFile` (a symlink planted there is replaced, not
    followed), one whole line per record. A line the disk has no room for is dropped:
    the full disk is reported by the result file that meets it."""

    def __init__(self, path: Path) -> None:
        super().__init__()
        self.file = GrowingFile(path)

    def emit(self, record: logging.LogRecord) -> None:
        try:
            self.file.append((self.format(record) + "\n").encode("utf-8", errors="replace"))
        except OSError:
            pass

    def close(self) -> None:
        self.file.close()
        super().close()


def _log_to(path: Path) -> logging.Handler:
    handler = _RunLog(path)
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    handler.setLevel(logging.DEBUG)
    LOG.setLevel(logging.DEBUG)
    LOG.addHandler(handler)
    return handler


def run_scenario(system: System, out: Path, figures_on: bool = True, quiet: bool = False,
                 observers: Sequence[Observer] = (), origin: dict | None = None,
                 loop: str = "auto", command: Sequence[str] | None = None,
                 pace: Pace | None = None, inputs: InputSource | None = None,
                 handover: float | None = None,
                 on_ready: Callable[[MasterAlgorithm], None] | None = None) -> tuple[dict | None, RunStats]:
    """Run, stepped by ``loop`` (:data:`orchestrator.loops.LOOPS`; either loop gives
    the same bytes), and write every result file into ``out``; returns the metrics
    (None if the scenario has no analysis section) and the run's figures. A failure or an interrupt
    propagates after every result of the steps so far is written. ``origin`` goes
    into run.json (where a scenario built by a study came from), and ``command`` (the
    command line that asked for the run; default this process's). ``pace`` paces the run
    to the wall clock (:mod:`.loops.pacing`; its lag goes into run.json's ``realtime``).
    ``inputs`` (else the scenario's recorded ``inputs``) sets unconnected inputs between
    steps (:mod:`.live_inputs`): every change applied goes into ``inputs.csv``, and
    ``replay.json`` is the scenario that applies them again. ``handover`` (s) bounds
    the wall time between two hand-overs of rows to the observers (default
    :data:`.loops.HANDOVER_SECONDS`, and for a paced run :data:`.loops.pacing.HANDOVER`,
    with the rows written at every hand-over: a paced run's lag is what one hand-over
    costs, not what a second of rows costs to format); ``on_ready`` gets the
    master algorithm before it runs (to stop it from elsewhere). The observers and the
    algorithm are made first, so a scenario they cannot serve is refused before
    anything is written."""
    record = provenance.provenance(system, list(command or sys.argv))
    if origin:
        record["origin"] = origin
    resolved_doc = resolved.document(system)
    ex, rec = system.experiment, system.recording
    writers = [FORMATS[f](out) for f in rec.formats]
    if handover is None:
        handover = loops.HANDOVER_SECONDS if pace is None else pacing.HANDOVER
    watchers: list[Observer] = [Recorder(columns(system, rec.columns), writers, ex.start, ex.stop, rec.interval,
                                         {"run.json": json.dumps(record), "resolved.json": json.dumps(resolved_doc)},
                                         flush=FLUSH_SECONDS if pace is None else 0.0)]
    metrics = MetricsObserver(system) if system.declared else None
    table = None
    if metrics:
        watchers.append(metrics)
        if figures_on:
            figure_recorder, table = table_recorder(system, system.declared.report.figure_columns(
                system.declared, {f"{i}.{v.name}" for i, inst in system.instances.items() for v in inst.outputs()}))
            watchers.append(figure_recorder)
    watchers += observers
    if not quiet:
        watchers.append(terminal_progress(system.file.stem, ex.start, ex.stop,
                                          (lambda: _lag_note(algorithm.realtime())) if pace else None))
    if inputs is None and system.inputs is not None:
        inputs = RecordedInputs(system.inputs)
    applied: list[AppliedInputs] = []
    algorithm = MasterAlgorithm(system, watchers, loop=loop, pace=pace, inputs=inputs,
                                applied=lambda ticks, changes: applied[0].write(ticks, changes), handover=handover)
    record["loop"] = algorithm.loop
    if on_ready is not None:
        on_ready(algorithm)
    with locked(out):
        clear(out, RESULT_FILES)  # nothing of an earlier run survives beside this one
        write_atomically(out / "resolved.json", json.dumps(resolved_doc, indent=1) + "\n")
        if inputs is not None:
            applied.append(AppliedInputs(out))
            write_atomically(out / REPLAY, json.dumps(_replay(resolved_doc, ex.stop), indent=1) + "\n")
        handler = _log_to(out / "run.log")
        LOG.info("stepping loop: %s%s", algorithm.loop, loops.fallback_note(loop, algorithm.loop))
        try:
            stats = _run(algorithm, out, record, metrics)
            if not metrics:
                return None, stats
            result = _write_metrics(out, metrics)
            if table is not None:
                t, data = table.table()
                system.declared.report.write_figures(out, system.declared, t, data, table.columns,
                                                     metrics.energy_table(), metrics.contacts)
            write_summary(out, result, stats.steps)
            if not quiet:
                print_summary(result, stats.steps, stats.wall_time)
            return result, stats
        finally:
            for file in applied:
                file.close()
            if applied and algorithm.ticks < ex.stop:  # ended early (a stop, a failure): replay as far
                write_atomically(out / REPLAY, json.dumps(_replay(resolved_doc, algorithm.ticks), indent=1) + "\n")
            LOG.removeHandler(handler)
            handler.close()


def _replay(resolved_doc: dict, stop: int) -> dict:
    """The scenario that applies a run's recorded inputs again, up to the tick ``stop``."""
    return {**resolved_doc, "inputs": INPUTS_FILE, "experiment": {**resolved_doc["experiment"], "stop": to_seconds(stop)}}


def _lag_note(realtime: dict) -> str:
    """A paced run's state for the progress line."""
    achieved = realtime["achieved_rtf"]
    return (f"(x{achieved:.2f} of x{realtime['rtf']:g}, " if achieved else "(") + \
        f"lag p99 {1e3 * realtime['lag_p99_s']:.2f} ms, {realtime['overruns']} overruns)"


def _run(algorithm: MasterAlgorithm, out: Path, record: dict, metrics: MetricsObserver | None) -> RunStats:
    """The run itself, with run.json written before and after (and the metrics of the
    steps done when it fails)."""
    write_atomically(out / "run.json", json.dumps(record, indent=2) + "\n")
    reserve = out / ".reserve"
    write_atomically(reserve, bytes(RESERVE))
    wall0 = time.perf_counter()
    try:
        with _stop_on_signals(algorithm):
            stats = algorithm.run()
    except BaseException as exc:
        reserve.unlink(missing_ok=True)
        status = "interrupted" if isinstance(exc, (RunInterrupted, KeyboardInterrupt)) else "failed"
        LOG.error("run %s: %s: %s", status, type(exc).__name__, exc, extra={"console": False})  # for run.log
        ended = provenance.ended(record, status, algorithm.steps, to_seconds(algorithm.ticks),
                                 time.perf_counter() - wall0, exc)
        if algorithm.realtime() is not None:
            ended["realtime"] = algorithm.realtime()
        write_atomically(out / "run.json", json.dumps(ended, indent=2) + "\n")
        if metrics and metrics.started:
            _write_metrics(out, metrics)  # of the steps done
        raise
    reserve.unlink(missing_ok=True)
    LOG.info("%d steps in %.3f s", stats.steps, stats.wall_time)
    ended = provenance.ended(record, "terminated" if stats.ended_by else "complete", stats.steps,
                             to_seconds(stats.stop_ticks), stats.wall_time)
    if stats.ended_by:
        ended["terminated_by"] = {"instance": stats.ended_by.instance,
                                  "last_successful_time": stats.ended_by.last_successful_time}
    if stats.realtime is not None:
        ended["realtime"] = stats.realtime
    write_atomically(out / "run.json", json.dumps(ended, indent=2) + "\n")
    return stats


def _missing_as_null(value):
    """``value`` with every NaN or infinity (a window without samples, a ratio of
    nothing) as None, so that metrics.json is JSON and a missing value reads as missing."""
    if isinstance(value, dict):
        return {k: _missing_as_null(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_missing_as_null(v) for v in value]
    return None if isinstance(value, float) and not math.isfinite(value) else value


def _write_metrics(out: Path, metrics: MetricsObserver) -> dict:
    """Write metrics.json (NaN as null) and energy.csv; returns the metrics."""
    result = metrics.report()
    write_atomically(out / "metrics.json", json.dumps(_missing_as_null(result), indent=2, allow_nan=False) + "\n")
    columns, rows = metrics.energy_table()
    text = io.StringIO()
    np.savetxt(text, rows, fmt="%.17g", delimiter=",", header=",".join(columns), comments="")
    write_atomically(out / "energy.csv", text.getvalue())
    return result
