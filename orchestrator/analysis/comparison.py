"""What a comparison study writes: the table (``comparison.md``, ``comparison.csv``)
and the figures that overlay the variants (the paper's figures 10-13).

One row per variant, from that run's metrics (:mod:`.metrics`), over both sides and
both joints together:

* RMS error over the run, over each analysis window and over each force window: the
  RMS of the four error signals together, ``sqrt(mean over side and joint of RMS^2)``
  (rad);
* peak ``|e|`` in each force window: the largest over the four (rad);
* time at which every ``|e|`` has first been below the threshold (start-up
  convergence), and time after which every ``|e|`` stays below it: the latest of
  the four (s; empty if one never does);
* the time after which every ``|e|`` stays below the threshold until the first force
  window: the latest of the four (s);
* RMS joint velocity and peak-to-peak joint position in the last quiet window
  (absolute motion, which ``e`` does not show): ``sqrt(mean of RMS dq^2)`` and the
  largest range of the four (rad/s, rad);
* RMS torque: ``sqrt(mean of RMS tau^2)`` over the four torques (N m);
* peak torque: the largest ``|tau|`` of the four (N m);
* torque total variation: the sum over the four torques (N m);
* the final ``omega_hat`` and ``||W_hat||`` and their late slopes, per side (N m, 1;
  N m/s, 1/s; missing for a controller without them);
* energy (:mod:`.energy`): the least and the final value of the communication block's
  passivity observer ``E_obs`` and the operator's energy into the master (J);
* the operator (:mod:`.contact`): per analysis window, its mean push ``|F_h|`` and the
  master tip's mean distance from its start (N, m);
* contact (:mod:`.contact`, when the environment's wall is on): first contact, the time
  from it to a stable contact, bounces, contact losses, peak contact force and
  penetration; per analysis window, the mean operator push and contact force along the
  normal, their ratio, the RMS of their difference and how deep the master's tip is
  past the wall's plane.

A run whose analysis is declared (:mod:`.declarations`, not the teleoperation preset)
gets, per declaration, the same statistics over its elements under keys
``"<name>: <metric>"`` (``master: rms_error 0-30``, ``communication: E_obs_min``), and a
run without an analysis section none; both get the run's ``status``, its
communication points (``steps``) and the simulated time it reached (``time_reached``),
from ``run.json`` (its wall time is left out: the table is the same bytes every time).

A value a run does not have (a time never reached, a contact column of a run without
a wall, an estimate of a controller without it, a window without samples) is missing:
empty in ``comparison.csv``, ``null`` in ``comparison.parquet``, a dash in the tables
(``never`` for a time never reached), never 0. Rows need not have the same columns:
the table's columns are all of theirs, in the order they first appear.
"""
from __future__ import annotations

import csv
import io
import json
from math import isfinite, sqrt
from pathlib import Path
from typing import Sequence

import numpy as np
from tabulate import tabulate

from . import seeds
from .convergence import TOLERANCE, convergence_table, write_convergence
from .figures import plt, save_png
from ..files import write_atomically


def _joints(metrics: dict) -> list[dict]:
    return [joint for side in metrics["sides"].values() for joint in side["joints"].values()]


def _rms(values) -> float:
    return sqrt(sum(v * v for v in values) / len(values))


def _latest(times) -> float | None:
    """The latest of times, None if one is never reached."""
    return None if None in times else max(times)


