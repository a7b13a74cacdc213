"""The Python front door: run a scenario or a study from a script or a notebook.

    import orchestrator
    result = orchestrator.run("paper", stop=2.0, parameters={"operator.amp[1]": 20.0})
    df = result.to_pandas()             # time index (s), one column per recorded output
    result.metrics["sides"]["master"]   # metrics.json's content (None without analysis)

    table = orchestrator.compare("network_sweep", jobs=2, stop=3.0)   # a DataFrame

A scenario is a file, a bundled scenario's name (:mod:`.bundled`) or a scenario
document (a dict; FMU paths relative to the working folder). ``run`` with ``out=None``
writes nothing to disk; with a folder it writes every result file there, as the
``run`` command does, and returns the same in memory.
"""
from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from . import build, provenance
from .analysis.metrics import MetricsObserver
from .bundled import resolve
from .live_inputs import InputSource, RecordedInputs, ScriptedInputs
from .loops import pacing
from .runner import _missing_as_null, columns, load_system, run_scenario, simulate, table_recorder
from .scenario import System, from_document, read_json, with_overrides


@dataclass(frozen=True)
class Result:
    """One run: the recorded time series (``time`` in s, ``columns`` as
    ``instance.variable``, ``values`` one row per recorded point), their ``units``, the
    ``metrics`` (None without an analysis section), the ``provenance`` (run.json's
    content) and the results folder (None: nothing was written)."""

    time: np.ndarray
    columns: list[str]
    values: np.ndarray
    units: dict[str, str]
    metrics: dict | None
    provenance: dict
    out: Path | None

    def to_pandas(self):
        """The time series as a pandas DataFrame: index ``time`` (s), a column per
        output; ``attrs["units"]`` maps each column to its unit."""
        import pandas as pd

        df = pd.DataFrame(self.values, columns=self.columns, index=pd.Index(self.time, name="time"))
        df.attrs["units"] = dict(self.units)
        return df


def _supported() -> None:
    """Refuse a platform the project does not run on, as the command does."""
    why = build.unsupported_platform()
    if why:
        raise RuntimeError(why)


def _system(scenario: str | Path | Mapping, stop: float | None, step: float | None,
            parameters: Mapping[str, Any] | None, record: Sequence[str] | None) -> System:
    _supported()
    if isinstance(scenario, Mapping):
        file, doc = Path.cwd() / "scenario.json", copy.deepcopy(dict(scenario))
    else:
        file = resolve(Path(scenario))
        if not (parameters or record):
            return load_system(file, stop, step)
        if file.suffix != ".json":
            raise ValueError(f"{file}: parameters and record apply to a JSON scenario, not an SSP package")
        doc = read_json(file)
    for target, value in (parameters or {}).items():
        instance, dot, variable = target.partition(".")
        if not dot or instance not in doc.get("instances", {}):
            raise ValueError(f"parameters: '{target}' names no instance.variable of the scenario")
        doc["instances"][instance].setdefault("parameters", {})[variable] = value
    if record is not None:
        doc.setdefault("recording", {})["variables"] = list(record)
    return with_overrides(from_document(file, doc, build.resolve_model), stop=stop, step=step)


