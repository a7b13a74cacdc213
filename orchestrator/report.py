"""Provenance of a run (run.json) and the summary table printed at its end."""
from __future__ import annotations

import hashlib
import platform
import sys
import zipfile
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from rich.console import Console
from rich.table import Table

from .scenario import System

PACKAGES = ("fmpy", "pythonfmu", "numpy", "scipy", "matplotlib", "jsonschema", "rich", "tabulate")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _model_sources_hash(fmu: Path) -> str:
    """SHA-256 of the FMU's content except its modelDescription.xml (whose GUID and
    date change on every pythonfmu build): equal hashes mean the same model code."""
    h = hashlib.sha256()
    with zipfile.ZipFile(fmu) as z:
        for name in sorted(z.namelist()):
            if name != "modelDescription.xml":
                h.update(name.encode() + b"\0" + z.read(name))
    return h.hexdigest()


def provenance(system: System, argv: list[str]) -> dict:
    """What produced a run: scenario and FMU hashes, versions, platform, command line."""
    fmus = {}
    for inst in system.instances.values():
        fmus.setdefault(str(inst.fmu), {"model": inst.md.modelName, "guid": inst.md.guid,
                                        "sha256": _sha256(inst.fmu), "content_sha256": _model_sources_hash(inst.fmu),
                                        "instances": []})["instances"].append(inst.name)
    versions = {}
    for p in PACKAGES:
        try:
            versions[p] = version(p)
        except PackageNotFoundError:
            versions[p] = None
    return {
        "scenario": {"file": str(system.file), "sha256": _sha256(system.file)},
        "fmus": list(fmus.values()),
        "packages": versions,
        "python": sys.version,
        "platform": platform.platform(),
        "machine": platform.machine(),
        "command": argv,
    }


def print_summary(metrics: dict, console: Console | None = None) -> None:
    """The end-of-run table: one row per side and joint."""
    console = console or Console()
    windows = [f"{a:g}-{b:g}" for a, b in metrics["force_windows"]]
    t0, t1 = metrics["time_span"]
    table = Table(title=f"Synchronization over {t0:g}-{t1:g} s ({metrics['steps']} steps, "
                        f"{metrics['wall_time_s']:.2f} s wall)")
    table.add_column("side / joint")
    table.add_column("RMS e (rad)", justify="right")
    for w in windows:
        table.add_column(f"peak |e| {w} s", justify="right")
    table.add_column(f"|e| < {metrics['settle_threshold']:g} after (s)", justify="right")
    table.add_column("RMS tau (N m)", justify="right")
    table.add_column("TV tau (N m)", justify="right")
    for side, info in metrics["sides"].items():
        for joint, m in info["joints"].items():
            settle = m["settling_time"]
            table.add_row(f"{side} {joint[-1]}", f"{m['rms_error'][f'{t0:g}-{t1:g}']:.4g}",
                          *[f"{m['peak_error_in_force_window'][w]:.4g}" for w in windows],
                          "never" if settle is None else f"{settle:.3f}",
                          f"{m['rms_torque']:.4g}", f"{m['torque_total_variation']:.4g}")
    console.print(table)
