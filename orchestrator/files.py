"""Writing result and build files atomically.

Every file the orchestrator writes goes through a temporary file in the target's
folder (created with ``O_EXCL``, so never through a symlink planted there) and an
``os.replace`` onto the target (which replaces a symlink at that name rather than
writing through it): a reader sees the old file or the whole new one, never a half
written one. Files get the ordinary mode ``0666`` less the umask (``0644`` under the
usual umask), not ``mkstemp``'s ``0600``.
"""
from __future__ import annotations

import fcntl
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterable, Iterator


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextmanager
def replacing(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to; on a clean exit it replaces
    ``path``, on an exception it is removed and ``path`` is untouched."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        os.close(fd)
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.lexists(tmp):
            os.unlink(tmp)
        raise


def write_atomically(path: Path, data: str | bytes) -> None:
    """Write ``data`` (text is UTF-8) to ``path`` atomically; an error names ``path``."""
    try:
        with replacing(path) as tmp:
            tmp.write_bytes(data.encode() if isinstance(data, str) else data)
    except OSError as exc:
        raise _naming(exc, path) from None


def _naming(exc: OSError, path: Path) -> OSError:
    """``exc`` as an error about ``path`` (not about the temporary file beside it)."""
    return exc if exc.filename == str(path) else OSError(exc.errno, exc.strerror, str(path))


class GrowingFile:
    """A new file at ``path`` that grows by whole records while a run goes (a time
    series, a log). Made under a temporary name and moved onto ``path`` at once, so it
    replaces an old file or symlink there and never writes through one. Each
    :meth:`append` adds lines; when a write fails (a full disk) the file is cut back
    to its last whole line and the error names ``path``."""

    def __init__(self, path: Path) -> None:
        self.path = path
        with replacing(path) as tmp:
            self._fd = os.open(tmp, os.O_WRONLY | os.O_APPEND | os.O_NOFOLLOW)
        self._size = 0

    def append(self, lines: bytes) -> None:
        view, done = memoryview(lines), 0
        try:
            while done < len(view):
                done += os.write(self._fd, view[done:])
        except OSError as exc:
            kept = self._size + bytes(view[:done]).rfind(b"\n") + 1  # the whole lines written
            try:
                os.ftruncate(self._fd, kept)
            except OSError:
                pass  # the error below is what matters
            self._size = kept
            raise _naming(exc, self.path) from None
        self._size += len(lines)

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


class FolderInUse(RuntimeError):
    """Another process holds the lock of a results folder."""


@contextmanager
def locked(folder: Path) -> Iterator[None]:
    """Hold ``folder/.lock`` (an advisory ``flock``) for as long as the block runs, so
    two runs never write into one folder at once; :class:`FolderInUse` if another
    process holds it. The lock goes with the process, so a killed run leaves none."""
    folder.mkdir(parents=True, exist_ok=True)
    fd = os.open(folder / ".lock", os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o666 & ~_umask())
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise FolderInUse(f"{folder} is in use by another run") from None
        yield
    finally:
        os.close(fd)


def clear(folder: Path, patterns: Iterable[str]) -> None:
    """Remove what an earlier run left in ``folder`` under the glob ``patterns`` (files,
    symlinks and folders; never anything a link points to)."""
    for pattern in patterns:
        for path in folder.glob(pattern):
            if path.is_dir() and not path.is_symlink():
                shutil.rmtree(path)
            else:
                path.unlink()
