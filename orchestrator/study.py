"""A comparison study: one base scenario run once per variant, on Dask.

A study file (checked against ``study.schema.json``) names a base scenario and its
variants: hand-written (``variants``) or expanded from a ``sweep``
(:mod:`.sweep`). A variant changes instances of the base: an entry with ``fmu``
replaces the instance (so a controller FMU swaps for another with the same
interface), an entry without it updates the instance's parameters; its
``experiment`` entries replace the base's. A variant may name a ``base`` of its own,
another scenario with the same analysis roles (a controller wired differently, such
as the wave-variable one), which its changes then apply to. A study-level ``recording`` replaces the
entries of the base's that it gives, for every variant; ``c_twins`` runs every model
that has a C twin on the twin, in every variant. Every variant is validated as
a scenario before anything runs; an error names the study file and the JSON path of
the variant at fault.

A *condition* is a set of sweep variants that differ only by their seed. A condition
that no seed can reach (every seeded instance's parameters make its seed irrelevant,
:func:`.build.seed_rule`: a packet channel without jitter or loss) is run once, by its
first variant, which stands for all of its seeds in the statistics.

Each variant becomes a self-contained task (:mod:`.tasks`: its scenario and FMUs'
bytes) run on Dask (:mod:`.engine`) or, with one job, in a watched worker process
(:mod:`.watched`), whose results come back into the study's
folder. A run is a function of its task alone, so the results do not depend on the
number of workers or where they are. A variant whose results are already in the
folder for the same content (the task's key: document, FMU bytes, overrides, this
package's code) is read back, not run again: an interrupted study, run again,
finishes only what is missing.
"""
from __future__ import annotations

import copy
import hashlib
import json
import logging
import sys
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from . import (build, engine, enumerations, isolation, loops, names, study_folder, supervisor, sweep, tasks,
               watched)
from .files import locked
from .algorithm import RunInterrupted
from .scenario import ScenarioError, System, check_schema, from_document, read_json
from .study_folder import DATASET
from .tasks import Task

LOG = logging.getLogger("orchestrator")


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
    #: The scenario file the variant changes (None: the study's base).
    base: Path | None = None
    #: A sweep variant's level of each dimension and zip factor.
    levels: dict = field(default_factory=dict)
    #: The seeds this variant's run stands for: its own, or every seed of a condition
    #: that no seed reaches (empty without a seeds factor).
    seeds: tuple[int, ...] = ()


@dataclass(frozen=True)
class Study:
    file: Path
    base: Path
    description: str
    variants: dict[str, Variant]
    figures: list[dict]
    #: Figures of the comparison columns against a setting: spec and the x value per variant.
    metric_figures: list[tuple[dict, dict[str, float]]]
    #: Factor -> the level paired differences are taken against.
    references: dict[str, str] = field(default_factory=dict)
    #: The ``convergence`` entry with the setting's value per variant (None: none asked).
    convergence: tuple[dict, dict[str, float]] | None = None
    #: Each variant's system once made (:func:`variant_system`): validated at load,
    #: packed and benched without resolving and parsing its FMUs again.
    systems: dict[str, System] = field(default_factory=dict, compare=False, repr=False)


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
    for shared, value in spec.get("shared", {}).items():  # one value for every instance it binds
        if shared not in doc.get("shared", {}):
            raise ScenarioError(study_file, f"$.variants.{name}.shared.{shared}",
                                f"the base scenario declares no shared parameter '{shared}'")
        doc["shared"][shared]["value"] = value
    doc["experiment"].update(spec.get("experiment", {}))
    return doc


def load_study(file: Path | str, c_twins: bool | None = None) -> Study:
    """Read a study (``c_twins`` as for :func:`read_study`) and validate every variant as
    a scenario (building the FMUs); the Python code its FMUs bundle must be one code per
    module name across the variants (:func:`_one_code_per_name`)."""
    study = read_study(file, c_twins)
    _one_code_per_name(study, {name: variant_system(study, variant) for name, variant in study.variants.items()})
    return study


