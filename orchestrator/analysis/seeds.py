"""Statistics over seeds: what a Monte Carlo study's variants say together.

Variants that differ only by their seed (a sweep's ``seeds`` factor, :mod:`..sweep`)
are one *condition*. Per condition and per comparison column, over its ``n`` seeds:
the mean, the sample standard deviation (``ddof = 1``) and a 95 % confidence interval
of the mean by Student's t, ``mean +- t(0.975, n - 1) sd / sqrt(n)`` (the seeds are
independent draws of the network; the interval assumes the column's mean is about
normal, which averages of per-run RMS values are for the n used here; it is not
given for ``n < 2``). A column a run lacks (``never``) is left out of that condition's
sample (``n`` counts what is left). A condition that no seed reaches ran once
(:mod:`..study`): ``deterministic`` is true, ``n`` is 1 and its one value stands for
every seed, with ``sd = 0`` and an interval of zero width.

*Paired differences.* The seeds are common random numbers: seed ``k`` gives every
condition the same streams. So two conditions that differ in one factor are compared
seed by seed: for each factor of the sweep (a dimension or a zip) and each of its
levels but the *reference* (the factor's ``reference``, else its first level), against
the condition that has the reference level instead and the same levels of every other
factor, the differences ``d_k = x_k - x_k(reference)`` over the seeds both have: their
mean, sd and 95 % Student-t interval, and the two-sided p value of the paired t test
(``scipy.stats.ttest_rel``; none when every ``d_k`` is equal, as for two
deterministic conditions, whose one difference is exact). Pairing removes what the
seeds share: an effect that the marginal intervals hide (they overlap) shows when the
paired interval excludes 0.

Written: ``statistics.csv`` and ``statistics.parquet`` (one row per condition and
column), ``statistics.md`` (mean and interval of the main columns per condition),
``paired.csv``, ``paired.parquet`` and ``paired.md`` (the differences), and
``seed_spread.png``, box plots of the main columns per condition.
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from math import sqrt
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np
from tabulate import tabulate

from ..files import replacing, write_atomically
from .figures import plt, save_png

#: The comparison columns the Markdown tables and the figure show (prefixes, in order).
MAIN = ("rms_e_", "rms_tau", "tv_tau")


@dataclass(frozen=True)
class Design:
    """What a study's sweep made of each variant: its ``levels`` (factor -> level name,
    every factor but the seeds), the ``seeds`` its run stands for (none for a variant
    of no seeds factor), and each dimension's and zip's ``references`` level."""

    levels: Mapping[str, Mapping[str, str]]
    seeds: Mapping[str, tuple[int, ...]]
    references: Mapping[str, str]


@dataclass(frozen=True)
class Condition:
    """Variants that differ only by seed: its label, its levels, seed -> variant."""

    label: str
    levels: Mapping[str, str]
    runs: dict[int, str]

    @property
    def deterministic(self) -> bool:
        """Whether one run stands for every seed (no seed reaches the condition)."""
        return len(set(self.runs.values())) == 1 < len(self.runs)


def conditions(design: Design, labels: Mapping[str, str]) -> list[Condition]:
    """The conditions of the variants that have seeds, in the study's order; a label
    is the variant's without its seed."""
    found: dict[tuple, Condition] = {}
    for name, seeds in design.seeds.items():
        if not seeds:
            continue
        levels = design.levels.get(name, {})
        key = tuple(sorted(levels.items()))
        if key not in found:
            label = ", ".join(p for p in labels[name].split(", ") if p != f"seed {seeds[0]}") or name
            found[key] = Condition(label, levels, {})
        found[key].runs.update({s: name for s in seeds})
    return list(found.values())


def summary(values: Sequence[float | None]) -> dict[str, float | int | None]:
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


def _columns(rows: Mapping[str, dict], names: Sequence[str]) -> list[str]:
    """The number columns of the rows ``names`` (a run's status is no statistic)."""
    return [k for k in dict.fromkeys(k for n in names for k in rows[n])
            if not any(isinstance(rows[n].get(k), str) for n in names)]


def table(rows: Mapping[str, dict], groups: Sequence[Condition]) -> list[dict]:
    """One record per condition and column: its :func:`summary` over the condition's
    runs (a deterministic condition: its one value, exact, for every seed)."""
    out = []
    for c in groups:
        present = list(dict.fromkeys(m for m in c.runs.values() if m in rows))
        if not present:
            continue
        for column in _columns(rows, present):
            values = [rows[m].get(column) for m in present]
            stats = summary(values)
            if c.deterministic and stats["n"] == 1:
                stats.update(sd=0.0, ci_low=stats["mean"], ci_high=stats["mean"])
            out.append({"condition": c.label, "column": column, "deterministic": c.deterministic,
                        "seeds": len(c.runs), **stats})
    return out


def paired(rows: Mapping[str, dict], groups: Sequence[Condition], references: Mapping[str, str]) -> list[dict]:
    """One record per factor, level other than the reference, other levels and column:
    the paired differences against the reference condition (see the module doc)."""
    from scipy import stats

    by_levels = {tuple(sorted(c.levels.items())): c for c in groups}
    out = []
    for factor, reference in references.items():
        for c in groups:
            level = c.levels.get(factor)
            if level is None or level == reference:
                continue
            ref = by_levels.get(tuple(sorted({**c.levels, factor: reference}.items())))
            if ref is None:
                continue
            seeds = [s for s in c.runs if s in ref.runs and c.runs[s] in rows and ref.runs[s] in rows]
            both_fixed = c.deterministic and ref.deterministic
            for column in _columns(rows, [c.runs[s] for s in seeds] + [ref.runs[s] for s in seeds]):
                pairs = [(rows[c.runs[s]].get(column), rows[ref.runs[s]].get(column)) for s in seeds]
                pairs = [(a, b) for a, b in pairs if a is not None and b is not None]
                if both_fixed:
                    pairs = pairs[:1]  # one exact difference
                d = summary([a - b for a, b in pairs])
                p = None
                if d["n"] >= 2 and d["sd"]:
                    a, b = np.array(pairs, dtype=float).T
                    p = float(stats.ttest_rel(a, b).pvalue)
                out.append({"factor": factor, "level": level, "reference": reference, "condition": c.label,
                            "reference_condition": ref.label, "column": column, "deterministic": both_fixed,
                            **{k: d[k] for k in ("n", "mean", "sd", "ci_low", "ci_high")}, "p": p})
    return out


