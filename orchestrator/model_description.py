"""An FMU's model description, checked as ``fmpy validate`` checks it before it is used.

:func:`problems` runs fmpy's validation on an FMU's ``modelDescription.xml``: the FMI
XML schema (a start value that is no number, a misspelt attribute), unique variable
names, the start values FMI requires, legal causality/variability/initial
combinations, units, the variable naming convention and the model structure. A
scenario refuses an FMU with any problem before anything runs, naming the instance
(:func:`.scenario.from_document`). The check costs tens of milliseconds (the schema),
so it is done once per file and process: a study's variants share their FMUs.
"""
from __future__ import annotations

from functools import lru_cache
from pathlib import Path


@lru_cache(maxsize=512)
def _problems(path: str, size: int, mtime_ns: int) -> tuple[str, ...]:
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
    empty); asked again only when the file changed (its size or time)."""
    stat = fmu.stat()
    return _problems(str(fmu), stat.st_size, stat.st_mtime_ns)