def _one_code_per_name(study: Study, systems: Mapping[str, System]) -> None:
    """Refuse a study in which two variants' FMUs bundle different Python code under
    one module name (:mod:`.isolation`): where both ran in one worker process the
    second would be refused, elsewhere not, so the outcome would depend on how the
    variants were spread over processes. One rule for every layout: refused here."""
    seen: dict[str, tuple[str, str, str]] = {}  # unit name -> (digest, variant, instance)
    for name, system in systems.items():
        for inst in system.instances.values():
            for unit_name, unit in isolation.bundled_units(inst.fmu).items():
                digest, first, instance = seen.setdefault(unit_name, (unit.digest, name, inst.name))
                if digest != unit.digest:
                    raise ScenarioError(study.file, f"$.variants.{name}", f"the FMU of its instance '{inst.name}' "
                                        f"bundles Python code named '{unit_name}' that differs from the code of that "
                                        f"name in variant '{first}' (instance '{instance}'): variants that may share a "
                                        "worker process need one code per module name; rename one of them")


def read_study(file: Path | str, c_twins: bool | None = None) -> Study:
    """Read a study and apply its variants to the base, without loading the FMUs. With
    ``c_twins`` (None: the study's ``c_twins`` entry, false when absent) every instance
    of a model that has a C twin runs the twin (:func:`.build.with_c_twins`)."""
    file = Path(file)
    doc = read_json(file)
    check_schema(file, doc, "study.schema.json")
    base, base_doc = _base_document(file, doc, doc["base"], "$.base")
    variants = {}
    for name, spec in doc.get("variants", {}).items():
        why = names.problem(name, (DATASET,))
        if why:
            raise ScenarioError(file, f"$.variants.{name}", f"the variant name '{name}' {why}")
        own, start = _base_document(file, doc, spec["base"], f"$.variants.{name}.base") if "base" in spec \
            else (None, base_doc)
        variants[name] = Variant(name, spec.get("label", name), _apply(file, start, name, spec),
                                 frozenset(spec.get("instances", {})), base=own)
    expanded = sweep.expand(file, base_doc, doc.get("sweep", []), lambda: _seed_parameters(base, base_doc))
    stand_ins = _unreached_seeds(expanded)
    for v in expanded:
        why = names.problem(v.name, (DATASET,))
        if why:
            raise ScenarioError(file, "$.sweep", f"the sweep makes a variant named '{v.name}', which {why}")
        if v.name in variants:
            raise ScenarioError(file, "$.sweep", f"the sweep makes a variant '{v.name}' that already exists")
        if v.name in stand_ins:
            if stand_ins[v.name] is None:
                continue  # its condition's first variant stands for it
            seeds = stand_ins[v.name]
        else:
            seeds = () if v.seed is None else (v.seed,)
        variants[v.name] = Variant(v.name, v.label, v.document, v.changed, v.swept, levels=v.levels, seeds=seeds)
    if doc.get("c_twins", False) if c_twins is None else c_twins:
        variants = {n: replace(v, document=build.with_c_twins(v.document)) for n, v in variants.items()}
    dropped = [n for n, kept in stand_ins.items() if kept is None]
    if dropped:
        LOG.info("%d variants not run: no seed reaches their condition, whose first variant stands for them",
                 len(dropped))
    for i, fig in enumerate(doc.get("figures", [])):
        for j, name in enumerate(fig["variants"]):
            if name not in variants:
                why = " (no seed reaches its condition: its first seed's variant stands for it)" \
                    if name in stand_ins else ""
                raise ScenarioError(file, f"$.figures[{i}].variants[{j}]", f"no variant '{name}'{why}")
    metric_figures = [(fig, _settings(file, f"$.metric_figures[{i}].against", variants, fig["against"]))
                      for i, fig in enumerate(doc.get("metric_figures", []))]
    convergence = (doc["convergence"], _settings(file, "$.convergence.against", variants,
                                                 doc["convergence"]["against"])) if "convergence" in doc else None
    return Study(file, base, doc.get("description", ""), variants, doc.get("figures", []), metric_figures,
                 sweep.references(expanded, doc.get("sweep", [])), convergence)


