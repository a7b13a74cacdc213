"""A study variant as a self-contained task, to run on any worker.

A :class:`Task` holds everything a run needs: the variant's scenario document (every
``fmu`` a file name of the task), the FMU files' bytes (through Dask they travel beside
the task, scattered once: each distinct FMU reaches a worker once), the command-line overrides, the
stepping loop and where it came from. :func:`run_task` runs it in a private
temporary folder (the FMUs written once per worker process, by content) and returns
every result file's bytes, so a worker needs this package installed but not the
study's checkout, and the results come back to the study's folder
(:func:`.study_folder.write_back`). A run is a function of its task alone: the same
task gives the same bytes on any worker (but ``run.json``'s paths and wall time). A
task carries the digest of the code that made it (:func:`code_digest`): a worker of
other code refuses it, so no result of other code is cached under this code's key.
"""
from __future__ import annotations

import copy
import hashlib
import json
import shutil
import signal as signal_module
import tempfile
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import cache
from .algorithm import RunInterrupted
from .files import write_atomically
from .scenario import from_document, with_overrides

@dataclass
class Task:
    name: str
    #: The scenario document, validated against the schema by the study that made the
    #: task (:func:`.study.pack`; the worker checks it against the FMUs only); every
    #: instance's ``fmu`` is a key of ``fmus``.
    document: dict
    #: FMU file name -> its bytes (empty when they travel beside the task, see :func:`run_task`).
    fmus: dict[str, Any]
    overrides: dict = field(default_factory=dict)
    loop: str = "auto"
    origin: dict = field(default_factory=dict)
    #: The file name the scenario is run as (errors and run.json name it).
    file_name: str = "scenario.json"
    #: The command line that asked for the run (run.json's ``command``).
    command: list = field(default_factory=list)
    #: Files the document names beside it (its recorded ``inputs``): name -> bytes.
    attachments: dict[str, bytes] = field(default_factory=dict)
    #: The signals a study's figures overlay: name -> ``instance.variable`` (the
    #: analysis report's :meth:`~.analysis.report.Report.series`).
    series: dict[str, str] = field(default_factory=dict)


@dataclass
class TaskResult:
    """What a task gives back: its result files (name -> bytes), its metrics, the
    series of its figures, or the error that stopped it (``signal``: the number of the
    signal that interrupted it, 0 if none)."""

    name: str
    files: dict[str, bytes] = field(default_factory=dict)
    metrics: dict | None = None
    series: dict[str, np.ndarray] | None = None
    error: str | None = None
    signal: int = 0


#: The modules that make a study's tables, figures and tasks, or analyse results after
#: the fact, not a variant's results: a change to them alone leaves the cached results valid.
STUDY_SIDE = {"study.py", "study_folder.py", "sweep.py", "engine.py", "watched.py", "cli.py", "bench.py",
              "analysis/comparison.py", "analysis/seeds.py", "analysis/convergence.py", "analysis/recurrence.py",
              "study.schema.json"}


@lru_cache(maxsize=1)
def code_digest() -> str:
    """SHA-256 over the code that makes a variant's results (this package but
    :data:`STUDY_SIDE`): a cached result is reused only from the same code, and a worker
    runs only the tasks of its own code."""
    h = hashlib.sha256()
    root = Path(__file__).parent
    for f in sorted(root.rglob("*")):
        name = f.relative_to(root).as_posix()
        if f.suffix in (".py", ".c", ".json") and "__pycache__" not in f.parts and name not in STUDY_SIDE:
            h.update(name.encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


class OtherCode(RuntimeError):
    """A task made by other code than the worker's: its results would be cached under
    a key they do not belong to."""


def digest(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def packed_name(path: Path, sha256: str) -> str:
    """The name of an FMU in a task: its content digest (``sha256``, hex) and its file name."""
    return f"{sha256[:16]}_{path.name}"


def _worker_fmus(fmus: Mapping[str, bytes]) -> Path:
    """The folder of task FMUs, in this user's cache (:func:`.cache.private`), each
    written atomically unless a file of its name already holds exactly its bytes (names
    hold the content digest, so the tasks of one machine share them; a file of that name
    with other bytes, planted or cut short, is replaced)."""
    folder = cache.private(cache.root() / "tasks")
    for name, data in fmus.items():
        path = folder / name
        if not (path.is_file() and path.stat().st_size == len(data) and path.read_bytes() == data):
            write_atomically(path, data)
    return folder


def run_task(task: Task, fmus: Mapping[str, bytes] | None = None) -> TaskResult:
    """Run one task (a worker's entry point), with its FMUs' bytes given apart when
    ``fmus`` is (Dask resolves futures in a task's arguments, not inside it: a Dask
    worker, which keeps its FMUs unzipped across its tasks); errors come back as text."""
    from .runner import run_scenario, table_recorder  # here: a worker imports what it runs

    from .execution import keep_unpacked

    if fmus is not None:  # on a Dask worker: its next tasks run the same FMUs, unzipped once
        keep_unpacked()
    theirs, ours = task.origin.get("code"), code_digest()
    if theirs != ours:  # checked before anything runs or is written
        return TaskResult(task.name, error=f"{OtherCode.__name__}: this worker runs other code than the study's "
                                           f"(code digest {ours[:16]}, the task's {str(theirs)[:16]}): install the "
                                           "same version of teleop-cosim on every worker")
    # a folder named by the task's content and name: the paths run.json records are the
    # same on every worker, so the same task gives the same files, Parquet metadata
    # included; taken already (two equal tasks at once, or a run killed there), a fresh one
    work = Path(tempfile.gettempdir()) / f"teleop_task_{task.origin.get('key', '')[:16]}_{task.name}"
    try:
        work.mkdir()
    except FileExistsError:
        work = Path(tempfile.mkdtemp(prefix="teleop_task_"))
    try:
        folder = _worker_fmus(task.fmus if fmus is None else fmus)
        doc = copy.deepcopy(task.document)
        for inst in doc["instances"].values():
            inst["fmu"] = str(folder / inst["fmu"])
        file = work / task.file_name
        write_atomically(file, json.dumps(task.document, indent=1) + "\n")
        for name, data in task.attachments.items():
            write_atomically(work / name, data)
        # the study validated the document against the schema when it made the variant (2 ms
        # a task, beside runs of 0.1 s); the FMUs, the worker's own files, are checked here
        system = with_overrides(from_document(file, doc, lambda name: None, schema_checked=True), **task.overrides)
        recorder, table = table_recorder(system, list(task.series.values()))
        metrics, _ = run_scenario(system, work / "out", figures_on=False, quiet=True, observers=[recorder],
                                  origin=task.origin, loop=task.loop, command=task.command or None)
        t, data = table.table()
        series = {"time": t, **{name: data[:, k] for k, name in enumerate(task.series)}}
        return TaskResult(task.name, files_of(work / "out"), metrics, series)
    except RunInterrupted as exc:  # a signal: the caller decides whether the others go on
        return TaskResult(task.name, files_of(work / "out"), error=f"{type(exc).__name__}: {exc}",
                          signal=exc.signal or signal_module.SIGINT)
    except Exception as exc:  # noqa: BLE001 - reported per variant; the others go on
        return TaskResult(task.name, files_of(work / "out"), error=f"{type(exc).__name__}: {exc}")  # what it wrote
    finally:
        shutil.rmtree(work, ignore_errors=True)


def files_of(folder: Path) -> dict[str, bytes]:
    """The result files of a run's folder: name -> bytes."""
    if not folder.is_dir():
        return {}
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file() and not p.name.startswith(".")}
