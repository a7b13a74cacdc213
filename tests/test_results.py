"""What a run writes: the three result formats hold the same bits, the recording
interval, metrics that do not depend on it, and results that survive a signal."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from scipy.io import loadmat

from conftest import PROJECT, SCENARIOS
from orchestrator.runner import load_system, run_scenario, simulate
from orchestrator.writers.mat_writer import matlab_name

PAPER = SCENARIOS / "paper_1ms.json"


def _csv(path) -> tuple[list[str], np.ndarray]:
    """Header and values of a timeseries.csv, each number parsed from its text."""
    lines = path.read_text().splitlines()
    return lines[0].split(","), np.array([[float(x) for x in line.split(",")] for line in lines[1:]])


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.ascontiguousarray(a, np.float64), np.ascontiguousarray(b, np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.int64), b.view(np.int64))


@pytest.fixture(scope="module")
def three_formats(tmp_path_factory, fmus):
    out = tmp_path_factory.mktemp("formats")
    system = load_system(PAPER, stop=2.0, formats=["csv", "parquet", "mat"])
    run_scenario(system, out, figures_on=False, quiet=True)
    return system, out


def test_csv_parquet_and_mat_hold_the_same_numbers_to_the_bit(three_formats):
    system, out = three_formats
    header, csv = _csv(out / "timeseries.csv")
    names = system.recording.columns
    assert header == ["time"] + names and csv.shape == (2001, 1 + len(names))

    by_pandas = pd.read_parquet(out / "timeseries.parquet")
    by_arrow = pq.read_table(out / "timeseries.parquet")
    assert list(by_pandas.columns) == ["ticks", "time"] + names
    assert by_pandas["ticks"].dtype == np.int64
    np.testing.assert_array_equal(by_pandas["ticks"].to_numpy(), np.arange(2001) * 1_000_000)
    assert _same_bits(by_pandas[["time"] + names].to_numpy(), csv)
    assert _same_bits(np.column_stack([by_arrow.column(c).to_numpy() for c in ["time"] + names]), csv)

    mat = loadmat(out / "timeseries.mat", squeeze_me=False)
    signals, mat_names = mat["signals"][0, 0], mat["names"][0, 0]
    fields = signals.dtype.names
    assert [str(mat_names[f][0]) for f in fields] == names  # each field knows its FMI name, in order
    assert _same_bits(np.column_stack([mat["time"][:, 0]] + [signals[f][:, 0] for f in fields]), csv)
    np.testing.assert_array_equal(mat["ticks"][:, 0], by_pandas["ticks"].to_numpy())
    assert json.loads(str(mat["run"][0]))["scenario"]["file"] == str(PAPER)


def test_the_parquet_schema_carries_units_descriptions_and_provenance(three_formats):
    _, out = three_formats
    schema = pq.read_schema(out / "timeseries.parquet")
    meta = {f.name: {k.decode(): v.decode() for k, v in f.metadata.items()} for f in schema}
    assert meta["ticks"]["unit"] == "ns" and meta["time"]["unit"] == "s"
    assert meta["master_plant.q[1]"] == {"unit": "rad", "description": meta["master_plant.q[1]"]["description"],
                                         "causality": "output", "type": "Real"}
    assert meta["master_ctrl.tau[1]"] == {"unit": "N.m", "description": "control torque, joint 1", "causality": "output",
                                          "type": "Real"}
    assert meta["channel_ms.delay"]["unit"] == "s" and meta["master_plant.q[1]"]["description"]
    run = json.loads(schema.metadata[b"run.json"])
    assert run["scenario"]["file"] == str(PAPER) and run["fmus"]
    assert not (out / "timeseries.parquet.parts").exists()  # the parts became row groups


def test_matlab_names_are_valid_and_unique():
    taken: set[str] = set()
    got = [matlab_name(n, taken) for n in ("master_plant.q[1]", "master_plant_q[1]", "_x.y", "3d.z", "a" * 80,
                                           "a" * 80)]
    assert got[:4] == ["master_plant_q_1", "master_plant_q_1_2", "x_y", "x3d_z"]
    assert len(got[4]) == 63 and len(got[5]) == 63 and got[4] != got[5]
    assert all(n[0].isalpha() and n.replace("_", "").isalnum() for n in got)


def test_the_recording_interval_keeps_the_grid_and_the_stop_time(tmp_path, fmus):
    # 0.7 s from a 1 ms grid over 2.05 s: 0, 0.7, 1.4 and the stop time 2.05
    _, table = simulate(load_system(PAPER, stop=2.05, record_interval=0.7))
    np.testing.assert_array_equal(table.ticks(), [0, 700_000_000, 1_400_000_000, 2_050_000_000])
    _, every = simulate(load_system(PAPER, stop=2.05))
    t, data = every.table()
    _, thin = table.table()
    assert _same_bits(thin, data[np.isin(t, [0.0, 0.7, 1.4, 2.05])])  # the same rows, not resampled


@pytest.mark.slow
def test_metrics_do_not_depend_on_the_recording_interval(tmp_path, fmus):
    for name, interval in (("every", None), ("thin", 0.01)):
        run_scenario(load_system(PAPER, record_interval=interval), tmp_path / name, figures_on=False, quiet=True)
    every, thin = ((tmp_path / n / "metrics.json").read_bytes() for n in ("every", "thin"))
    assert every == thin  # to the last digit
    rows = [len((tmp_path / n / "timeseries.csv").read_text().splitlines()) for n in ("every", "thin")]
    assert rows == [30002, 3002]


def _settling(t: np.ndarray, x: np.ndarray, threshold: float) -> float | None:
    """The first time after which |x| stays below ``threshold`` to the end of ``x``."""
    above = np.flatnonzero(np.abs(x) >= threshold)
    if not len(above):
        return float(t[0])
    return None if above[-1] == len(t) - 1 else float(t[above[-1] + 1])


def test_metrics_agree_with_a_recomputation_from_the_time_series(tmp_path, fmus):
    # 13 s: the quiet window 2-10 s, the force window 10-12 s, the late window 8-13 s
    run_scenario(load_system(PAPER, stop=13.0), tmp_path, figures_on=False, quiet=True)
    metrics = json.loads((tmp_path / "metrics.json").read_text())
    assert metrics["quiet_windows"] == [[2.0, 10.0]] and metrics["late_window"] == [8.0, 13.0]
    header, rows = _csv(tmp_path / "timeseries.csv")
    t, col = rows[:, 0], {c: rows[:, i] for i, c in enumerate(header)}
    for side, j in (("master", 2), ("slave", 1)):
        joint = metrics["sides"][side]["joints"][f"joint{j}"]
        e, tau = col[f"{side}_ctrl.e[{j}]"], col[f"{side}_ctrl.tau[{j}]"]
        q, dq = col[f"{side}_plant.q[{j}]"], col[f"{side}_plant.dq[{j}]"]
        assert joint["rms_error"]["0-13"] == pytest.approx(np.sqrt(np.trapezoid(e * e, t) / 13.0), rel=1e-13)
        assert joint["rms_torque"] == pytest.approx(np.sqrt(np.trapezoid(tau * tau, t) / 13.0), rel=1e-13)
        assert joint["peak_torque"] == np.abs(tau).max()
        assert joint["torque_total_variation"] == pytest.approx(np.abs(np.diff(tau)).sum(), rel=1e-13)
        assert joint["settling_time"] == _settling(t, e, 0.01)
        assert joint["settling_time_before_force"] == _settling(t[t < 10.0], e[t < 10.0], 0.01)
        assert joint["reaching_time"] == t[np.flatnonzero(np.abs(e) < 0.01)[0]]
        quiet = (t >= 2.0) & (t <= 10.0)
        assert joint["quiet"]["2-10"]["rms_dq"] == pytest.approx(
            np.sqrt(np.trapezoid(dq[quiet] ** 2, t[quiet]) / 8.0), rel=1e-13)
        assert joint["quiet"]["2-10"]["peak_to_peak_q"] == q[quiet].max() - q[quiet].min()
        omega, late = col[f"{side}_ctrl.omega_hat"], np.flatnonzero(t >= 8.0)[0]
        assert metrics["sides"][side]["late_slope"]["omega_hat"] == pytest.approx(
            (omega[-1] - omega[late]) / (t[-1] - t[late]), rel=1e-13)
        assert metrics["sides"][side]["final_omega_hat"] == omega[-1]


@pytest.mark.parametrize("block", [3, 7, 1000])
def test_the_settling_metrics_on_a_constructed_signal(block):
    """An error above the 0.01 band for 0-1 s, below, above again for 2-2.5 s, below,
    knocked out for 6-6.5 s, below: fed in blocks of any size, the observer's
    threshold logic gives the times the construction says."""
    from orchestrator.analysis.metrics import Threshold

    t = np.arange(81) / 10.0  # 0, 0.1, ..., 8 s
    e = np.select([t < 1.0, t < 2.0, t < 2.5, t < 6.0, t < 6.5], [0.05, 0.005, -0.02, 0.001, 0.2], 0.002)
    whole, before = Threshold(0.01), Threshold(0.01)
    for k in range(0, len(t), block):
        whole.add(t[k:k + block], e[k:k + block])
        m = t[k:k + block] < 6.0  # until the first force window, at 6 s
        if m.any():
            before.add(t[k:k + block][m], e[k:k + block][m])
    assert whole.reaching == 1.0  # first below the band
    assert whole.settling == 6.5  # below for good after the knock
    assert before.settling == 2.5  # below until the force window after the second excursion
    tail = Threshold(0.01)
    tail.add(t, np.where(t > 7.9, 1.0, 0.0))
    assert tail.settling is None  # above at the last sample: never settled


def _run_until_rows(out, rows: int, env: dict) -> subprocess.Popen:
    """The paper scenario in a subprocess, once its CSV holds at least ``rows`` rows and
    its first Parquet part is written (the writers flush one after the other)."""
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator", "run", str(PAPER), "--out", str(out),
                             "--quiet", "--no-figures", "--format", "csv,parquet"],
                            cwd=PROJECT, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    csv = out / "timeseries.csv"
    while time.monotonic() < deadline and proc.poll() is None:
        if csv.is_file() and csv.read_bytes().count(b"\n") > rows \
                and any((out / "timeseries.parquet.parts").glob("part-*.parquet")):
            return proc
        time.sleep(0.05)
    proc.kill()
    pytest.fail(f"the run did not record {rows} rows: {proc.communicate()}")


@pytest.fixture(scope="module")
def complete_csv(tmp_path_factory, fmus):
    out = tmp_path_factory.mktemp("complete")
    run_scenario(load_system(PAPER), out, figures_on=False, quiet=True)
    return (out / "timeseries.csv").read_bytes()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL], ids=["SIGINT", "SIGTERM", "SIGKILL"])
def test_a_killed_run_leaves_the_rows_up_to_its_last_flush(tmp_path, complete_csv, sig):
    out, tmp = tmp_path / "out", tmp_path / "tmp"
    tmp.mkdir()
    proc = _run_until_rows(out, 5000, {**os.environ, "TMPDIR": str(tmp)})
    proc.send_signal(sig)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGKILL: -9}[sig], stderr

    text = (out / "timeseries.csv").read_bytes()
    assert text.endswith(b"\n") and 5000 < text.count(b"\n") < 30002  # whole rows, not the whole run
    assert complete_csv.startswith(text)  # every row as the complete run has it
    header, rows = _csv(out / "timeseries.csv")
    parquet_dir = out / "timeseries.parquet.parts" if sig == signal.SIGKILL else out / "timeseries.parquet"
    table = pd.read_parquet(parquet_dir)
    assert 0 < len(table) <= len(rows) and _same_bits(table[header].to_numpy(), rows[:len(table)])
    run = json.loads((out / "run.json").read_text())
    if sig != signal.SIGKILL:  # stopped after its step: every file closed, no temporary folder left
        assert len(table) == len(rows) and run["status"] == "interrupted"
        assert run["time_reached"] == rows[-1, 0] and run["steps"] == len(rows) - 1
        assert "interrupted at t = " in stderr.decode() and "fmi2" not in stderr.decode()  # not an FMU's fault
        assert json.loads((out / "metrics.json").read_text())["time_span"] == [0.0, rows[-1, 0]]
        assert not list(tmp.iterdir())
    else:
        assert run["status"] == "running"  # it never got to say how it ended


def test_an_ssp_run_stopped_by_sigterm_leaves_no_temporary_folder(tmp_path, fmus):
    """The archive is unpacked into teleop_ssp_*, the FMUs into teleop_run_* (inside the
    supervised child's own temporary folder): all are gone after SIGTERM."""
    from orchestrator import ssp
    archive = ssp.export(load_system(PAPER), tmp_path / "paper.ssp")
    out, tmp = tmp_path / "out", tmp_path / "tmp"
    tmp.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator", "run", str(archive), "--out", str(out),
                             "--quiet", "--no-figures"], cwd=PROJECT, env={**os.environ, "TMPDIR": str(tmp)},
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline, csv = time.monotonic() + 120, out / "timeseries.csv"
    while time.monotonic() < deadline and proc.poll() is None and not (csv.is_file() and csv.stat().st_size > 1e5):
        time.sleep(0.05)
    names = [p.name for p in tmp.rglob("teleop_*")]  # the supervised run's child makes its folders in its own
    assert any(n.startswith("teleop_ssp_") for n in names) and any(n.startswith("teleop_run_") for n in names)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 143, stderr
    assert not list(tmp.iterdir())
    assert json.loads((out / "run.json").read_text())["status"] == "interrupted"