def declared_row(metrics: dict) -> dict[str, float | None]:
    """The row of a run whose analysis is declared (see the module doc)."""
    out: dict[str, float | None] = {}
    for name, elements in metrics["tracking"].items():
        els = list(elements.values())
        for w in els[0]["rms_error"]:
            out[f"{name}: rms_error {w}"] = _rms([e["rms_error"][w] for e in els])
        for w in els[0]["peak_error"]:
            out[f"{name}: peak_error {w}"] = max(e["peak_error"][w] for e in els)
        for key in ("reaching_time", "settling_time", "settling_time_before_events"):
            out[f"{name}: {key}"] = _latest([e[key] for e in els])
        if metrics["quiet_windows"]:
            w = "{:g}-{:g}".format(*metrics["quiet_windows"][-1])
            if "rms_rate" in els[0]["quiet"][w]:
                out[f"{name}: rms_rate {w}"] = _rms([e["quiet"][w]["rms_rate"] for e in els])
            out[f"{name}: peak_to_peak {w}"] = max(e["quiet"][w]["peak_to_peak"] for e in els)
    for name, elements in metrics["efforts"].items():
        els = list(elements.values())
        out[f"{name}: rms"] = _rms([e["rms"] for e in els])
        out[f"{name}: peak"] = max(e["peak"] for e in els)
        out[f"{name}: total_variation"] = sum(e["total_variation"] for e in els)
    for name, state in metrics["states"].items():
        out[f"{name}: final"], out[f"{name}: late_slope"] = state["final"], state["late_slope"]
    for name, port in metrics["ports"].items():
        out[f"{name}: work"] = port["work"]
        for w, m in port.get("windows", {}).items():
            out[f"{name}: mean_effort {w}"], out[f"{name}: mean_travel {w}"] = m["mean_effort"], m["mean_travel"]
    for name, block in metrics["blocks"].items():
        out[f"{name}: E_obs_min"], out[f"{name}: E_obs_final"] = block["min"], block["final"]
    for name, contact in metrics["contacts"].items():
        for key in ("first_contact", "time_to_stable_contact", "bounces", "contact_losses", "peak_contact_force",
                    "peak_penetration"):
            out[f"{name}: {key}"] = contact[key]
        for w, m in contact["windows"].items():
            out.update({f"{name}: {key} {w}": value for key, value in m.items()})
    return {k: None if isinstance(v, float) and not isfinite(v) else v for k, v in out.items()}


def row(metrics: dict | None) -> dict[str, float | None]:
    """The table's row of one run: column key -> value (see the module doc)."""
    if metrics is None:
        return {}
    if "sides" not in metrics:
        return declared_row(metrics)
    joints = _joints(metrics)
    t0, t1 = metrics["time_span"]
    windows = [f"{a:g}-{b:g}" for a, b in metrics["force_windows"]]

    rms = _rms
    out: dict[str, float | None] = {}
    analysed = list(dict.fromkeys([f"{t0:g}-{t1:g}", *joints[0]["rms_error"], *windows]))
    for w in analysed:
        out[f"rms_e_{w}"] = rms([j["rms_error"][w] for j in joints])
    for w in windows:
        out[f"peak_e_{w}"] = max(j["peak_error_in_force_window"][w] for j in joints)
    threshold = f"{metrics['settle_threshold']:g}"
    for key, column in (("reaching_time", "reaching_"), ("settling_time", "settling_"),
                        ("settling_time_before_force", "presettle_")):
        times = [j[key] for j in joints]
        out[f"{column}{threshold}"] = None if None in times else max(times)
    if metrics["quiet_windows"]:
        w = "{:g}-{:g}".format(*metrics["quiet_windows"][-1])
        out[f"rms_dq_{w}"] = rms([j["quiet"][w]["rms_dq"] for j in joints])
        out[f"p2p_q_{w}"] = max(j["quiet"][w]["peak_to_peak_q"] for j in joints)
    out["rms_tau"] = rms([j["rms_torque"] for j in joints])
    out["peak_tau"] = max(j["peak_torque"] for j in joints)
    out["tv_tau"] = sum(j["torque_total_variation"] for j in joints)
    for side_name, side in metrics["sides"].items():
        for name, final, key in (("omega", "final_omega_hat", "omega_hat"), ("w", "final_W_norm", "W_norm")):
            out[f"{name}_final_{side_name}"] = side[final]
            out[f"{name}_slope_{side_name}"] = side["late_slope"][key]
    energy = metrics.get("energy")
    if energy:
        out["obs_min"] = energy["block"]["min"]
        out["obs_final"] = energy["block"]["final"]
        out["energy_operator"] = energy["operator"]
    for w, m in metrics.get("operator", {}).get("windows", {}).items():
        out[f"push_{w}"] = m["mean_push"]
        out[f"travel_{w}"] = m["mean_master_travel"]
    contact = metrics.get("contact")
    if contact:
        for key, column in (("first_contact", "first_contact"), ("time_to_stable_contact", "stable_after"),
                            ("bounces", "bounces"), ("contact_losses", "losses"),
                            ("peak_contact_force", "peak_fe"), ("peak_penetration", "peak_pen")):
            out[column] = contact[key]
        for w, m in contact["windows"].items():
            out[f"fh_{w}"] = m["mean_operator_force"]
            out[f"fe_{w}"] = m["mean_contact_force"]
            out[f"ratio_{w}"] = m["force_ratio"]
            out[f"ftrack_{w}"] = m["rms_force_tracking_error"]
            out[f"depth_{w}"] = m["mean_master_depth"]
    return {k: None if isinstance(v, float) and not isfinite(v) else v for k, v in out.items()}


