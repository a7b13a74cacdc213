"""``csv``: ``timeseries.csv``, streamed as the run goes.

A header ``time,<instance.variable>,...`` and one line per recorded point: the time
in seconds and every value, each Real in Python's shortest round-trip form
(``repr``), so the text reads back to the same doubles, each Integer, Enumeration and
Boolean as a whole number (Booleans 0 or 1). Each block of lines is
appended whole as the recorder writes it: a run that is killed leaves every row up to
its last block, and a full disk cuts the file back to the last whole block.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from teleopmodels.timebase import to_seconds

from ..files import GrowingFile
from . import Column


def header_field(name: str) -> str:
    """``name`` as a CSV field (RFC 4180, as Python's csv module writes it): quoted, its
    quotes doubled, when it holds a comma, a quote or a line break. FMI names may hold
    any of them (``der(x,"y")``); a plain name stays as it is."""
    if any(c in name for c in ',"\r\n'):
        return '"' + name.replace('"', '""') + '"'
    return name


class CsvWriter:
    format = "csv"
    file_name = "timeseries.csv"
    summary = ("time (s) and every recorded output, Reals as shortest round-trip text, Integers, Enumerations and "
               "Booleans as whole numbers; streamed, so a killed run keeps its rows")

    def __init__(self, folder: Path) -> None:
        self.path = folder / self.file_name
        self._file = None
        self._whole: list[int] = []  # the columns (time first) written as whole numbers

    def open(self, columns: Sequence[Column], metadata: Mapping[str, str]) -> None:
        # a 64-bit integer is read from its entry's bytes, every other whole number converted
        self._whole = [(j + 1, c) for j, c in enumerate(columns) if c.type not in ("Real", "Float32")]
        self._file = GrowingFile(self.path)
        self._file.append((",".join(header_field(n) for n in ["time"] + [c.name for c in columns]) + "\n").encode())

    def write(self, ticks: np.ndarray, values: np.ndarray) -> None:
        rows = np.column_stack([to_seconds(ticks), values]).tolist()
        whole = [(j, c.whole(values[:, j - 1])) for j, c in self._whole]
        for k, row in enumerate(rows if whole else ()):
            for j, column in whole:
                row[j] = column[k]
        self._file.append("".join(",".join(map(repr, row)) + "\n" for row in rows).encode())

    def flush(self) -> None:
        pass  # every block is handed to the system as it is written

    def close(self, complete: bool) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None


WRITER = CsvWriter
