"""Convergence of every comparison column as a setting is refined (a study's
``convergence`` entry: the communication step, a sample period).

Per column, over the variants ordered from the coarsest setting ``h`` to the finest
``h_f`` (each column's value ``x(h)``):

* the relative difference from the finest value, ``|x(h) - x(h_f)| / |x(h_f)|``;
* *converged* at ``h`` when that difference is within the tolerance (default 5 %) at
  ``h`` and at every finer setting, the next-to-finest included: a column still
  moving at the last refinement has converged nowhere, not even at ``h_f``;
* the observed order of convergence at each interior setting ``h2`` (Richardson,
  from ``h1 > h2 > h3``): the ``p`` with ``(x1 - x2) / (x2 - x3) = (h1^p - h2^p) /
  (h2^p - h3^p)``, the order of an error ``C h^p``; none where the differences change
  sign (no monotone convergence to read an order from) or no ``p`` in [-8, 8] fits. A
  negative order is a difference that grows as ``h`` shrinks;
* the fitted power ``k`` of ``x = C h^k`` over the three finest settings (least
  squares on ``log |x|``): how a column that does not converge scales with ``h``,
  such as the torque's total variation of a law whose near-sign term switches at
  every sample (``k < 0``: it grows as the step shrinks).

A missing value (a time never reached) leaves its column without a verdict where it
is needed. Written: ``convergence.csv`` and ``.parquet`` (one row per column: the
values, differences, flags and orders per setting) and ``convergence.md``.
"""
from __future__ import annotations

import csv
import io
from math import log
from pathlib import Path
from typing import Mapping

import numpy as np
from tabulate import tabulate

from ..files import replacing, write_atomically

#: Default relative tolerance of "converged".
TOLERANCE = 0.05
#: Orders searched for (Richardson).
ORDERS = (-8.0, 8.0)


def observed_order(h: tuple[float, float, float], x: tuple[float, float, float]) -> float | None:
    """The order ``p`` of convergence from three settings ``h1 > h2 > h3`` and their
    values (see the module doc), or ``None``."""
    from scipy.optimize import brentq

    d1, d2 = x[0] - x[1], x[1] - x[2]
    if d1 == 0.0 or d2 == 0.0 or (d1 > 0) != (d2 > 0):
        return None
    target = log(d1 / d2)
    a, b = log(h[0] / h[1]), log(h[1] / h[2])

    def ratio(p: float) -> float:
        if abs(p) < 1e-9:  # the limit p -> 0: log(h1/h2) / log(h2/h3)
            return log(a / b) - target
        return log((h[0] ** p - h[1] ** p) / (h[1] ** p - h[2] ** p)) - target

    lo, hi = ORDERS
    if ratio(lo) * ratio(hi) > 0:
        return None
    return float(brentq(ratio, lo, hi, xtol=1e-10))


def fitted_power(h: list[float], x: list[float]) -> float | None:
    """The ``k`` of ``|x| = C h^k`` fitted over ``h``, ``x`` (least squares in logs), or
    ``None`` when a value is missing or zero."""
    if any(v is None or v == 0.0 for v in x):
        return None
    k, _ = np.polyfit(np.log(h), np.log(np.abs(np.array(x, dtype=float))), 1)
    return float(k)


def column_convergence(h: list[float], x: list[float | None], tolerance: float) -> dict:
    """The convergence record of one column: ``h`` from the coarsest to the finest, its
    values ``x`` (see the module doc)."""
    finest = x[-1]
    rel = [None if v is None or finest is None or finest == 0.0 else abs(v - finest) / abs(finest) for v in x]
    within = [r is not None and r <= tolerance for r in rel[:-1]]
    converged = []
    for i in range(len(x)):
        finer = within[i:] if i < len(x) - 1 else []
        converged.append(bool(within) and within[-1] and all(finer))
    orders = [None] + [None if None in x[i - 1:i + 2] else observed_order(tuple(h[i - 1:i + 2]), tuple(x[i - 1:i + 2]))
                       for i in range(1, len(x) - 1)] + [None]
    coarsest = next((h[i] for i in range(len(x)) if converged[i]), None)
    return {"relative_difference": rel, "converged": converged, "order": orders,
            "converged_from": coarsest, "power": fitted_power(h[-3:], x[-3:]) if len(x) >= 3 else None}


def convergence_table(rows: Mapping[str, dict], settings: Mapping[str, float],
                      tolerance: float = TOLERANCE) -> dict:
    """The convergence of every column of the comparison ``rows`` (variant -> row)
    against each variant's setting; ``{"names", "settings", "tolerance", "columns":
    {column: record with its "values"}}`` from the coarsest setting to the finest."""
    names = sorted(rows, key=lambda n: -settings[n])
    h = [settings[n] for n in names]
    columns = [k for k in dict.fromkeys(k for n in names for k in rows[n])
               if not any(isinstance(rows[n].get(k), str) for n in names)]  # a run's status converges to nothing
    out = {}
    for column in columns:
        x = [rows[n].get(column) for n in names]
        out[column] = {"values": x, **column_convergence(h, x, tolerance)}
    return {"names": names, "settings": h, "tolerance": tolerance, "columns": out}


def _number(v) -> str:
    return "-" if v is None else f"{v:.4g}"


def write_convergence(out: Path, title: str, table: dict) -> None:
    """``convergence.csv``, ``convergence.parquet`` and ``convergence.md`` of a
    :func:`convergence_table`."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from .comparison import heading

    names, h, tol = table["names"], table["settings"], table["tolerance"]
    records = []
    for column, c in table["columns"].items():
        record = {"column": column, "heading": heading(column), "converged_from": c["converged_from"],
                  "power": c["power"]}
        for i, name in enumerate(names):
            record.update({f"{name}.value": c["values"][i], f"{name}.relative_difference": c["relative_difference"][i],
                           f"{name}.converged": c["converged"][i], f"{name}.order": c["order"][i]})
        records.append(record)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(list(records[0]))
    for r in records:
        writer.writerow(["" if v is None else (repr(v) if isinstance(v, float) else v) for v in r.values()])
    write_atomically(out / "convergence.csv", buf.getvalue())
    with replacing(out / "convergence.parquet") as tmp:
        pq.write_table(pa.Table.from_pylist(records), tmp)

    def cell(c: dict, i: int) -> str:
        v, r = c["values"][i], c["relative_difference"][i]
        if v is None:
            return "-"
        text = f"{v:.4g}" if i == len(names) - 1 or r is None else f"{v:.4g} ({100 * r:.3g} %)"
        order = c["order"][i]
        return text + ("" if order is None else f", p {order:.2f}") + (" ✓" if c["converged"][i] else "")

    body = [[heading(column)] + [cell(c, i) for i in range(len(names))]
            + [_number(c["converged_from"]), _number(c["power"])] for column, c in table["columns"].items()]
    md = tabulate(body, headers=["column"] + [f"{n} ({s:g})" for n, s in zip(names, h)]
                  + ["converged from", "power of h (3 finest)"], tablefmt="github", disable_numparse=True)
    write_atomically(out / "convergence.md", f"# {title}: convergence\n\n{md}\n\n"
                     f"Each cell: the value, its relative difference from the finest setting's, the observed order "
                     f"p of convergence there (Richardson, from it and its two neighbours) and a check mark where "
                     f"the column has converged (within {100 * tol:g} % of the finest value there and at every finer "
                     f"setting, the next-to-finest included). 'converged from': the coarsest setting where it has; "
                     f"'power of h': the k of x = C h^k fitted over the three finest settings. See "
                     f"orchestrator/analysis/convergence.py.\n")