#: Row key prefix -> (heading, short heading for the terminal, unit); {} is the window
#: or the threshold that follows the prefix in the key.
_HEADINGS = {
    "rms_e_": ("RMS e {} s", "RMS e {}", "rad"),
    "peak_e_": ("peak abs(e) {} s", "peak |e| {}", "rad"),
    "reaching_": ("abs(e) first < {} rad", "first |e|<{}", "s"),
    "settling_": ("abs(e) stays < {} rad after", "stays |e|<{}", "s"),
    "presettle_": ("abs(e) stays < {} rad until the first force after", "|e|<{} pre-force", "s"),
    "rms_dq_": ("RMS dq {} s", "RMS dq {}", "rad/s"),
    "p2p_q_": ("peak-to-peak q {} s", "p-p q {}", "rad"),
    "omega_final_": ("final omega_hat, {}", "omega_hat {}", "N m"),
    "omega_slope_": ("omega_hat late slope, {}", "omega' late {}", "N m/s"),
    "w_final_": ("final norm W_hat, {}", "|W_hat| {}", "1"),
    "w_slope_": ("norm W_hat late slope, {}", "|W|' late {}", "1/s"),
    "rms_tau": ("RMS tau{}", "RMS tau{}", "N m"),
    "peak_tau": ("peak abs(tau){}", "peak |tau|{}", "N m"),
    "tv_tau": ("TV tau{}", "TV tau{}", "N m"),
    "obs_min": ("least E_obs{}", "min E_obs{}", "J"),
    "obs_final": ("final E_obs{}", "E_obs end{}", "J"),
    "energy_operator": ("operator's energy in{}", "E operator{}", "J"),
    "push_": ("operator's mean push {} s", "push {}", "N"),
    "travel_": ("master's mean travel {} s", "travel {}", "m"),
    "first_contact": ("first contact{}", "contact at{}", "s"),
    "stable_after": ("stable contact after{}", "stable after{}", "s"),
    "bounces": ("bounces{}", "bounces{}", "1"),
    "losses": ("contact losses{}", "losses{}", "1"),
    "peak_fe": ("peak contact force{}", "peak f_e{}", "N"),
    "peak_pen": ("peak penetration{}", "peak pen.{}", "m"),
    "fh_": ("mean operator push {} s", "f_h {}", "N"),
    "fe_": ("mean contact force {} s", "f_e {}", "N"),
    "ratio_": ("f_e / f_h {} s", "f_e/f_h {}", "1"),
    "ftrack_": ("RMS f_h - f_e {} s", "RMS f_h-f_e {}", "N"),
    "depth_": ("master's mean depth past the wall {} s", "master depth {}", "m"),
    "status": ("status{}", "status{}", "-"),
    "steps": ("communication points{}", "points{}", "1"),
    "time_reached": ("simulated time reached{}", "reached{}", "s"),
}


def heading(key: str, short: bool = False) -> str:
    """Column heading of a row key; ``short`` leaves the unit to the table's caption. A
    declared analysis's key is its own heading (its units are the signals')."""
    if ": " in key:
        return key
    for prefix, (long_form, short_form, unit) in _HEADINGS.items():
        if key.startswith(prefix):
            arg = key[len(prefix):]
            return short_form.format(arg) if short else f"{long_form.format(arg)} ({unit})"
    raise KeyError(key)


#: Row key prefixes of times, whose missing value is a time never reached (and the
#: ends of a declared analysis's keys of times).
_TIMES = ("reaching_", "settling_", "presettle_", "first_contact", "stable_after")
_DECLARED_TIMES = ("_time", "_events", "first_contact", "time_to_stable_contact")


