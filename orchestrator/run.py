"""One run of a scenario and what it writes under ``results/``.

``results/<scenario>/`` receives ``timeseries.csv`` (written even when the run
fails, with what was recorded so far), ``metrics.json``, ``run.json``, ``run.log``
and, for a scenario with an ``analysis`` section, the figures ``fig2``-``fig9``.
"""
from __future__ import annotations

import dataclasses
import json
import logging
import sys
from pathlib import Path
from typing import Sequence

from . import build, figures, metrics, report, ssp
from .algorithm import MasterAlgorithm, Observer, RunStats
from .observers import ProgressBar, TimeSeriesRecorder, write_atomically
from .scenario import System, load
from .timebase import to_ticks

RESULTS = build.PROJECT / "results"


def load_system(file: Path | str, stop: float | None = None, step: float | None = None,
                coupling: str | None = None) -> System:
    """Read a scenario (building the project's FMUs it needs), or an SSP archive or
    folder, with optional overrides of the experiment's stop time (s), nominal step
    (s) and coupling scheme."""
    file = Path(file)
    if file.suffix == ".ssp" or file.is_dir():
        return with_overrides(ssp.load(file, build.resolve_model, step), stop, step, coupling)
    return with_overrides(load(file, build.resolve_model), stop, step, coupling)


def with_overrides(system: System, stop: float | None = None, step: float | None = None,
                   coupling: str | None = None) -> System:
    """``system`` with its experiment's stop time (s), nominal step (s) or coupling
    scheme replaced where given."""
    ex = system.experiment
    changes = {}
    if stop is not None:
        changes["stop"] = to_ticks(stop, "--stop")
    if step is not None:
        changes["step"] = to_ticks(step, "--step")
        changes["min_step"] = min(ex.min_step, changes["step"])
    if coupling is not None:
        changes["coupling"] = coupling
    if changes:
        system.experiment = dataclasses.replace(ex, **changes)
    return system


def simulate(system: System, csv_path: Path | None = None, progress: bool = False,
             profile: bool = False, observers: Sequence[Observer] = ()) -> tuple[RunStats, TimeSeriesRecorder]:
    """Run the system, recording its ``recording`` variables in memory (and to
    ``csv_path`` at the end, also after a failure); ``observers`` watch it too."""
    algorithm = MasterAlgorithm(system, profile=profile)
    recorder = TimeSeriesRecorder([f"{i}.{v}" for i, v in system.recorded], algorithm.columns, csv_path)
    algorithm.observers.append(recorder)
    algorithm.observers.extend(observers)
    if progress:
        ex = system.experiment
        algorithm.observers.append(ProgressBar(ex.start, ex.stop, system.file.stem))
    return algorithm.run(), recorder


def _log_to(path: Path) -> logging.Handler:
    handler = logging.FileHandler(path, mode="w")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(name)s: %(message)s"))
    handler.setLevel(logging.DEBUG)
    root = logging.getLogger("orchestrator")
    root.setLevel(logging.DEBUG)
    root.addHandler(handler)
    return handler


def run_scenario(system: System, out: Path, figures_on: bool = True, quiet: bool = False,
                 observers: Sequence[Observer] = (), origin: dict | None = None) -> tuple[dict | None, TimeSeriesRecorder]:
    """Run and write every result file into ``out``; returns the metrics (None if the
    scenario has no analysis section) and the recording. A failure propagates after
    the time series recorded so far has been written. ``origin`` goes into run.json
    (where a scenario built by a study came from)."""
    out.mkdir(parents=True, exist_ok=True)
    handler = _log_to(out / "run.log")
    try:
        record = report.provenance(system, sys.argv)
        if origin:
            record["origin"] = origin
        write_atomically(out / "run.json", json.dumps(record, indent=2) + "\n")
        stats, recorder = simulate(system, out / "timeseries.csv", progress=not quiet, observers=observers)
        logging.getLogger("orchestrator").info("%d steps in %.3f s", stats.steps, stats.wall_time)
        if not system.analysis:
            return None, recorder
        t, data = recorder.table()
        result = metrics.compute(system, t, data, recorder.columns, stats.steps, stats.wall_time)
        write_atomically(out / "metrics.json", json.dumps(result, indent=2) + "\n")
        if figures_on:
            figures.write_figures(out, system.analysis, t, data, recorder.columns)
        if not quiet:
            report.print_summary(result)
        return result, recorder
    finally:
        logging.getLogger("orchestrator").removeHandler(handler)
        handler.close()
