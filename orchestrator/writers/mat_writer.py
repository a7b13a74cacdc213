"""``mat``: ``timeseries.mat``, a MATLAB file written by ``scipy.io.savemat``.

Variables: ``time`` (s) and ``ticks`` (int64, 1 ns ticks) as columns; ``signals``, a
struct with one field per recorded output; ``units`` and ``names``, structs with the
same fields holding each output's unit and its FMU name (``instance.variable``); and
``run``, the text of run.json. A field name is the FMU name made a valid MATLAB
identifier (:func:`matlab_name`: ``master_plant.q[1]`` -> ``master_plant_q_1``).

MAT 5 files are written whole, so this writer keeps the rows until ``close`` (also
after a failure or an interrupt); a run that is killed leaves no ``.mat``: use the
``csv`` or ``parquet`` format beside it where that matters.
"""
from __future__ import annotations

import re
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..files import replacing
from . import Column
from .memory import Table

#: MATLAB's longest identifier (namelengthmax).
_LONGEST = 63


def matlab_name(name: str, taken: set[str]) -> str:
    """A valid MATLAB identifier for ``name`` not in ``taken`` (which it is added to):
    every run of characters other than letters, digits and ``_`` becomes ``_``, a
    leading non-letter gets an ``x`` before it, and a clash a ``_2``, ``_3``... suffix."""
    base = re.sub(r"[^A-Za-z0-9_]+", "_", name).strip("_") or "x"
    if not base[0].isalpha():
        base = "x" + base
    base = base[:_LONGEST]
    candidate, n = base, 1
    while candidate in taken:
        n += 1
        suffix = f"_{n}"
        candidate = base[:_LONGEST - len(suffix)] + suffix
    taken.add(candidate)
    return candidate


#: The 116 bytes of descriptive text a MAT 5 file begins with (scipy writes the date).
HEADER = b"MATLAB 5.0 MAT-file, written by teleop-cosim".ljust(116, b" ")


class MatWriter:
    format = "mat"
    file_name = "timeseries.mat"
    summary = ("`time`, `ticks`, and structs `signals` (Real as double, Integer and Enumeration as int32, Boolean "
               "as logical), `units`, `names` with a MATLAB-valid field per output, `run` (run.json), "
               "`resolved` (resolved.json); written at the "
               "end of the run")

    def __init__(self, folder: Path) -> None:
        self.path = folder / self.file_name
        self._rows = Table()
        self._columns: Sequence[Column] | None = None

    def open(self, columns: Sequence[Column], metadata: Mapping[str, str]) -> None:
        self._columns, self._run = list(columns), metadata.get("run.json", "")
        self._resolved = metadata.get("resolved.json", "")
        self._rows.open(columns, metadata)

    def write(self, ticks: np.ndarray, values: np.ndarray) -> None:
        self._rows.write(ticks, values)

    def flush(self) -> None:
        """Nothing to do: the file is written whole at close."""

    def close(self, complete: bool) -> None:
        if self._columns is None:
            return
        ticks = self._rows.ticks()
        time, data = self._rows.table()
        taken: set[str] = set()
        fields = [matlab_name(c.name, taken) for c in self._columns]
        content = {
            "time": time.reshape(-1, 1), "ticks": ticks.reshape(-1, 1),
            "signals": {f: c.values(data[:, j]).reshape(-1, 1) for j, (f, c) in enumerate(zip(fields, self._columns))},
            "units": {f: c.unit for f, c in zip(fields, self._columns)},
            "names": {f: c.name for f, c in zip(fields, self._columns)},
            "run": self._run,
            "resolved": self._resolved,
        }
        if any(c.display_unit for c in self._columns):  # only then: the files of the others stay as they were
            content["display_units"] = {f: c.display_unit for f, c in zip(fields, self._columns)}
        from scipy.io import savemat  # here, not at import: every command loads the registry

        with replacing(self.path) as tmp:
            savemat(tmp, content, long_field_names=True, do_compression=False, oned_as="column")
            with open(tmp, "r+b") as f:  # scipy dates the header text: two runs would differ there
                f.write(HEADER)
        self._columns, self._rows = None, Table()


WRITER = MatWriter