def _cells(values: dict, keys: Sequence[str]) -> list[str]:
    """A row's values for display: 4 significant digits; a missing value is ``never``
    for a time never reached and ``-`` otherwise."""
    def cell(k: str) -> str:
        v = values.get(k)
        if v is None:
            time = k.endswith(_DECLARED_TIMES) if ": " in k else k.startswith(_TIMES)
            return "never" if k in values and time else "-"
        return v if isinstance(v, str) else f"{v:.4g}"
    return [cell(k) for k in keys]


def columns(rows: Sequence[tuple[str, dict]]) -> list[str]:
    """Every column any row has, in the order they first appear."""
    return list(dict.fromkeys(k for _, values in rows for k in values))


def terminal_table(rows: Sequence[tuple[str, dict]], title: str):
    """The comparison as a rich table, for the terminal."""
    from rich.table import Table

    keys = columns(rows)
    table = Table(title=title, caption="e, q in rad, dq in rad/s, times in s, tau in N m; see comparison.md")
    table.add_column("controller", overflow="fold")
    for k in keys:
        table.add_column(heading(k, short=True), justify="right", overflow="fold")
    for label, values in rows:
        table.add_row(label, *_cells(values, keys))
    return table


def write_table(out: Path, rows: Sequence[tuple[str, dict]], title: str) -> None:
    """``comparison.csv`` (exact numbers, empty where missing) and ``comparison.md``."""
    keys = columns(rows)
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(["controller"] + keys)
    for label, values in rows:
        writer.writerow([label] + ["" if values.get(k) is None else values[k] if isinstance(values[k], str)
                                   else repr(values[k]) for k in keys])
    write_atomically(out / "comparison.csv", buf.getvalue())
    body = [[label] + _cells(values, keys) for label, values in rows]
    table = tabulate(body, headers=["controller"] + [heading(k) for k in keys], tablefmt="github",
                     disable_numparse=True)
    write_atomically(out / "comparison.md", f"# {title}\n\n{table}\n\nSee the README for how each column is computed.\n")


_SIGNALS = {"e": ("synchronization error", "rad"), "tau": ("control torque", "N m")}


def write_energy_figure(path: Path, spec: dict, labels: dict[str, str], folders: dict[str, Path]) -> None:
    """The communication block's passivity observer ``E_obs`` of each variant in
    ``spec``, read from its ``energy.csv`` (the least value in each bucket; of a
    declared analysis, its first block's)."""
    fig, ax = plt.subplots(figsize=(7.5, 4.0))
    for name in spec["variants"]:
        data = np.genfromtxt(folders[name] / "energy.csv", delimiter=",", names=True)
        least = next(c for c in data.dtype.names if c.startswith("E_obs") and c.endswith("_min"))
        ax.plot(data["time"], data[least], label=labels[name], lw=0.9)
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("$E_{obs}$ (J)")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(spec.get("title", "Passivity observer of the communication block (negative: active)"))
    fig.tight_layout()
    save_png(fig, path)


def write_figure(path: Path, spec: dict, labels: dict[str, str], series: dict[str, dict[str, np.ndarray]]) -> None:
    """One overlay figure: the side's error (or torque) of each variant in ``spec``,
    one panel per joint (as many as the side has)."""
    signal = spec.get("signal", "e")
    what, unit = _SIGNALS[signal]
    first = series[spec["variants"][0]]
    joints = [j for j in range(1, len(first) + 1) if f"{spec['side']}.{signal}[{j}]" in first]
    fig, axes = plt.subplots(len(joints), 1, figsize=(7.5, 2.8 * len(joints)), sharex=True, squeeze=False)
    axes = axes[:, 0]
    for j, ax in zip(joints, axes):
        for name in spec["variants"]:
            s = series[name]
            ax.plot(s["time"], s[f"{spec['side']}.{signal}[{j}]"], label=labels[name], lw=0.9)
        ax.set_ylabel(f"joint {j} ({unit})")
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(spec.get("title", f"{what}, {spec['side']} side"))
    fig.tight_layout()
    save_png(fig, path)