def _settings(file: Path, where: str, variants: Mapping[str, Variant], against: str) -> dict[str, float]:
    """Each variant's value of the setting ``against`` (a dotted path into its document)."""
    xs = {}
    for name, variant in variants.items():
        value = variant.document
        for key in against.split("."):
            value = value.get(key) if isinstance(value, dict) else None
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ScenarioError(file, where, f"'{against}' is not a number in variant '{name}'")
        xs[name] = float(value)
    return xs


def _unreached_seeds(expanded: list[sweep.Expanded]) -> dict[str, tuple[int, ...] | None]:
    """For every condition (sweep variants that differ only by seed) that no seed
    reaches: its first variant -> every seed of the condition, the others -> None."""
    groups: dict[tuple, list[sweep.Expanded]] = {}
    for v in expanded:
        if v.seed is not None:
            key = tuple(sorted((k, repr(x)) for k, x in v.swept.items() if k != sweep.SEED))
            groups.setdefault(key, []).append(v)
    out: dict[str, tuple[int, ...] | None] = {}
    defaults: dict[str, dict] = {}
    for members in groups.values():
        if len(members) > 1 and not _seed_reaches(members[0], defaults):
            out[members[0].name] = tuple(v.seed for v in members)
            out.update({v.name: None for v in members[1:]})
    return out


def _seed_reaches(variant: sweep.Expanded, defaults: dict[str, dict]) -> bool:
    """Whether any instance the variant's seed sets can be reached by it (a model
    without a rule, a foreign FMU or a target that is no instance parameter: yes)."""
    from fmpy import read_model_description

    for target in variant.seeded:
        inst, _, parameter = target.partition(".")
        spec = variant.document["instances"].get(inst, {})
        rule = build.seed_rule(spec.get("fmu", "")) if parameter else None
        if rule is None:
            return True
        model = spec["fmu"]
        if model not in defaults:
            md = read_model_description(str(build.resolve_model(model)))
            defaults[model] = {v.name: v for v in md.modelVariables}
        given, variables = spec.get("parameters", {}), defaults[model]

        def value(name: str):
            var = variables[name]
            if name not in given:
                return var.start
            return enumerations.value_of(var, given[name]) if var.type == "Enumeration" else given[name]
        try:
            if rule(value):
                return True
        except ValueError:  # a value no item names: validating the variant refuses it, naming it
            return True
    return False


def _base_document(file: Path, study: dict, name: str, where: str) -> tuple[Path, dict]:
    """The path of the scenario ``name`` (relative to the study ``file``) and its document
    with the study's ``recording`` and ``experiment`` entries applied."""
    path = (file.parent / name).resolve()
    doc = read_json(path)
    check_schema(path, doc, "scenario.schema.json")
    if "recording" in study:
        doc["recording"] = {**doc.get("recording", {}), **study["recording"]}
    doc["experiment"].update(study.get("experiment", {}))
    return path, doc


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
    """The system of one variant, made once per study (every use of a loaded study sees
    the FMUs resolved at its load); an error in what the variant changed names the
    study file and the variant's JSON path."""
    own = study.variants.get(variant.name) is variant
    if own and variant.name in study.systems:
        return study.systems[variant.name]
    base = variant.base or study.base
    try:
        system = from_document(base, variant.document, build.resolve_model)
    except ScenarioError as exc:
        if exc.file != str(base):
            raise
        for inst in variant.changed:
            prefix = f"$.instances.{inst}"
            if exc.path == prefix or exc.path.startswith(prefix + ".") or exc.path.startswith(prefix + "["):
                raise ScenarioError(study.file, f"$.variants.{variant.name}" + exc.path[1:], exc.message) from None
        raise ScenarioError(study.file, f"$.variants.{variant.name}",
                            f"on the base {base.name}, {exc.path}: {exc.message}") from None
    if own:
        study.systems[variant.name] = system
    return system


