"""Limits on the zip archives a run opens (FMUs, SSP archives), checked from the
archive's directory before any member is read or extracted; an FMU's content
digest; the names FMUs get inside an archive the project writes.

A small archive can expand to far more than its size. Python's ``zipfile`` never
produces more than a member's declared size, so the declared sizes bound what a read
costs; these limits bound the declared sizes.
"""
from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path
from typing import Callable, Iterable

#: Bytes an archive may expand to.
MAX_UNPACKED = 1 << 30
#: Members an archive may hold.
MAX_MEMBERS = 10_000
#: Expansion (unpacked / packed) allowed for a member above :data:`RATIO_FREE` bytes.
MAX_RATIO = 100
#: Unpacked bytes of a member below which any expansion is fine (text compresses well).
RATIO_FREE = 16 << 20


class ArchiveTooLarge(ValueError):
    """An archive beyond the limits above."""


def check(archive: zipfile.ZipFile) -> None:
    """Refuse (:class:`ArchiveTooLarge`) an archive beyond the limits of this module."""
    members = archive.infolist()
    if len(members) > MAX_MEMBERS:
        raise ArchiveTooLarge(f"holds {len(members)} files, more than {MAX_MEMBERS}")
    unpacked = sum(m.file_size for m in members)
    if unpacked > MAX_UNPACKED:
        raise ArchiveTooLarge(f"expands to {unpacked / 2**20:.0f} MiB, more than {MAX_UNPACKED >> 20} MiB")
    for m in members:
        if m.file_size > RATIO_FREE and m.file_size > MAX_RATIO * max(m.compress_size, 1):
            raise ArchiveTooLarge(f"member {m.filename[:80]} expands {m.file_size / max(m.compress_size, 1):.0f} "
                                  f"times, to {m.file_size / 2**20:.0f} MiB (at most {MAX_RATIO} times)")


#: Digests computed in this process: (kind, file identity) -> digest (see :func:`_once`).
_DIGESTS: dict[tuple, str] = {}


def identity(path: Path) -> tuple:
    """What tells one state of a file from another: its resolved path, device, inode,
    size, and modification and change times in ns."""
    st = Path(path).stat()
    return str(Path(path).resolve()), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns, st.st_ctime_ns


def _once(kind: str, path: Path, compute: Callable[[Path], str]) -> str:
    """``compute(path)``, once per state of the file in this process (:func:`identity`),
    so a file rewritten (in place or replaced) is digested again. A run asks for its
    FMUs' digests several times (``resolved.json``, ``run.json``) and a study's worker
    for the same FMUs in every task: unzipping them each time cost a short run 10-15 %
    of its wall time."""
    key = (kind, *identity(path))
    if key not in _DIGESTS:
        _DIGESTS[key] = compute(Path(path))
    return _DIGESTS[key]


def content_digest(fmu: Path) -> str:
    """SHA-256 of an FMU's content except its modelDescription.xml (whose GUID and date
    change on every pythonfmu build): equal digests mean the same model code."""
    def compute(path: Path) -> str:
        h = hashlib.sha256()
        with zipfile.ZipFile(path) as z:
            for name in sorted(z.namelist()):
                if name != "modelDescription.xml":
                    h.update(name.encode() + b"\0" + z.read(name))
        return h.hexdigest()
    return _once("content", fmu, compute)


def file_digest(path: Path) -> str:
    """SHA-256 of a file's bytes (computed once per state of the file, as :func:`content_digest`)."""
    return _once("file", path, lambda p: hashlib.sha256(p.read_bytes()).hexdigest())


def packed_names(fmus: Iterable[Path]) -> dict[Path, str]:
    """The file name of each FMU inside an archive that packs them side by side (SSP,
    container): its own file name, unless FMUs of other bytes have that name too, then
    ``<stem>_<first 12 hex digits of its SHA-256>.fmu``. Keyed by content, so two
    different FMUs of one file name are never merged into one, and FMUs of the same
    bytes are packed once."""
    digests = {path: hashlib.sha256(path.read_bytes()).hexdigest() for path in dict.fromkeys(fmus)}
    contents: dict[str, set[str]] = {}
    for path, sha256 in digests.items():
        contents.setdefault(path.name, set()).add(sha256)
    return {path: path.name if len(contents[path.name]) == 1 else f"{path.stem}_{sha256[:12]}{path.suffix}"
            for path, sha256 in digests.items()}