def write_metric_figure(path: Path, spec: dict, xs: dict[str, float], rows: dict[str, dict]) -> None:
    """Every column of the comparison table against the variants' setting ``xs``, one
    panel a column (a column a variant lacks, or whose value is ``never``, is a gap)."""
    names = sorted(rows, key=lambda n: xs[n])
    keys = [k for k in columns([(n, rows[n]) for n in names]) if not any(isinstance(rows[n].get(k), str) for n in names)]
    cols = 4
    fig, axes = plt.subplots((len(keys) + cols - 1) // cols, cols, figsize=(13, 2.4 * ((len(keys) + cols - 1) // cols)),
                             squeeze=False)
    x = np.array([xs[n] * spec.get("scale", 1.0) for n in names])
    for ax, key in zip(axes.flat, keys):
        y = np.array([np.nan if rows[n].get(key) is None else rows[n][key] for n in names], dtype=float)
        ax.plot(x, y, "o-", lw=1.0, ms=4)
        if spec.get("log", True):
            ax.set_xscale("log")
        ax.set_title(heading(key), fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(keys):]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel(spec.get("label", spec["against"]), fontsize=8)
    fig.suptitle(spec.get("title", f"comparison columns against {spec['against']}"))
    fig.tight_layout()
    save_png(fig, path)


def write_parquet(out: Path, labels: dict[str, str], swept: dict[str, dict], by_name: dict[str, dict]) -> None:
    """``comparison.parquet``: one row per variant that ran: ``variant``, ``label``, each
    swept value as a column (``null`` where a variant has none; a column mixing
    numbers and names is text), then the table's columns."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from ..files import replacing

    swept_keys = list(dict.fromkeys(k for name in by_name for k in swept.get(name, {})))
    mixed = {k for k in swept_keys if len({type(swept[n][k]) for n in by_name if k in swept.get(n, {})}) > 1}
    keys = columns(list(by_name.items()))
    records = []
    for name, values in by_name.items():
        given = swept.get(name, {})
        records.append({"variant": name, "label": labels[name],
                        **{k: (str(given[k]) if k in mixed else given[k]) if k in given else None for k in swept_keys},
                        **{k: values.get(k) for k in keys}})
    with replacing(out / "comparison.parquet") as tmp:
        pq.write_table(pa.Table.from_pylist(records), tmp)


def _run_status(folder: Path) -> dict:
    """A run's status, communication points and simulated time reached (its run.json)."""
    run = json.loads((folder / "run.json").read_text())
    return {"status": run["status"], "steps": run["steps"], "time_reached": run["time_reached"]}


def write_comparison(out: Path, title: str, labels: dict[str, str], figures: Sequence[dict],
                     results: dict, metric_figures: Sequence[tuple[dict, dict[str, float]]] = (),
                     swept: dict[str, dict] | None = None, design: seeds.Design | None = None,
                     convergence: tuple[dict, dict[str, float]] | None = None) -> tuple[list[tuple[str, dict]], list[str]]:
    """Write the table over the variants that ran (``comparison.csv``, ``.md`` and, with
    each variant's ``swept`` values, ``.parquet``), the statistics over seeds and the
    paired differences of a sweep's ``design`` (:mod:`.seeds`), the convergence of
    every column against a setting (:mod:`.convergence`), the figures whose variants
    all ran and the metric figures over those that ran; returns the table's rows and
    the names of the figures left out."""

    ok = {name: r for name, r in results.items() if r.error is None}
    by_name = {name: row(r.metrics) if r.metrics is not None and "sides" in r.metrics
               else {**_run_status(out / name), **row(r.metrics)} for name, r in ok.items()}
    rows = [(labels[name], values) for name, values in by_name.items()]
    if rows:
        write_table(out, rows, title)
        write_parquet(out, labels, swept or {}, by_name)
        if design is not None:
            seeds.write_statistics(out, title, by_name, design, labels)
        if convergence is not None:
            spec, xs = convergence
            steps = {name: xs[name] for name in by_name}
            write_convergence(out, title, convergence_table(by_name, steps, spec.get("tolerance", TOLERANCE)))
        for spec, xs in metric_figures:
            write_metric_figure(out / spec["file"], spec, xs, by_name)
    skipped = []
    for spec in figures:
        needs = [f"{spec['side']}.{spec.get('signal', 'e')}[1]"] if spec.get("signal") != "E_obs" else []
        if not all(name in ok and all(n in ok[name].series for n in needs) for name in spec["variants"]):
            skipped.append(spec["file"])
        elif spec.get("signal") == "E_obs":
            write_energy_figure(out / spec["file"], spec, labels, {name: out / name for name in spec["variants"]})
        else:
            write_figure(out / spec["file"], spec, labels, {name: ok[name].series for name in spec["variants"]})
    return rows, skipped