def pack(study: Study, variant: Variant, overrides: Mapping[str, Any], loop: str, code: str,
         files: dict[Path, tuple[bytes, str]] | None = None) -> Task:
    """The task of one variant (its scenario with every FMU packed in, and the recorded
    inputs it applies, if any), the results in
    Parquet as well as the study's formats, and the cache key of its content in
    ``origin["key"]``: the document, the FMUs' bytes, the overrides and this code (whose
    digest is ``origin["code"]``: a worker of other code refuses the task).
    ``files`` keeps each FMU's bytes and digest, read once across a study's tasks."""
    system = variant_system(study, variant)
    doc = copy.deepcopy(variant.document)
    fmus, digests = {}, {}
    files = {} if files is None else files
    for name, inst in system.instances.items():
        if inst.fmu not in files:
            data = inst.fmu.read_bytes()
            files[inst.fmu] = data, tasks.digest(data)
        data, sha256 = files[inst.fmu]
        packed = tasks.packed_name(inst.fmu, sha256)
        doc["instances"][name]["fmu"] = packed
        fmus[packed], digests[packed] = data, sha256
    attachments = {}
    if system.inputs is not None:  # a recorded run's inputs travel with the task, named by content
        data = system.inputs.read_bytes()
        name = tasks.packed_name(system.inputs, tasks.digest(data))
        doc["inputs"], attachments[name], digests[name] = name, data, tasks.digest(data)
    given = {k: v for k, v in overrides.items() if v is not None}
    given["formats"] = list(dict.fromkeys([*(given.get("formats") or system.recording.formats), "parquet"]))
    key = hashlib.sha256(json.dumps({"document": doc, "fmus": digests, "overrides": given, "code": code},
                                    sort_keys=True).encode()).hexdigest()
    origin = {"study": str(study.file), "variant": variant.name, "key": key, "code": code}
    series = system.declared.report.series(system.declared) if system.declared else {}
    return Task(variant.name, doc, fmus, given, loop, origin, (variant.base or study.base).name, list(sys.argv),
                attachments, series)


def _cached(out: Path, task: Task) -> VariantResult | None:
    """The result of a variant already run from the same content, read back, or
    ``None`` (none, or not intact: :func:`.study_folder.intact`)."""
    folder = out / task.name
    try:
        run = json.loads((folder / "run.json").read_text())
        if run.get("status") not in ("complete", "terminated") or run.get("origin", {}).get("key") != task.origin["key"]:
            return None
        needed = [f"{task.name}/run.json", f"{task.name}/metrics.json",
                  study_folder.part(out, task.name).relative_to(out).as_posix()]
        if not study_folder.intact(out, task.name, needed):
            LOG.info("%s: its results are not as they were written: run again", task.name)
            return None
        metrics = json.loads((folder / "metrics.json").read_text())
        import pyarrow.parquet as pq
        names = task.series
        table = pq.read_table(study_folder.part(out, task.name), columns=["time", *names.values()])
    except (OSError, ValueError, KeyError):  # missing, unreadable or incomplete: run it again
        return None
    series = {"time": table.column("time").to_numpy()}
    series.update({key: table.column(col).to_numpy() for key, col in names.items()})
    return VariantResult(task.name, metrics, series)


def run_study(study: Study, out: Path, jobs: int, overrides: Mapping[str, Any] | None = None,
              report: Callable[[engine.Progress], None] | None = None, loop: str = "auto",
              scheduler: str | None = None, cluster: engine.Engine | None = None) -> dict[str, VariantResult]:
    """Run every variant whose results from the same content are not in ``out`` yet
    (the others are read back), on Dask (:mod:`.engine`: ``jobs`` local workers, or
    the cluster at ``scheduler``, or ``cluster``, an engine entered, left running;
    ``jobs = 1`` without either runs them one after
    the other in a watched worker process, :mod:`.watched`), stepped by ``loop``; write
    each into ``out/<variant>/`` and its time series into
    ``out/timeseries/variant=<variant>/``; return the results in the study's order.
    The folder is this study's alone while it runs (:func:`.study_folder.claim`)."""
    loop = loops.choose(loop)  # built here, once, not by every worker
    with locked(out):
        study_folder.claim(out, study.file, study.variants)
        return _run(study, out, jobs, overrides, report, loop, scheduler, cluster)


