"""``parquet``: ``timeseries.parquet``, with units and provenance, by ``pyarrow``.

Columns: ``ticks`` (int64, 1 ns ticks: the master's exact time), ``time`` (float64,
s), then one float64 column per recorded output named ``instance.variable``, whose
field metadata holds the FMU variable's ``unit``, ``description`` and
``causality``; the file metadata holds ``run.json`` and ``resolved.json``.

A Parquet file is readable only once its footer is written, so while the run goes
every flushed block is a complete Parquet file of its own in
``timeseries.parquet.parts/`` (a dataset ``pyarrow.parquet.read_table`` and
``pandas.read_parquet`` read as one table): a run that is killed leaves every row up
to its last flush there. On close (also after a failure or an interrupt) the parts
become ``timeseries.parquet`` in row groups of :data:`ROW_GROUP` rows (not one per
part: the parts end where the wall clock said to flush, and the same run must give
the same bytes), and the folder is removed.
"""
from __future__ import annotations

import shutil
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from teleopmodels.timebase import to_seconds

from ..files import replacing
from . import Column


#: Rows per row group of the finished file.
ROW_GROUP = 65536


class ParquetWriter:
    format = "parquet"
    file_name = "timeseries.parquet"
    summary = ("`ticks` (int64 ns) and `time` (s), then every output (Real as float64, Integer and Enumeration as "
               "int32, Boolean as bool) with its unit, description and causality in the field metadata, run.json and "
               "resolved.json in the file metadata")

    def __init__(self, folder: Path) -> None:
        self.path = folder / self.file_name
        self.parts = folder / f"{self.file_name}.parts"
        self._schema = None
        self._count = 0

    def open(self, columns: Sequence[Column], metadata: Mapping[str, str]) -> None:
        import pyarrow as pa  # here, not at import: every command loads the registry

        fields = [pa.field("ticks", pa.int64(), nullable=False, metadata={"unit": "ns", "description": "simulation time in 1 ns ticks"}),
                  pa.field("time", pa.float64(), nullable=False, metadata={"unit": "s", "description": "simulation time"})]
        fields += [pa.field(c.name, pa.from_numpy_dtype(c.dtype), nullable=False,
                            metadata={"unit": c.unit, "description": c.description, "causality": c.causality,
                                      "type": c.type, **({"display_unit": c.display_unit} if c.display_unit else {})})
                   for c in columns]
        self._columns = list(columns)
        self._schema = pa.schema(fields, metadata=dict(metadata))
        if self.parts.is_symlink() or self.parts.is_file():
            self.parts.unlink()
        shutil.rmtree(self.parts, ignore_errors=True)  # the parts of an earlier run that was killed
        self.parts.mkdir(parents=True)

    def write(self, ticks: np.ndarray, values: np.ndarray) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        arrays = [pa.array(ticks, pa.int64()), pa.array(to_seconds(ticks), pa.float64())]
        types = self._schema.types[2:]
        arrays += [pa.array(c.values(values[:, j]), types[j]) for j, c in enumerate(self._columns)]
        part = self.parts / f"part-{self._count:06d}.parquet"
        with replacing(part) as tmp:
            pq.write_table(pa.Table.from_arrays(arrays, schema=self._schema), tmp)
        self._count += 1

    def flush(self) -> None:
        """Nothing to do: every block is a closed file."""

    def close(self, complete: bool) -> None:
        if self._schema is None:
            return
        import pyarrow.parquet as pq

        import pyarrow as pa

        with replacing(self.path) as tmp, pq.ParquetWriter(tmp, self._schema) as out:
            rest = self._schema.empty_table()
            for k in range(self._count):
                rest = pa.concat_tables([rest, pq.read_table(self.parts / f"part-{k:06d}.parquet", schema=self._schema)])
                while rest.num_rows >= ROW_GROUP:
                    out.write_table(rest.slice(0, ROW_GROUP))
                    rest = rest.slice(ROW_GROUP)
            if rest.num_rows or not self._count:
                out.write_table(rest)
        shutil.rmtree(self.parts)
        self._schema = None


WRITER = ParquetWriter
