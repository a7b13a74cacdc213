"""The Python code each FMU bundles, and the rule that no FMU runs another's.

A pythonfmu FMU runs in its host's interpreter: the FMU inserts its ``resources/``
folder at the front of ``sys.path`` and imports its script, and every module it
imports lands in the one ``sys.modules``. A module name that is already there is
not imported again, so two FMUs bundling different code under one name would
silently both run the first one's code.

The project's FMUs give each bundled unit (a module ``X.py`` or a package ``X/``
under ``resources/``) a content name ``X_<digest>``
(:func:`orchestrator.packaging.content_named`), so FMUs built from different
sources import different names and run side by side, each its own code. This
module enforces the rest, before any FMU is instantiated:

* a content-named unit must match its name (else the FMU was modified after it was
  built);
* units of one name bundled by two FMUs of a system, or by an FMU and one that ran
  earlier in this process, must be byte-identical;
* a unit whose name this process has already imported from elsewhere (a plain
  ``teleopmodels`` of an FMU built before content names, or of the host itself)
  must be byte-identical to the file it was imported from.

A content-named unit that is already in ``sys.modules`` is not compared with it: its
name fixes its bytes, and whatever loaded an FMU without this check could have
changed the process anyway. Only pythonfmu FMUs (``resources/slavemodule.txt``) are
looked at; other FMUs' resources are data.
"""
from __future__ import annotations

import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from .packaging import CONTENT_NAME, NAME_DIGITS, python_units, unit_digest


class CodeConflict(ValueError):
    """An FMU would run code other than its own; ``instance`` is the one at fault."""

    def __init__(self, instance: str, message: str) -> None:
        super().__init__(message)
        self.instance = instance


@dataclass(frozen=True)
class Unit:
    """One importable unit an FMU bundles: its files by path inside it (``""`` for a
    module) and their :func:`~orchestrator.packaging.unit_digest`."""

    name: str
    files: Mapping[str, bytes]
    digest: str


def _units(files: dict[str, bytes]) -> dict[str, Unit]:
    """The units among an FMU's files (paths relative to the FMU root)."""
    if "resources/slavemodule.txt" not in files:
        return {}
    return {u: Unit(u, f, unit_digest(f)) for u, f in python_units(files).items()}


_FROM_ZIP: dict[tuple[str, int, int], dict[str, Unit]] = {}


def bundled_units(fmu: Path) -> dict[str, Unit]:
    """The Python units of the FMU file ``fmu`` (cached while the file is unchanged)."""
    st = fmu.stat()
    key = (str(fmu), st.st_size, st.st_mtime_ns)
    if key not in _FROM_ZIP:
        with zipfile.ZipFile(fmu) as z:
            _FROM_ZIP[key] = _units({i.filename: z.read(i) for i in z.infolist()
                                     if not i.is_dir() and i.filename.startswith("resources/")})
    return _FROM_ZIP[key]


def runs_in_python(fmu: Path) -> bool:
    """Whether ``fmu`` is a pythonfmu FMU (one that bundles Python code): its execution
    tool is the Python interpreter it is loaded into (it declares ``needsExecutionTool``)."""
    return bool(bundled_units(fmu))


def extracted_units(folder: Path) -> dict[str, Unit]:
    """The Python units of an FMU unzipped into ``folder``."""
    return _units({p.relative_to(folder).as_posix(): p.read_bytes()
                   for p in (folder / "resources").rglob("*") if p.is_file()})


#: Units this process has loaded through :func:`claim`: name -> (digest, FMU file).
_LOADED: dict[str, tuple[str, str]] = {}


def _differs_from_imported(unit: Unit) -> str | None:
    """Why the module already imported under ``unit.name`` is not ``unit``'s code, or
    ``None`` when every file of ``unit`` is byte-identical at the module's origin."""
    module = sys.modules[unit.name]
    paths = list(getattr(module, "__path__", None) or [])
    origin = Path(paths[0]) if paths else Path(module.__file__) if getattr(module, "__file__", None) else None
    if origin is None:
        return f"this process has the built-in module '{unit.name}'"
    for rel, data in unit.files.items():
        path = origin if rel == "" else origin / rel
        try:
            same = path.read_bytes() == data
        except OSError:
            same = False
        if not same:
            return f"this process already imported '{unit.name}' from {origin}, and {path.name} there differs"
    return None


def check(fmus: Mapping[str, Path]) -> None:
    """Refuse (:class:`CodeConflict`) a set of FMUs, by instance name, of which one
    would run code it does not bundle; see the module docstring for the rules."""
    seen: dict[str, tuple[str, str]] = {}  # unit name -> (digest, instance)
    for instance, fmu in fmus.items():
        for name, unit in bundled_units(fmu).items():
            named = CONTENT_NAME.match(name)
            if named and named["digest"] != unit.digest[:NAME_DIGITS]:
                raise CodeConflict(instance, f"{fmu.name}: the code in resources/{name} does not match its "
                                             "content name: the FMU was modified after it was built")
            if name in seen and seen[name][0] != unit.digest:
                raise CodeConflict(instance, f"{fmu.name} and the FMU of instance '{seen[name][1]}' bundle different "
                                             f"code named '{name}'; in one process both would run the first one's")
            seen[name] = (unit.digest, instance)
            if name in _LOADED and _LOADED[name][0] != unit.digest:
                raise CodeConflict(instance, f"{fmu.name} bundles code named '{name}' that differs from the one "
                                             f"{_LOADED[name][1]} loaded earlier in this process")
            if not named and name not in _LOADED and name in sys.modules:
                why = _differs_from_imported(unit)
                if why:
                    raise CodeConflict(instance, f"{fmu.name} bundles code named '{name}', but {why}")


def claim(instance: str, fmu: Path, folder: Path) -> None:
    """Record that ``fmu``, unzipped into ``folder``, is about to run in this process;
    refuse it if the unzipped code is not what :func:`check` accepted."""
    expected = bundled_units(fmu)
    found = extracted_units(folder)
    if {n: u.digest for n, u in found.items()} != {n: u.digest for n, u in expected.items()}:
        raise CodeConflict(instance, f"{fmu.name} changed on disk between its check and its start")
    check({instance: fmu})
    for name, unit in found.items():
        _LOADED.setdefault(name, (unit.digest, str(fmu)))


def code_digests(fmu: Path) -> dict[str, str]:
    """SHA-256 (:func:`~orchestrator.packaging.unit_digest`) of each Python unit the FMU
    bundles, by name: the code that runs for it (``run.json``)."""
    return {name: unit.digest for name, unit in sorted(bundled_units(fmu).items())}
