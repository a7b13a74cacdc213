"""A comparison study: one base scenario run once per variant, in parallel processes.

A study file (checked against ``study.schema.json``) names a base scenario and its
variants. A variant changes instances of the base: an entry with ``fmu`` replaces
the instance (so a controller FMU swaps for another with the same interface), an
entry without it updates the instance's parameters; its ``experiment`` entries
replace the base's. A study-level ``recording`` replaces the entries of the base's that it
gives, for every variant. Every variant is validated as
a scenario before anything runs; an error names the study file and the JSON path
of the variant at fault.

The variants run in a pool of worker processes (``spawn``: fresh interpreters, since
FMUs run inside the host's Python) when more than one job is allowed, or in this
process otherwise; a worker runs several variants, one after the other (the code
check of :mod:`.isolation` holds across them). A run is a function of its scenario alone, so the results do not depend
on the number of processes.
"""
from __future__ import annotations

import copy
import multiprocessing
import queue as queue_module
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from . import build, loops, sweep
from .analysis.metrics import JOINTS, SIDES
from .observers.progress import Progress
from .run import run_scenario, table_recorder
from .scenario import ScenarioError, System, check_schema, from_document, read_json, with_overrides

#: A progress callback: (variant name, fraction of the run done).
Report = Callable[[str, float], None]


@dataclass(frozen=True)
class Variant:
    name: str
    label: str
    #: The base scenario with the variant's changes applied.
    document: dict
    #: The base instances the variant changes.
    changed: frozenset[str]
    #: What a sweep set (factor and target -> value; empty for a hand-written variant).
    swept: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Study:
    file: Path
    base: Path
    description: str
    variants: dict[str, Variant]
    figures: list[dict]
    #: Figures of the comparison columns against a setting: spec and the x value per variant.
    metric_figures: list[tuple[dict, dict[str, float]]]


@dataclass
class VariantResult:
    """What a variant's run gives back: its metrics, the error and torque series of
    both controllers (``{"master.e[1]": array, ...}`` and ``"time"``), or the error
    that stopped it."""

    name: str
    metrics: dict | None = None
    series: dict[str, np.ndarray] | None = None
    error: str | None = None


def _apply(study_file: Path, base_doc: dict, name: str, spec: dict) -> dict:
    doc = copy.deepcopy(base_doc)
    for inst, change in spec.get("instances", {}).items():
        where = f"$.variants.{name}.instances.{inst}"
        if inst not in doc["instances"]:
            raise ScenarioError(study_file, where, f"the base scenario has no instance '{inst}'")
        if "fmu" in change:
            new = copy.deepcopy(change)
            if new["fmu"].endswith(".fmu"):  # a path is relative to the study file
                new["fmu"] = str((study_file.parent / new["fmu"]).resolve())
            doc["instances"][inst] = new
        else:
            doc["instances"][inst].setdefault("parameters", {}).update(change.get("parameters", {}))
    doc["experiment"].update(spec.get("experiment", {}))
    return doc


def load_study(file: Path | str) -> Study:
    """Read a study and validate every variant as a scenario (building the FMUs)."""
    study = read_study(file)
    for variant in study.variants.values():
        variant_system(study, variant)
    return study


def read_study(file: Path | str) -> Study:
    """Read a study and apply its variants to the base, without loading the FMUs."""
    file = Path(file)
    doc = read_json(file)
    check_schema(file, doc, "study.schema.json")
    base = (file.parent / doc["base"]).resolve()
    base_doc = read_json(base)
    check_schema(base, base_doc, "scenario.schema.json")
    if "analysis" not in base_doc:
        raise ScenarioError(file, "$.base", f"{doc['base']} has no analysis section: a study compares metrics")
    if "recording" in doc:
        base_doc["recording"] = {**base_doc.get("recording", {}), **doc["recording"]}
    variants = {name: Variant(name, spec.get("label", name), _apply(file, base_doc, name, spec),
                              frozenset(spec.get("instances", {})))
                for name, spec in doc.get("variants", {}).items()}
    for v in sweep.expand(file, base_doc, doc.get("sweep", []), lambda: _seed_parameters(base, base_doc)):
        if v.name in variants:
            raise ScenarioError(file, "$.sweep", f"the sweep makes a variant '{v.name}' that already exists")
        variants[v.name] = Variant(v.name, v.label, v.document, v.changed, v.swept)
    for i, fig in enumerate(doc.get("figures", [])):
        for j, name in enumerate(fig["variants"]):
            if name not in variants:
                raise ScenarioError(file, f"$.figures[{i}].variants[{j}]", f"no variant '{name}'")
    metric_figures = []
    for i, fig in enumerate(doc.get("metric_figures", [])):
        xs = {}
        for name, variant in variants.items():
            value = variant.document
            for key in fig["against"].split("."):
                value = value.get(key) if isinstance(value, dict) else None
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise ScenarioError(file, f"$.metric_figures[{i}].against",
                                    f"'{fig['against']}' is not a number in variant '{name}'")
            xs[name] = float(value)
        metric_figures.append((fig, xs))
    return Study(file, base, doc.get("description", ""), variants, doc.get("figures", []), metric_figures)


