"""An FMU's model description, checked as ``fmpy validate`` checks it before it is used.

:func:`problems` runs fmpy's validation on an FMU's ``modelDescription.xml``: the FMI
XML schema (a start value that is no number, a misspelt attribute), unique variable
names, the start values FMI requires, legal causality/variability/initial
combinations, units, the variable naming convention and the model structure. A
scenario refuses an FMU with any problem before anything runs, naming the instance
(:func:`.scenario.from_document`). The check costs tens of milliseconds (the schema),
so it is done once per file and process: a study's variants share their FMUs.
:func:`read` is the description itself, parsed once per file and process for the
same reason (a worker makes a system for each of a study's short variants).
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from fmpy.model_description import ModelDescription


def _stamp(fmu: Path) -> tuple[str, int, int, int]:
    """What says a file is still the one read: its path, inode, size and time (a
    file replaced, as files are written atomically, has a new inode even within the
    clock's granularity)."""
    stat = fmu.stat()
    return str(fmu), stat.st_ino, stat.st_size, stat.st_mtime_ns


@lru_cache(maxsize=512)
def _problems(path: str, inode: int, size: int, mtime_ns: int) -> tuple[str, ...]:
    from fmpy.model_description import ValidationError, read_model_description

    try:
        read_model_description(path, validate=True, validate_variable_names=True, validate_model_structure=True)
    except ValidationError as exc:
        return tuple(exc.problems)
    except Exception as exc:  # noqa: BLE001 - fmpy's own words for what it cannot read
        return (str(exc),)
    return ()


def problems(fmu: Path) -> tuple[str, ...]:
    """What fmpy's validation finds wrong with the model description of ``fmu`` (none:
    empty); asked again only when the file changed (:func:`_stamp`)."""
    return _problems(*_stamp(fmu))


@lru_cache(maxsize=512)
def _read(path: str, inode: int, size: int, mtime_ns: int) -> ModelDescription:
    from fmpy import read_model_description

    return read_model_description(path, validate=False)


def read(fmu: Path) -> ModelDescription:
    """The model description of ``fmu``, unvalidated (:func:`problems` says what is
    wrong with it), parsed again only when the file changed (:func:`_stamp`). The
    object is shared by every caller: read it, never change it."""
    return _read(*_stamp(fmu))
