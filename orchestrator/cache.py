"""Where the project keeps what it builds: a per-user cache, never the checkout or the
installed package.

The folder is ``$TELEOP_COSIM_CACHE`` when set, else the user's cache folder for
``teleop-cosim`` (``platformdirs.user_cache_dir``: ``~/.cache/teleop-cosim`` on
Linux). Inside it, everything is keyed by the SHA-256 of what it is built from, so
two versions of the project (two checkouts, a checkout and a wheel) share the folder
without overwriting each other's builds: ``fmus/<digest>/<Model>.fmu`` and
``native/teleop_loop_<digest>.so``.

What it holds is code that runs, so it is trusted only as far as it is this user's:
every folder it is read from must be owned by the user and writable by no one else
(:func:`private`), and every build is used only if its bytes have the SHA-256 recorded
when it was built (``<file>.sha256`` beside it, :func:`verified`); a file that does not
(planted, cut short, changed) is removed and built again.
"""
from __future__ import annotations

import hashlib
import logging
import os
import stat
from pathlib import Path

from .files import write_atomically

LOG = logging.getLogger(__name__)

#: The environment variable that names the cache folder.
VARIABLE = "TELEOP_COSIM_CACHE"


def root() -> Path:
    """The cache folder (not created)."""
    given = os.environ.get(VARIABLE)
    if given:
        return Path(given).expanduser().resolve()
    import platformdirs
    return Path(platformdirs.user_cache_dir("teleop-cosim", appauthor=False))


class CacheError(RuntimeError):
    """A cache folder this user cannot trust (owned by another, writable by others)."""


def private(folder: Path) -> Path:
    """``folder``, created for this user alone (mode 0700) if it is not there; a
    :class:`CacheError` if it, or a folder between it and the cache's root, is owned by
    another user or writable by others: what it holds could have been put there by
    someone else, and it is code."""
    top = root()
    chain = [folder]
    if folder.is_relative_to(top):
        chain += [f for f in folder.parents if f.is_relative_to(top)]
    for f in reversed(chain):  # the root first: nothing is made inside a folder that fails
        f.mkdir(mode=0o700, parents=True, exist_ok=True)
        st = f.stat()
        if st.st_uid != os.getuid():
            raise CacheError(f"{f} belongs to another user (uid {st.st_uid}): the cache holds code to run; "
                             f"set {VARIABLE} to a folder of your own")
        if st.st_mode & 0o022:
            raise CacheError(f"{f} is writable by others (mode {stat.S_IMODE(st.st_mode):o}): the cache holds "
                             f"code to run; make it 0700, or set {VARIABLE} to a folder of your own")
    return folder


def _record(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with path.open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def record(path: Path) -> None:
    """Record the digest of ``path``, just built, beside it (``<name>.sha256``)."""
    write_atomically(_record(path), sha256_of(path) + "\n")


_VERIFIED: dict[tuple, bool] = {}


def verified(path: Path) -> bool:
    """Whether ``path`` is there and is the file that was built: its bytes have the digest
    recorded when it was built (checked once per version of the file in a process). A
    file that is not (planted, cut short, changed, or built before digests were kept) is
    removed with its record, so that the caller builds it again."""
    try:
        st = path.stat()
    except FileNotFoundError:
        return False
    key = (str(path), st.st_ino, st.st_size, st.st_mtime_ns)
    if key in _VERIFIED:
        return True
    try:
        recorded = _record(path).read_text().strip()
    except FileNotFoundError:
        recorded = None
    if recorded != sha256_of(path):
        LOG.warning("%s %s: built again", path, "has no recorded digest" if recorded is None
                    else "is not the file that was built (its digest is not the one recorded)")
        path.unlink(missing_ok=True)
        _record(path).unlink(missing_ok=True)
        return False
    _VERIFIED[key] = True
    return True