def _seed_parameters(base: Path, doc: dict) -> list[str]:
    """``instance.seed`` for every instance of the base document whose FMU has a
    parameter named ``seed``."""
    from fmpy import read_model_description

    found = []
    for name, inst in doc["instances"].items():
        fmu = build.resolve_model(inst["fmu"]) or (base.parent / inst["fmu"]).resolve()
        md = read_model_description(str(fmu))
        if any(v.name == "seed" and v.causality == "parameter" for v in md.modelVariables):
            found.append(f"{name}.seed")
    return found


def variant_system(study: Study, variant: Variant) -> System:
    """The system of one variant; an error in what the variant changed names the
    study file and the variant's JSON path."""
    try:
        return from_document(study.base, variant.document, build.resolve_model)
    except ScenarioError as exc:
        if exc.file != str(study.base):
            raise
        for inst in variant.changed:
            prefix = f"$.instances.{inst}"
            if exc.path == prefix or exc.path.startswith(prefix + ".") or exc.path.startswith(prefix + "["):
                raise ScenarioError(study.file, f"$.variants.{variant.name}" + exc.path[1:], exc.message) from None
        raise ScenarioError(study.file, f"$.variants.{variant.name}",
                            f"on the base {study.base.name}, {exc.path}: {exc.message}") from None


def run_variant(study_file: Path, name: str, out: Path, overrides: Mapping[str, Any],
                report: Report | multiprocessing.Queue | None = None, loop: str = "auto") -> VariantResult:
    """Run one variant into ``out/<name>/``; a process worker's entry point, so it
    rereads the study (validated by the parent: only this variant is loaded here) and
    returns errors as text (exceptions may not unpickle)."""
    if report is not None and not callable(report):  # a queue from the parent process
        report = _queue_reporter(report)
    try:
        study = read_study(study_file)
        system = with_overrides(variant_system(study, study.variants[name]), **overrides)
        keys = [(side, signal, j) for side in SIDES for signal in ("e", "tau") for j in JOINTS]
        recorder, table = table_recorder(system, [f"{system.analysis[side]['controller']}.{signal}[{j}]"
                                                  for side, signal, j in keys])
        observers = [recorder]
        if report:
            ex = system.experiment
            observers.append(Progress(ex.start, ex.stop, lambda fraction: report(name, fraction)))
        origin = {"study": str(study.file), "variant": name}
        metrics, _ = run_scenario(system, out / name, figures_on=False, quiet=True,
                                  observers=observers, origin=origin, loop=loop)
    except Exception as exc:  # noqa: BLE001 - reported per variant; the others go on
        return VariantResult(name, error=f"{type(exc).__name__}: {exc}")
    t, data = table.table()
    series = {"time": t}
    series.update({f"{side}.{signal}[{j}]": data[:, k] for k, (side, signal, j) in enumerate(keys)})
    return VariantResult(name, metrics, series)


def _queue_reporter(q) -> Report:
    return lambda name, fraction: q.put((name, fraction))


def run_study(study: Study, out: Path, jobs: int, overrides: Mapping[str, Any] | None = None,
              report: Report | None = None, loop: str = "auto") -> dict[str, VariantResult]:
    """Run every variant (``jobs`` processes at most; 1 runs them here, one after
    the other), stepped by ``loop``, and return the results in the study's order. A variant whose process
    dies (a signal, a crash inside an FMU) takes the pool's other runs with it: those
    are run again, each alone in a fresh process, so that only the one that dies
    again is reported as :data:`DIED`."""
    # load_study built every FMU the variants use, so no two workers build at once
    names = list(study.variants)
    loop = loops.choose(loop)  # built here, once, not by every worker
    if jobs <= 1:
        return {name: run_variant(study.file, name, out, overrides or {}, report, loop) for name in names}
    results, died = _pooled(study.file, names, out, jobs, overrides or {}, report, loop)
    for name in died:
        alone, again = _pooled(study.file, [name], out, 1, overrides or {}, report, loop)
        results.update(alone)
        if again:
            results[name] = VariantResult(name, error=DIED)
    return {name: results[name] for name in names}


#: The error of a variant whose worker process died while running it.
DIED = "its process died while it ran (killed by a signal, out of memory, or a crash inside an FMU)"


def _pooled(study_file: Path, names: list[str], out: Path, jobs: int, overrides: Mapping[str, Any],
            report: Report | None, loop: str) -> tuple[dict[str, VariantResult], list[str]]:
    """Run ``names`` in a pool of ``jobs`` fresh processes: their results, and the
    names whose run ended with the pool broken (a worker died)."""
    results: dict[str, VariantResult] = {}
    died: list[str] = []
    ctx = multiprocessing.get_context("spawn")
    with ctx.Manager() as manager, ProcessPoolExecutor(max_workers=jobs, mp_context=ctx) as pool:
        q = manager.Queue()
        futures = {pool.submit(run_variant, study_file, name, out, overrides, q if report else None, loop): name
                   for name in names}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
            for future in done:
                try:
                    results[futures[future]] = future.result()
                except BrokenProcessPool:
                    died.append(futures[future])
            while report:
                try:
                    report(*q.get_nowait())
                except queue_module.Empty:
                    break
    return results, [name for name in names if name in died]
