"""The resolved scenario: what a run actually ran, as a scenario that runs again.

Written into every run folder as ``resolved.json``: every instance with its FMU (a
project model by name, any other FMU by its absolute path) and the SHA-256 of the
FMU's content (``content_sha256``, :func:`.archives.content_digest`: the model code,
whatever build stamped its description; a project model by name wherever its file is,
a study's task included), every start value the master set, each
scalar connection, the experiment with every override applied (times in seconds,
exact to the tick), the recording and the analysis. ``run resolved.json`` reproduces
the run to the bit, and refuses an FMU whose content is not the one it ran with.
"""
from __future__ import annotations

from . import archives, build, enumerations
from .scenario import System
from teleopmodels.timebase import to_seconds


def _is_project_model(model: str, fmu, digest: str, built_digests: dict[str, str | None]) -> bool:
    """Whether ``fmu`` is this project's build of ``model`` (that file, or the same
    content, as a study's task carries it); ``built_digests`` keeps each build's digest
    (the two instances of a model read it once)."""
    if model not in build.MODELS:
        return False
    built = build.fmu_path(model)
    if fmu == built:
        return True
    if model not in built_digests:
        built_digests[model] = archives.content_digest(built) if built.is_file() else None
    return built_digests[model] == digest


def _named(var, kind: str, value):
    """An Enumeration's value by its item's name, as the landed scenarios write it
    (the scenario refused a value that names no item)."""
    return enumerations.name_of(var, value) if kind == "Enumeration" else value


def document(system: System) -> dict:
    """The resolved scenario document of ``system`` (see the module doc)."""
    instances, built_digests = {}, {}
    for name, inst in system.instances.items():
        digest = archives.content_digest(inst.fmu)
        model = inst.md.coSimulation.modelIdentifier
        instances[name] = {"fmu": model if _is_project_model(model, inst.fmu, digest, built_digests) else str(inst.fmu.resolve()),
                           "content_sha256": digest,
                           "parameters": {p: _named(inst.variables[p], kind, value)
                                          for p, (kind, _, value) in inst.parameters.items()}}
    connections = []
    for c in system.connections:
        pair: list = [f"{c.source}.{c.output}", f"{c.destination}.{c.input}"]
        connections.append(pair + [{"convert": True}] if c.convert else pair)
    ex = system.experiment
    experiment = {"start": to_seconds(ex.start), "stop": to_seconds(ex.stop), "step": to_seconds(ex.step),
                  "min_step": to_seconds(ex.min_step), "coupling": ex.coupling, "variable_step": ex.variable_step}
    if ex.tolerance is not None:
        experiment["tolerance"] = ex.tolerance
    rec = system.recording
    recording = {"variables": list(rec.patterns), "formats": list(rec.formats)}
    if rec.interval is not None:
        recording["interval"] = to_seconds(rec.interval)
    doc = {"description": "Resolved (every start value set, each FMU's content digest): " + system.description,
           "instances": instances, "connections": connections, "experiment": experiment, "recording": recording}
    if system.analysis is not None:
        doc["analysis"] = system.analysis
    if system.inputs is not None:
        doc["inputs"] = str(system.inputs)
    if system.shared is not None:
        doc["shared"] = system.shared
    if system.live is not None:
        doc["live"] = system.live
    return doc
