"""Result writers: the formats a run's time series is written in.

The recorder (:class:`orchestrator.observers.recorder.Recorder`) hands a writer the
recorded rows in blocks while the run goes; the writer puts them in its file. The
contract, in call order:

1. ``Writer(folder)``: nothing is written yet;
2. ``open(columns, metadata)`` once, before any row: ``columns`` describes each
   recorded output (:class:`Column`), ``metadata`` is text to keep with the file
   (``run.json``);
3. ``write(ticks, values)`` for each block, in time order: ``ticks`` an int64 array
   of 1 ns ticks, ``values`` a float64 array of one row per tick and one column per
   :class:`Column`; the writer may keep neither array (the recorder reuses them);
4. ``flush()`` after each block: what was written so far must survive the process
   being killed (a file that a reader can open);
5. ``close(complete)`` once, also after a failure (``complete`` is then false).

Every writer stores the numbers exactly (float64, or their shortest round-trip
text), so every format of a run holds the same numbers to the bit.

Every module of this package that defines ``WRITER`` (a writer class with a
``format`` name and the ``file_name`` it writes) registers a format in
:data:`FORMATS`; the scenario schema's ``recording.formats`` and the command line's
``--format`` come from it. A new format is one new module here (and its test and
README row).
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Protocol, Sequence

import numpy as np


@dataclass(frozen=True)
class Column:
    """One recorded FMU output: ``instance.variable``, its unit ("" if none), its
    description, its causality, its type (the master's name, :mod:`..variables`: Real,
    Integer, Enumeration, Boolean, and FMI 3.0's Float32, Int8 ... UInt64; all but Real
    and Float32 whole numbers, Booleans 0 or 1) and its display unit ("" if none), from
    the FMU's model description."""

    name: str
    unit: str
    description: str
    causality: str
    type: str = "Real"
    display_unit: str = ""

    @property
    def stored(self) -> str:
        """The type its values are written as: its own, an Enumeration as an Integer
        (int32, as FMI 2.0 has them)."""
        return "Integer" if self.type == "Enumeration" else self.type

    @property
    def dtype(self) -> np.dtype:
        """The numpy dtype of :meth:`values`."""
        from ..variables import DTYPES
        return np.dtype(DTYPES[self.stored])

    def values(self, entries: np.ndarray) -> np.ndarray:
        """This column's entries of the value vector (float64) as numbers of its type."""
        from ..variables import decoded
        return decoded(entries, self.stored)

    def whole(self, entries: np.ndarray) -> list[int]:
        """The entries of a column of whole numbers as Python ints (a Boolean 0 or 1)."""
        values = self.values(entries)
        return (values.view(np.uint8) if values.dtype == np.bool_ else values).tolist()


class Writer(Protocol):
    """A result file (see the module doc for the call order)."""

    format: str
    file_name: str

    def __init__(self, folder: Path) -> None: ...
    def open(self, columns: Sequence[Column], metadata: Mapping[str, str]) -> None: ...
    def write(self, ticks: np.ndarray, values: np.ndarray) -> None: ...
    def flush(self) -> None: ...
    def close(self, complete: bool) -> None: ...


def _discover() -> dict[str, type]:
    formats = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        writer = getattr(importlib.import_module(f"{__name__}.{info.name}"), "WRITER", None)
        if writer is not None:
            formats[writer.format] = writer
    return formats


#: Writer class by format name (``csv``, ``mat``, ``parquet``).
FORMATS: dict[str, type] = _discover()


def markdown_table() -> str:
    """The README's table of the formats (a test keeps the README equal to it)."""
    rows = ["| format | file | what it holds |", "| --- | --- | --- |"]
    rows += [f"| `{name}` | `{w.file_name}` | {w.summary} |" for name, w in FORMATS.items()]
    return "\n".join(rows)