def _run(study: Study, out: Path, jobs: int, overrides: Mapping[str, Any] | None,
         report: Callable[[engine.Progress], None] | None, loop: str, scheduler: str | None,
         cluster: engine.Engine | None) -> dict[str, VariantResult]:
    code = tasks.code_digest()
    results: dict[str, VariantResult] = {}
    todo, files = [], {}
    # the workers come up while the tasks are packed (at most one per variant; closed
    # unused when every variant's results are there already)
    if cluster is not None:
        runner = engine.Shared(cluster)
    elif jobs > 1 or scheduler:
        runner = engine.Engine(min(jobs, len(study.variants)), scheduler).prestart()
    else:
        runner = watched.Worker().prestart()
    try:
        for variant in study.variants.values():
            task = pack(study, variant, overrides or {}, loop, code, files)
            hit = _cached(out, task)
            if hit is not None:
                results[variant.name] = hit
            else:
                todo.append(task)
        return _run_tasks(study, out, report, todo, results, runner)
    finally:
        runner.close()


def _run_tasks(study: Study, out: Path, report: Callable[[engine.Progress], None] | None,
               todo: list[tasks.Task], results: dict[str, VariantResult],
               runner: engine.Engine | engine.Shared | watched.Worker) -> dict[str, VariantResult]:
    """Run the tasks ``todo`` on ``runner`` (a Dask engine, or one watched worker) beside
    the ``results`` read back; write each into ``out``."""
    if len(results):
        LOG.info("%d of %d variants already done (the same content): not run again", len(results), len(study.variants))
    total, done, failed = len(study.variants), len(results), 0
    if report:
        report(engine.Progress(done, 0, 0, total))

    def keep(r: tasks.TaskResult) -> None:
        nonlocal done, failed
        writer.put(r)
        results[r.name] = VariantResult(r.name, r.metrics, r.series, r.error)
        done, failed = done + 1, failed + (r.error is not None)

    # each result is written back while the next runs; all are on disk when this returns or raises
    with study_folder.Writer(out) as writer:
        if todo and isinstance(runner, watched.Worker):
            with runner as worker:  # a crash, hang or exit in an FMU is one failed variant
                for task in todo:
                    if report:
                        report(engine.Progress(done, 1, failed, total))
                    keep(r := worker.run(task))
                    if worker.interrupts:  # SIGINT or SIGTERM: the study stops with this variant
                        raise RunInterrupted(f"the study was interrupted in variant {r.name}: {done - 1} of {total} "
                                             "variants done before it are kept (and not run again); run it again to "
                                             "finish", worker.interrupts[0])
        elif todo:
            # a signal stops the study within half a second: what finished is kept, the rest cancelled
            with supervisor.forwarding(lambda: None) as interrupts, runner as eng:
                for r in eng.run(todo, report and (lambda p: report(engine.Progress(done, p.running, failed, total,
                                                                                    p.dashboard))),
                                 stop=lambda: bool(interrupts)):
                    keep(r)
            if interrupts:
                raise RunInterrupted(f"the study was interrupted: the {done} of {total} variants done are kept (and "
                                     "not run again); run it again to finish", interrupts[0])
    if report:
        report(engine.Progress(done, 0, failed, total))
    return {name: results[name] for name in study.variants}


def write_tables(study: Study, out: Path, results: Mapping[str, VariantResult]) -> tuple[list, list[str]]:
    """The study's tables, statistics, convergence and figures over ``results``, into
    ``out`` (:func:`.analysis.comparison.write_comparison`); returns the table's rows and
    the figures left out."""
    from .analysis import comparison, seeds

    variants = study.variants
    design = seeds.Design({n: v.levels for n, v in variants.items()}, {n: v.seeds for n, v in variants.items()},
                          study.references)
    with locked(out):
        return comparison.write_comparison(out, study.description or study.file.stem,
                                           {n: v.label for n, v in variants.items()}, study.figures, dict(results),
                                           study.metric_figures, {n: v.swept for n, v in variants.items()}, design,
                                           study.convergence)