def test_the_summary_cuts_no_number_in_a_log_or_a_narrow_terminal(tmp_path, fmus):
    import io

    from rich.console import Console

    from orchestrator.analysis.summary import print_summary

    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(SCENARIOS / "paper_1ms.json"), "--stop", "0.5",
                           "--no-figures", "--out", str(out)], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    metrics = json.loads((out / "metrics.json").read_text())
    written = (out / "summary.txt").read_text()
    for side in metrics["sides"].values():  # a log (not a terminal) and summary.txt: every number whole
        for joint in side["joints"].values():
            for value in (joint["rms_torque"], joint["torque_total_variation"]):
                assert f"{value:.4g}" in proc.stdout and f"{value:.4g}" in written
    assert "…" not in proc.stdout and "…" not in written
    narrow = io.StringIO()
    print_summary(metrics, 1, 1.0, Console(file=narrow, width=60, force_terminal=True, color_system=None))
    assert "…" not in narrow.getvalue()  # folded onto more lines, never cut


def test_the_resolved_scenario_reruns_to_the_same_bytes_and_refuses_other_code(tmp_path, fmus):
    def run(scenario, out, *options):
        return subprocess.run([sys.executable, "-m", "orchestrator", "run", str(scenario), "--no-figures", "--quiet",
                               "--out", str(out), *options], cwd=tmp_path, capture_output=True, text=True, timeout=300)

    first = run(SCENARIOS / "paper_1ms.json", tmp_path / "a", "--stop", "0.4", "--step", "0.0005",
                "--format", "csv,parquet")
    assert first.returncode == 0, first.stderr
    resolved = json.loads((tmp_path / "a" / "resolved.json").read_text())
    assert resolved["experiment"]["stop"] == 0.4 and resolved["experiment"]["step"] == 0.0005  # overrides applied
    assert resolved["instances"]["master_ctrl"]["parameters"]["lam[1]"] == 6.6 and resolved["recording"]["formats"] == [
        "csv", "parquet"]
    again = run(tmp_path / "a" / "resolved.json", tmp_path / "b")
    assert again.returncode == 0, again.stderr
    for name in ("timeseries.csv", "metrics.json", "energy.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
    resolved["instances"]["operator"]["content_sha256"] = "0" * 64
    (tmp_path / "other.json").write_text(json.dumps(resolved))
    refused = run(tmp_path / "other.json", tmp_path / "c")
    assert refused.returncode == 2 and "$.instances.operator.content_sha256" in refused.stderr