def run(scenario: str | Path | Mapping, *, stop: float | None = None, step: float | None = None,
        parameters: Mapping[str, Any] | None = None, record: Sequence[str] | None = None,
        out: str | Path | None = None, loop: str = "auto", realtime: float | None = None,
        strict: float | None = None, inputs: InputSource | Sequence[tuple[float, str, float]] | None = None) -> Result:
    """Run ``scenario`` (a file, a bundled name or a document) with the stop time and
    nominal step (s) replaced where given, start values ``parameters``
    (``{"instance.variable": value}``, over the scenario's), the recorded outputs
    ``record`` (glob patterns, replacing the scenario's), stepped by ``loop``, paced at
    ``realtime`` times the wall clock when given (failing past a lag of ``strict`` s:
    :mod:`.loops.pacing`; the lag is in ``Result.provenance["realtime"]``), with
    unconnected inputs set between steps by ``inputs`` (a source of :mod:`.live_inputs`,
    or ``(time s, "instance.variable", value)`` changes, each at the first communication
    point at or after its time); write the result files into ``out`` when given
    (``inputs.csv`` and ``replay.json`` too, with inputs; nothing is written
    otherwise). Bad input raises :class:`~orchestrator.scenario.ScenarioError` naming
    the file and the JSON path; a failed FMU call raises after the results so far are
    written."""
    pace = pacing.asked(realtime, strict)
    if inputs is not None and not hasattr(inputs, "take"):
        inputs = ScriptedInputs(inputs)
    system = _system(scenario, stop, step, parameters, record)
    names = system.recording.columns
    recorder, table = table_recorder(system, names)
    if out is not None:
        metrics, _ = run_scenario(system, Path(out), quiet=True, observers=[recorder], loop=loop, command=["api.run"],
                                  pace=pace, inputs=inputs)
        metrics = _missing_as_null(metrics) if metrics is not None else None
        record_ = json.loads((Path(out) / "run.json").read_text())
    else:
        observer = MetricsObserver(system) if system.declared else None
        if inputs is None and system.inputs is not None:
            inputs = RecordedInputs(system.inputs)
        stats, _ = simulate(system, observers=[recorder, *([observer] if observer else [])], loop=loop, pace=pace,
                            inputs=inputs)
        metrics = _missing_as_null(observer.report()) if observer else None
        record_ = provenance.provenance(system, ["api.run"])
        if stats.realtime is not None:
            record_["realtime"] = stats.realtime
    t, data = table.table()
    units = {c.name: c.unit for c in columns(system, names)}
    return Result(t, list(names), data, units, metrics, record_, Path(out) if out is not None else None)


def cluster(jobs: int = 2, scheduler: str | None = None):
    """A Dask cluster to run several studies on (:func:`compare` with ``cluster=``): a
    local one of ``jobs`` worker processes, or the one at ``scheduler``; a context
    manager, started on entry (a local cluster takes seconds) and closed on exit. Its
    workers keep the FMUs they ran unzipped from one study to the next.

        with orchestrator.cluster(2) as c:
            a = orchestrator.compare("passivity_compare", cluster=c)
            b = orchestrator.compare("contact_compare", cluster=c)
    """
    from .engine import Engine

    _supported()
    return Engine(jobs, scheduler)


def compare(study: str | Path, *, jobs: int = 1, scheduler: str | None = None, stop: float | None = None,
            step: float | None = None, out: str | Path | None = None, loop: str = "auto",
            c_twins: bool | None = None, cluster=None):
    """Run a study (a file or a bundled name) as the ``compare`` command does, into
    ``out`` (default ``results/<study>/`` under the working folder), on ``jobs`` local
    Dask workers (1: one after the other in a watched worker process), the cluster at
    ``scheduler``, or a ``cluster`` entered (:func:`cluster`, then ``jobs`` and
    ``scheduler`` are not given), every model with a C twin on the twin if ``c_twins``
    (None: as the study says, :func:`.study.read_study`); returns the comparison as a
    pandas DataFrame, one row per variant that ran (``variant``, ``label``, its swept
    values, the comparison columns, and ``folder``, where its results are)."""
    import pandas as pd

    from .runner import results_folder
    from .study import load_study, run_study, write_tables

    _supported()
    if cluster is not None and (jobs != 1 or scheduler is not None):
        raise ValueError("compare: give a cluster, or jobs and scheduler, not both")
    if cluster is not None and cluster.client is None:
        raise ValueError("compare: the cluster is not started: use it inside `with orchestrator.cluster(...) as c:`")
    study_ = load_study(resolve(Path(study)), c_twins)
    folder = Path(out) if out is not None else results_folder(study_.file)
    results = run_study(study_, folder, jobs, {"stop": stop, "step": step}, loop=loop, scheduler=scheduler,
                        cluster=cluster)
    write_tables(study_, folder, results)
    failed = {name: r.error for name, r in results.items() if r.error}
    df = pd.read_parquet(folder / "comparison.parquet") if (folder / "comparison.parquet").is_file() else pd.DataFrame()
    if len(df):
        df["folder"] = [str(folder / name) for name in df["variant"]]
    df.attrs["failed"] = failed
    return df
