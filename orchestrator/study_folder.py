"""A study's results folder, and that it holds this study's results and nothing else.

What the folder holds::

    study.json                  the study file it belongs to
    <variant>/                  a variant's result files, as its run wrote them, and
    <variant>/results.sha256    the SHA-256 of each and of its dataset part (written last;
                                ``sha256sum -c`` reads it, from the study's folder)
    timeseries/variant=<variant>/timeseries.parquet
                                the study's dataset, one part per variant
    comparison.*, statistics.*, paired.*, convergence.*, *.png
                                the tables and figures (:mod:`.analysis.comparison`)

The rules:

* **One study per folder.** A folder whose ``study.json`` names another study file is
  refused before anything runs (choose another ``--out``); two studies at once are
  refused by the folder's lock, as two runs are (:func:`.files.locked`).
* **What it replaces goes.** A variant's results are replaced whole: its old folder and
  dataset part are removed before its new files are written, so a rerun that fails
  leaves no old metrics behind. Variants no longer in the study leave the folder and
  the dataset when the study runs.
* **Read back only what is intact.** A variant's results are reused only when every
  file ``results.sha256`` lists has its recorded digest (else it runs again).
* **No link followed.** A symbolic link where the study puts a folder or a file is
  removed, never written through, and a variant with a link among its results is not
  read back.
"""
from __future__ import annotations

import hashlib
import json
import logging
import shutil
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path
from typing import Iterable

from .files import write_atomically
from .scenario import ScenarioError
from .tasks import TaskResult

LOG = logging.getLogger("orchestrator")

#: The study's time series, one Parquet file per variant (a hive-partitioned dataset).
DATASET = "timeseries"
#: The file that says which study the folder belongs to.
CLAIM = "study.json"
#: The digests of a variant's result files, in its folder.
DIGESTS = "results.sha256"
_PART = "timeseries.parquet"


def part(out: Path, name: str) -> Path:
    """The dataset part of the variant ``name``."""
    return out / DATASET / f"variant={name}" / _PART


def _remove(path: Path) -> None:
    """Remove ``path`` (a folder with what it holds, a file or a link, never what a
    link points to), if it is there."""
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path)
    elif path.is_symlink() or path.exists():
        path.unlink()


def _real_folder(path: Path) -> Path:
    """``path`` as a folder of its own: a link or a file there is removed first."""
    if path.is_symlink() or (path.exists() and not path.is_dir()):
        path.unlink()
    path.mkdir(parents=True, exist_ok=True)
    return path


def claim(out: Path, study_file: Path, variants: Iterable[str]) -> None:
    """Make ``out`` the folder of the study ``study_file`` whose variants are
    ``variants``: refused (:class:`.scenario.ScenarioError` on ``--out``) when it is
    another study's; the results of variants no longer in the study are removed.
    (``out`` itself may be a link: the user chose it.)"""
    file = out / CLAIM
    if file.is_symlink():
        file.unlink()
    if file.is_file():
        try:
            owner = json.loads(file.read_text()).get("study")
        except (OSError, ValueError, AttributeError):
            owner = None
        if owner != str(study_file):
            raise ScenarioError(out, "--out", f"holds the results of another study ({owner or 'unreadable ' + CLAIM}); "
                                              "give this one a folder of its own, or remove that one")
    write_atomically(file, json.dumps({"study": str(study_file)}, indent=1) + "\n")
    keep = set(variants)
    stale = sorted({p.name for p in out.iterdir() if (p / DIGESTS).is_file() and not p.is_symlink()} - keep)
    dataset = out / DATASET
    if dataset.is_symlink():
        dataset.unlink()
    elif dataset.is_dir():
        stale_parts = sorted({p.name.partition("=")[2] for p in dataset.glob("variant=*")} - keep)
        stale = sorted(set(stale) | set(stale_parts))
    for name in stale:
        _remove(out / name)
        _remove(out / DATASET / f"variant={name}")
    if stale:
        LOG.info("removed the results of %d variants no longer in the study: %s", len(stale), ", ".join(stale))


def write_back(out: Path, result: TaskResult) -> None:
    """Put a task's result files into ``out/<name>/`` and its Parquet time series into
    the dataset, replacing whatever the variant had there, each written atomically;
    then ``results.sha256``."""
    folder, piece = out / result.name, part(out, result.name)
    _remove(folder)
    _remove(piece.parent)
    _real_folder(folder)
    sums = []
    for name, data in result.files.items():
        target = piece if name == _PART else folder / name
        if target is piece:
            _real_folder(_real_folder(out / DATASET) / piece.parent.name)
        write_atomically(target, data)
        sums.append(f"{hashlib.sha256(data).hexdigest()}  {target.relative_to(out).as_posix()}\n")
    write_atomically(folder / DIGESTS, "".join(sums))


class Writer:
    """Writes task results back into ``out`` (:func:`write_back`) on a thread of its
    own, in the order given, while the study waits for the next result: the worker
    runs on meanwhile. A context manager: leaving it waits until every result given is
    on disk (also when the study stops with an error or a signal), then raises the
    first write that failed (unless the study is stopping with an error of its own);
    :meth:`put` raises it as soon as it is known."""

    def __init__(self, out: Path) -> None:
        self.out = out
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="teleop-write-back")
        self._writes: list[Future] = []

    def put(self, result: TaskResult) -> None:
        """Write ``result`` back after those given before it."""
        self._check(done_only=True)
        self._writes.append(self._pool.submit(write_back, self.out, result))

    def _check(self, done_only: bool) -> None:
        for write in [w for w in self._writes if w.done() or not done_only]:
            write.result()  # a write that failed raises here
            self._writes.remove(write)

    def __enter__(self) -> "Writer":
        return self

    def __exit__(self, kind, *exc) -> None:
        self._pool.shutdown(wait=True)
        if kind is None:
            self._check(done_only=False)
        for write in self._writes:  # the study stops with its own error: this one is said
            if write.exception() is not None:
                LOG.error("writing a result back failed: %s", write.exception())


def intact(out: Path, name: str, needed: Iterable[str]) -> bool:
    """Whether the results of the variant ``name`` are as written: every file its
    ``results.sha256`` lists (among them ``needed``, relative to ``out``) has its digest,
    and none of them, nor their folders, is a link."""
    listed = out / name / DIGESTS
    try:
        if any(p.is_symlink() for p in (out / DATASET, out / name, listed)):
            return False
        sums = {}
        for line in listed.read_text().splitlines():
            digest, relative = line.split("  ", 1)
            sums[relative] = digest
    except (OSError, ValueError):
        return False
    own = part(out, name).relative_to(out).as_posix()
    if not set(needed) <= set(sums) or any(r != own and not r.startswith(f"{name}/") for r in sums):
        return False
    for relative, expected in sums.items():
        path = out / relative
        if path.is_symlink() or path.parent.is_symlink() or not path.is_file():
            return False
        if hashlib.sha256(path.read_bytes()).hexdigest() != expected:
            return False
    return True
