"""The scenarios and studies that ship with the package: listed, copied, named.

They are ``scenarios/*.json`` of a checkout, installed as the package
``teleop_scenarios``. A command's SCENARIO or STUDY argument that names no existing
file, is a bare name (no folder part) and matches a bundled file, with or without
``.json``, is that bundled file: an existing file of that name always wins, so a
copied and edited scenario runs as edited.
"""
from __future__ import annotations

import json
import shutil
from importlib.util import find_spec
from pathlib import Path


def folder() -> Path:
    """Where the bundled files are."""
    return Path(find_spec("teleop_scenarios").origin).parent


def catalogue() -> dict[str, tuple[str, str]]:
    """File name -> (``scenario`` or ``study``, its description), sorted by name."""
    out = {}
    for f in sorted(folder().glob("*.json")):
        doc = json.loads(f.read_text())
        kind = "study" if {"variants", "sweep"} & set(doc) else "scenario"
        out[f.name] = (kind, doc.get("description", ""))
    return out


def resolve(given: Path) -> Path:
    """``given`` if it exists or is no bare name, else the bundled file it names."""
    if given.exists() or given.parent != Path("."):
        return given
    for name in (given.name, f"{given.name}.json"):
        if (folder() / name).is_file():
            return folder() / name
    return given


def copy(dest: Path, names: list[str] | None = None) -> list[Path]:
    """Copy the bundled files ``names`` (default all; a study needs its base, so copy
    both) into ``dest``, created if missing; an existing file there is not
    overwritten. Returns the files written."""
    known = catalogue()
    chosen = [n if n.endswith(".json") else f"{n}.json" for n in names] if names else list(known)
    unknown = [n for n in chosen if n not in known]
    if unknown:
        raise KeyError(f"no bundled scenario or study named {', '.join(unknown)} "
                       f"(bundled: {', '.join(known)})")
    dest.mkdir(parents=True, exist_ok=True)
    written = []
    for name in chosen:
        target = dest / name
        if not target.exists():
            shutil.copyfile(folder() / name, target)
            written.append(target)
    return written
