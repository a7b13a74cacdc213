"""Statistics over seeds: what a Monte Carlo study's variants say together.

Variants that differ only by their seed (a sweep's ``seeds`` factor, :mod:`..sweep`)
are one *condition*. Per condition and per comparison column, over its ``n`` seeds:
the mean, the sample standard deviation (``ddof = 1``) and a 95 % confidence interval
of the mean by Student's t, ``mean +- t(0.975, n - 1) sd / sqrt(n)`` (the seeds are
independent draws of the network; the interval assumes the column's mean is about
normal, which averages of per-run RMS values are for the n used here; it is not
given for ``n < 2``). A column a run lacks (``never``) is left out of that condition's
sample (``n`` counts what is left).

Written: ``statistics.csv`` and ``statistics.parquet`` (one row per condition and
column), ``statistics.md`` (mean and interval of the main columns per condition), and
``seed_spread.png``, box plots of the main columns per condition.
"""
from __future__ import annotations

import csv
import io
from math import sqrt
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from tabulate import tabulate

from ..files import write_atomically
from ..sweep import SEED
from .figures import plt, save_png

#: The comparison columns the Markdown table and the figure show (prefixes, in order).
MAIN = ("rms_e_", "rms_tau", "tv_tau")


def conditions(swept: Mapping[str, dict], labels: Mapping[str, str]) -> dict[str, list[str]]:
    """Condition label -> the variants in it, for the variants a seeds factor made (in
    the study's order); the label is the variant's without its seed."""
    groups: dict[tuple, list[str]] = {}
    names: dict[tuple, str] = {}
    for name, values in swept.items():
        if SEED not in values:
            continue
        key = tuple(sorted((k, repr(v)) for k, v in values.items() if k != SEED))
        groups.setdefault(key, []).append(name)
        names.setdefault(key, ", ".join(part for part in labels[name].split(", ")
                                        if part != f"seed {values[SEED]}"))
    return {names[key]: members for key, members in groups.items()}


def summary(values: Sequence[float]) -> dict[str, float | int | None]:
    """``n``, ``mean``, ``sd`` and the 95 % interval ``ci_low``, ``ci_high`` of ``values``."""
    from scipy import stats

    x = np.array([v for v in values if v is not None], dtype=float)
    n = len(x)
    if n == 0:
        return {"n": 0, "mean": None, "sd": None, "ci_low": None, "ci_high": None}
    mean = float(x.mean())
    if n < 2:
        return {"n": 1, "mean": mean, "sd": None, "ci_low": None, "ci_high": None}
    sd = float(x.std(ddof=1))
    half = float(stats.t.ppf(0.975, n - 1)) * sd / sqrt(n)
    return {"n": n, "mean": mean, "sd": sd, "ci_low": mean - half, "ci_high": mean + half}


def table(rows: Mapping[str, dict], groups: Mapping[str, list[str]]) -> list[dict]:
    """One record per condition and column: its :func:`summary` over the condition's runs."""
    out = []
    for condition, members in groups.items():
        present = [m for m in members if m in rows]
        if not present:
            continue
        for column in rows[present[0]]:
            out.append({"condition": condition, "column": column,
                        **summary([rows[m].get(column) for m in present])})
    return out


def _main_columns(records: list[dict]) -> list[str]:
    columns = list(dict.fromkeys(r["column"] for r in records))
    return [next(c for c in columns if c.startswith(p)) for p in MAIN if any(c.startswith(p) for c in columns)]


def write_statistics(out: Path, title: str, rows: Mapping[str, dict], groups: Mapping[str, list[str]]) -> list[dict]:
    """Write the statistics files and the spread figure (nothing without conditions);
    returns the records."""
    records = table(rows, groups)
    if not records:
        return records
    import pyarrow as pa
    import pyarrow.parquet as pq

    keys = list(records[0])
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(keys)
    for r in records:
        writer.writerow(["" if r[k] is None else (repr(r[k]) if isinstance(r[k], float) else r[k]) for k in keys])
    write_atomically(out / "statistics.csv", buf.getvalue())
    from ..files import replacing
    with replacing(out / "statistics.parquet") as tmp:
        pq.write_table(pa.Table.from_pylist(records), tmp)
    main = _main_columns(records)
    by = {(r["condition"], r["column"]): r for r in records}

    def cell(r: dict) -> str:
        if r["mean"] is None:
            return "-"
        if r["ci_low"] is None:
            return f"{r['mean']:.4g}"
        return f"{r['mean']:.4g} [{r['ci_low']:.4g}, {r['ci_high']:.4g}]"

    body = [[c, by[(c, main[0])]["n"]] + [cell(by[(c, k)]) for k in main] for c in groups if (c, main[0]) in by]
    md = tabulate(body, headers=["condition", "seeds"] + [f"{k}: mean [95 % CI]" for k in main], tablefmt="github",
                  disable_numparse=True)
    write_atomically(out / "statistics.md", f"# {title}: statistics over seeds\n\n{md}\n\n"
                                            "Mean and 95 % confidence interval of the mean (Student t) over the "
                                            "seeds of each condition; every column is in statistics.csv.\n")
    _spread_figure(out / "seed_spread.png", rows, groups, main)
    return records


def _spread_figure(path: Path, rows: Mapping[str, dict], groups: Mapping[str, list[str]], main: list[str]) -> None:
    names = list(groups)
    fig, axes = plt.subplots(len(main), 1, figsize=(max(7.5, 0.45 * len(names) + 2), 2.6 * len(main)), squeeze=False)
    for ax, column in zip(axes[:, 0], main):
        data = [[rows[m][column] for m in groups[c] if m in rows and rows[m].get(column) is not None] for c in names]
        ax.boxplot(data, showmeans=True)
        ax.set_ylabel(column, fontsize=8)
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.set_xticks(range(1, len(names) + 1), [])
    axes[-1, 0].set_xticks(range(1, len(names) + 1), names, rotation=60, ha="right", fontsize=7)
    axes[0, 0].set_title("spread over seeds, per condition (box: quartiles, whiskers: 1.5 IQR, triangle: mean)")
    fig.tight_layout()
    save_png(fig, path)