def _main_columns(records: list[dict]) -> list[str]:
    columns = list(dict.fromkeys(r["column"] for r in records))
    return [next(c for c in columns if c.startswith(p)) for p in MAIN if any(c.startswith(p) for c in columns)]


def _write_records(out: Path, stem: str, records: list[dict]) -> None:
    """``stem.csv`` (exact numbers, empty where missing) and ``stem.parquet``."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    keys = list(records[0])
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(keys)
    for r in records:
        writer.writerow(["" if r[k] is None else (repr(r[k]) if isinstance(r[k], float) else r[k]) for k in keys])
    write_atomically(out / f"{stem}.csv", buf.getvalue())
    with replacing(out / f"{stem}.parquet") as tmp:
        pq.write_table(pa.Table.from_pylist(records), tmp)


def _cell(r: dict | None, p: bool = False) -> str:
    if r is None or r["mean"] is None:
        return "-"
    text = f"{r['mean']:.4g}" if r["ci_low"] is None else f"{r['mean']:.4g} [{r['ci_low']:.4g}, {r['ci_high']:.4g}]"
    if p and r.get("p") is not None:
        text += f" (p {r['p']:.2g})"
    return text


def write_statistics(out: Path, title: str, rows: Mapping[str, dict], design: Design,
                     labels: Mapping[str, str]) -> list[dict]:
    """Write the statistics files, the paired differences and the spread figure
    (nothing without conditions); returns the statistics' records."""
    groups = conditions(design, labels)
    records = table(rows, groups)
    if not records:
        return records
    _write_records(out, "statistics", records)
    main = _main_columns(records)
    by = {(r["condition"], r["column"]): r for r in records}
    body = [[c.label, "1 (deterministic)" if c.deterministic else by[(c.label, main[0])]["n"]]
            + [_cell(by.get((c.label, k))) for k in main] for c in groups if (c.label, main[0]) in by]
    md = tabulate(body, headers=["condition", "runs"] + [f"{k}: mean [95 % CI]" for k in main], tablefmt="github",
                  disable_numparse=True)
    write_atomically(out / "statistics.md", f"# {title}: statistics over seeds\n\n{md}\n\n"
                                            "Mean and 95 % confidence interval of the mean (Student t) over the "
                                            "seeds of each condition; a deterministic condition (no seed reaches "
                                            "it) ran once and its value is exact. Every column is in "
                                            "statistics.csv; the paired differences between conditions are in "
                                            "paired.md.\n")
    differences = paired(rows, groups, design.references)
    if differences:
        _write_records(out, "paired", differences)
        pairs = list(dict.fromkeys((r["factor"], r["condition"], r["reference_condition"]) for r in differences))
        at = {(r["factor"], r["condition"], r["reference_condition"], r["column"]): r for r in differences}
        body = [[f, c, ref, next(r["n"] for r in differences if (r["factor"], r["condition"]) == (f, c))]
                + [_cell(at.get((f, c, ref, k)), p=True) for k in main] for f, c, ref in pairs]
        md = tabulate(body, headers=["factor", "condition", "against", "pairs"]
                      + [f"{k}: mean difference [95 % CI] (p)" for k in main], tablefmt="github",
                      disable_numparse=True)
        write_atomically(out / "paired.md", f"# {title}: paired differences over seeds\n\n{md}\n\n"
                                            "Per seed, the condition's value minus the reference condition's "
                                            "(the same seed, the same levels of every other factor); mean and 95 % "
                                            "Student-t interval of those differences and the p value of the paired "
                                            "t test (scipy.stats.ttest_rel). Every column is in paired.csv.\n")
    _spread_figure(out / "seed_spread.png", rows, groups, main)
    return records


def _spread_figure(path: Path, rows: Mapping[str, dict], groups: Sequence[Condition], main: list[str]) -> None:
    names = [c.label for c in groups]
    members = {c.label: list(dict.fromkeys(c.runs.values())) for c in groups}
    fig, axes = plt.subplots(len(main), 1, figsize=(max(7.5, 0.45 * len(names) + 2), 2.6 * len(main)), squeeze=False)
    for ax, column in zip(axes[:, 0], main):
        data = [[rows[m][column] for m in members[c] if m in rows and rows[m].get(column) is not None] for c in names]
        ax.boxplot(data, showmeans=True)
        ax.set_ylabel(column, fontsize=8)
        ax.set_yscale("log")
        ax.grid(alpha=0.3)
        ax.set_xticks(range(1, len(names) + 1), [])
    axes[-1, 0].set_xticks(range(1, len(names) + 1), names, rotation=60, ha="right", fontsize=7)
    axes[0, 0].set_title("spread over seeds, per condition (box: quartiles, whiskers: 1.5 IQR, triangle: mean)")
    fig.tight_layout()
    save_png(fig, path)
