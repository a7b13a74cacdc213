"""The resolved scenario: what a run actually ran, as a scenario that runs again.

Written into every run folder as ``resolved.json``: every instance with its FMU (a
project model by name, any other FMU by its absolute path) and the SHA-256 of the
FMU's content (``content_sha256``, :func:`.archives.content_digest`: the model code,
whatever build stamped its description), every start value the master set, each
scalar connection, the experiment with every override applied (times in seconds,
exact to the tick), the recording and the analysis. ``run resolved.json`` reproduces
the run to the bit, and refuses an FMU whose content is not the one it ran with.
"""
from __future__ import annotations

from . import archives, build
from .scenario import System
from teleopmodels.timebase import to_seconds


def document(system: System) -> dict:
    """The resolved scenario document of ``system`` (see the module doc)."""
    instances = {}
    for name, inst in system.instances.items():
        model = inst.md.coSimulation.modelIdentifier
        by_name = model in build.MODELS and inst.fmu == build.fmu_path(model)
        instances[name] = {"fmu": model if by_name else str(inst.fmu.resolve()),
                           "content_sha256": archives.content_digest(inst.fmu),
                           "parameters": {p: value for p, (_, _, value) in inst.parameters.items()}}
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
    doc = {"description": f"Resolved from {system.file}: every start value set and each FMU's content digest. "
                          + system.description,
           "instances": instances, "connections": connections, "experiment": experiment, "recording": recording}
    if system.analysis is not None:
        doc["analysis"] = system.analysis
    return doc
