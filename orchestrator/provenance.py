"""Provenance of a run: ``run.json``, what produced it and how it ended.

Written when the run starts (``status: running``) and again when it ends, with
``status`` ``complete``, ``terminated`` (an FMU ended its own simulation:
``terminated_by``), ``failed`` or ``interrupted``, the error if any, the steps taken,
the simulation time reached and the wall time.
"""
from __future__ import annotations

import hashlib
import platform
import sys
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

from . import archives, build, isolation
from .scenario import System

PACKAGES = ("fmpy", "pythonfmu", "numpy", "scipy", "matplotlib", "pyarrow", "jsonschema", "rich", "tabulate", "dask",
            "distributed", "platformdirs")


@lru_cache(maxsize=1)
def _compiler() -> dict | None:
    from .packaging import c_compiler_version
    return c_compiler_version()


@lru_cache(maxsize=1)
def project_version() -> str:
    """This package's version, with the git commit (and ``+dirty`` for uncommitted
    changes) when it runs from a git checkout; asked once per process (three git calls)."""
    import subprocess

    try:
        text = version("teleop-cosim")
    except PackageNotFoundError:
        text = "unknown"
    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "-C", str(here), "rev-parse", "--short", "HEAD"], capture_output=True,
                                text=True, timeout=10)
        if commit.returncode != 0:
            return text
        toplevel = subprocess.run(["git", "-C", str(here), "rev-parse", "--show-toplevel"], capture_output=True,
                                  text=True, timeout=10).stdout.strip()
        if Path(toplevel).resolve() != here.parent:  # installed inside somebody else's repository
            return text
        dirty = subprocess.run(["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
                               capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):  # no git
        return text
    return f"{text} (commit {commit.stdout.strip()}{'+dirty' if dirty else ''})"


def provenance(system: System, argv: list[str]) -> dict:
    """What produces a run: scenario and FMU hashes, versions, platform, command line;
    its ``status`` is ``running`` until :func:`ended` says how it ended."""
    fmus = {}
    for inst in system.instances.values():
        fmus.setdefault(str(inst.fmu), {"model": inst.md.modelName, "guid": inst.md.guid,
                                        "sha256": archives.file_digest(inst.fmu), "content_sha256": archives.content_digest(inst.fmu),
                                        "code": isolation.code_digests(inst.fmu), "instances": []})["instances"].append(inst.name)
    return {
        "scenario": {"file": str(system.file),  # a document from the Python API has no file
                     "sha256": hashlib.sha256(system.file.read_bytes()).hexdigest() if system.file.is_file() else None},
        "fmus": list(fmus.values()),
        "project": project_version(),
        "packages": {p: build.installed_version(p) for p in PACKAGES},
        "c_compiler": _compiler(),
        "python": sys.version,
        "platform": platform.platform(),
        "machine": platform.machine(),
        "command": argv,
        "status": "running",
    }


def ended(record: dict, status: str, steps: int, reached: float, wall_time: float,
          error: BaseException | None = None) -> dict:
    """``record`` with how the run ended: ``status`` (``complete``, ``terminated``,
    ``failed`` or ``interrupted``), the steps taken, the simulation time reached (s), the wall time
    (s) and the error's message."""
    out = {**record, "status": status, "steps": steps, "time_reached": reached, "wall_time_s": wall_time}
    if error is not None:
        out["error"] = f"{type(error).__name__}: {error}"
    return out
