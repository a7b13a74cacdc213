"""Where the project keeps what it builds: a per-user cache, never the checkout or the
installed package.

The folder is ``$TELEOP_COSIM_CACHE`` when set, else the user's cache folder for
``teleop-cosim`` (``platformdirs.user_cache_dir``: ``~/.cache/teleop-cosim`` on
Linux). Inside it, everything is keyed by the SHA-256 of what it is built from, so
two versions of the project (two checkouts, a checkout and a wheel) share the folder
without overwriting each other's builds: ``fmus/<digest>/<Model>.fmu`` and
``native/teleop_loop_<digest>.so``.
"""
from __future__ import annotations

import os
from pathlib import Path

#: The environment variable that names the cache folder.
VARIABLE = "TELEOP_COSIM_CACHE"


def root() -> Path:
    """The cache folder (not created)."""
    given = os.environ.get(VARIABLE)
    if given:
        return Path(given).expanduser().resolve()
    import platformdirs
    return Path(platformdirs.user_cache_dir("teleop-cosim", appauthor=False))
