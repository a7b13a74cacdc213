"""The supervised run: an FMU that segfaults, hangs in fmi2DoStep or calls exit(0) is
reported by the command (exit status, one line, run.json), and the run's temporary
folder is removed, whatever the child process did."""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from conftest import PROJECT
from probe import build_probe

FAULTS = {"segfault": 1, "hang": 2, "exit": 3, "abort at exit": 4}


@pytest.fixture(scope="module")
def probe(tmp_path_factory):
    return build_probe(tmp_path_factory.mktemp("faulty"), "FaultyProbe")


def _command(tmp_path, probe, fault: str) -> tuple[list[str], dict, object]:
    doc = {"instances": {"a": {"fmu": str(probe), "parameters": {"fault": FAULTS[fault], "fault_time": 0.5}}},
           "connections": [], "experiment": {"stop": 2.0, "step": 0.001}}
    (tmp_path / "s.json").write_text(json.dumps(doc))
    (tmp_path / "tmp").mkdir()
    env = {**os.environ, "TMPDIR": str(tmp_path / "tmp"),  # where the supervisor makes the child's folder
           "TYPES_PROBE_HUNG": str(tmp_path / "hung")}
    argv = [sys.executable, "-m", "orchestrator", "run", str(tmp_path / "s.json"), "--out", str(tmp_path / "out"),
            "--quiet", "--no-figures"]
    return argv, env, tmp_path / "out"


@pytest.mark.parametrize("fault, cause", [("segfault", "the run's process died of SIGSEGV (an FMU crashed)"),
                                          ("exit", "the run's process exited with code 0 before the run ended")])
def test_a_run_whose_process_crashes_or_exits_is_reported_failed(tmp_path, probe, fault, cause):
    argv, env, out = _command(tmp_path, probe, fault)
    proc = subprocess.run(argv, env=env, cwd=PROJECT, capture_output=True, text=True, timeout=120)
    err = " ".join(proc.stderr.split())
    assert proc.returncode == 1 and cause in err, err
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "failed" and cause in record["error"]
    assert record["exit"] == (-signal.SIGSEGV if fault == "segfault" else 0)
    assert record["time_reached"] is None or 0.0 < record["time_reached"] <= 0.5
    assert not list((tmp_path / "tmp").iterdir())  # the child's temporary folder, FMUs unpacked there, is gone


def test_a_run_whose_process_dies_at_its_exit_after_the_run_ended_keeps_its_end(tmp_path, probe):
    # pythonfmu 0.7.0 can corrupt its heap at exit (FMI-NOTES): the run was complete
    argv, env, out = _command(tmp_path, probe, "abort at exit")
    proc = subprocess.run(argv, env=env, cwd=PROJECT, capture_output=True, text=True, timeout=120)
    err = " ".join(proc.stderr.split())
    assert proc.returncode == 0, err
    assert "died of SIGABRT at its exit, after the run ended (complete); its results are complete" in err
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "complete" and record.get("error") is None


def _until_hung(proc: subprocess.Popen, mark) -> None:
    """Wait (at most four minutes) until the probe has begun to hang: it made ``mark``."""
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None and not mark.is_file():
        time.sleep(0.1)
    assert mark.is_file(), "the probe never hung"


def test_a_run_hung_in_an_fmu_ends_at_the_second_sigterm(tmp_path, probe):
    argv, env, out = _command(tmp_path, probe, "hang")
    proc = subprocess.Popen(argv, env=env, cwd=PROJECT, stderr=subprocess.PIPE, text=True)
    _until_hung(proc, Path(env["TYPES_PROBE_HUNG"]))
    proc.send_signal(signal.SIGTERM)  # forwarded: the child cannot act on it inside fmi2DoStep
    time.sleep(1.0)
    assert proc.poll() is None
    proc.send_signal(signal.SIGTERM)  # the second one ends it
    _, stderr = proc.communicate(timeout=60)
    err = " ".join(stderr.split())
    assert proc.returncode == 143 and "killed (SIGKILL) after a second interrupt" in err, err
    record = json.loads((out / "run.json").read_text())
    assert record["status"] == "failed" and "an FMU did not return from its call" in record["error"]
    assert not list((tmp_path / "tmp").iterdir())


def test_sigterm_during_a_one_process_study_stops_the_study(tmp_path, fmus):
    study = tmp_path / "study.json"
    # a short first variant, then one far longer than any wait for a signal to land in it
    study.write_text(json.dumps({"base": str(PROJECT / "scenarios" / "paper_1ms.json"), "variants": {
        "first": {"experiment": {"stop": 2.0}}, "second": {"experiment": {"stop": 600.0}},
        "third": {"experiment": {"stop": 2.0}}}}))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator", "compare", str(study), "--jobs", "1", "--out",
                             str(out)], cwd=PROJECT, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and proc.poll() is None and not (out / "first" / "run.json").is_file():
        time.sleep(0.1)
    time.sleep(0.5)  # into the second variant
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=120)
    err = " ".join(stderr.split())
    assert proc.returncode == 143 and "the study was interrupted in variant second" in err, err
    assert json.loads((out / "first" / "run.json").read_text())["status"] == "complete"
    assert json.loads((out / "second" / "run.json").read_text())["status"] == "interrupted"
    assert not (out / "third").exists()  # the study did not go on


def _faulty_study(tmp_path, probe, faults: dict[str, int]) -> tuple[list[str], dict, object]:
    """A study of the paper's system with the faulty probe beside it, unconnected: one
    variant per entry of ``faults`` (the probe's fault mode in that variant)."""
    base = json.loads((PROJECT / "scenarios" / "paper_1ms.json").read_text())
    # a fault after more than a second of wall time: the recorder has handed rows to the CSV
    base["instances"]["probe"] = {"fmu": str(probe), "parameters": {"fault_time": 5.0}}
    base["experiment"]["stop"] = 6.0
    (tmp_path / "base.json").write_text(json.dumps(base))
    variants = {name: {"instances": {"probe": {"parameters": {"fault": fault}}}} for name, fault in faults.items()}
    (tmp_path / "study.json").write_text(json.dumps({"base": "base.json", "variants": variants}))
    (tmp_path / "tmp").mkdir()
    env = {**os.environ, "TMPDIR": str(tmp_path / "tmp"),  # where the study's worker makes its folder
           "TYPES_PROBE_HUNG": str(tmp_path / "hung")}
    argv = [sys.executable, "-m", "orchestrator", "compare", str(tmp_path / "study.json"), "--jobs", "1",
            "--out", str(tmp_path / "out"), "--format", "csv"]
    return argv, env, tmp_path / "out"


def test_a_one_process_study_reports_a_variant_whose_fmu_crashes_or_exits_and_goes_on(tmp_path, probe, fmus):
    argv, env, out = _faulty_study(tmp_path, probe, {"before": 0, "crash": FAULTS["segfault"],
                                                     "exits": FAULTS["exit"], "after": 0})
    proc = subprocess.run(argv, env=env, cwd=PROJECT, capture_output=True, text=True, timeout=300)
    err = " ".join(proc.stderr.split())
    assert proc.returncode == 1, err
    assert "crash: WorkerDied: the run's process died of SIGSEGV (an FMU crashed)" in err, err
    assert "exits: WorkerDied: the run's process exited with code 0 before the run ended" in err, err
    rows = set(pq.read_table(out / "comparison.parquet").column("variant").to_pylist())
    assert rows == {"before", "after"}  # the variants after the crash ran, in a fresh worker
    for name, code in (("crash", -signal.SIGSEGV), ("exits", 0)):
        record = json.loads((out / name / "run.json").read_text())
        assert record["status"] == "failed" and record["exit"] == code
        assert 0.0 < record["time_reached"] <= 5.0  # the rows recorded before the fault are kept
        assert (out / name / "timeseries.csv").stat().st_size > 0
    assert not list((tmp_path / "tmp").iterdir())  # the workers' temporary folders are gone


def test_a_one_process_study_hung_in_an_fmu_ends_at_the_second_sigterm(tmp_path, probe, fmus):
    argv, env, out = _faulty_study(tmp_path, probe, {"before": 0, "hangs": FAULTS["hang"], "after": 0})
    proc = subprocess.Popen(argv, env=env, cwd=PROJECT, stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    _until_hung(proc, Path(env["TYPES_PROBE_HUNG"]))  # in the second variant, at t = 5 s
    proc.send_signal(signal.SIGTERM)
    time.sleep(1.0)
    assert proc.poll() is None  # forwarded: the worker cannot act on it inside fmi2DoStep
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    err = " ".join(stderr.split())
    assert proc.returncode == 143 and "the study was interrupted in variant hangs" in err, err
    record = json.loads((out / "hangs" / "run.json").read_text())
    assert record["status"] == "failed" and "after a second interrupt" in record["error"]
    assert not (out / "after").exists()  # the study did not go on
    assert not list((tmp_path / "tmp").iterdir())


@pytest.mark.slow
def test_a_study_on_local_dask_workers_reports_a_crashing_variant_and_leaves_no_temporary_files(tmp_path, probe,
                                                                                                fmus):
    argv, env, out = _faulty_study(tmp_path, probe, {"before": 0, "crash": FAULTS["segfault"]})
    argv[argv.index("--jobs") + 1] = "2"
    proc = subprocess.run(argv, env=env, cwd=PROJECT, capture_output=True, text=True, timeout=600)
    err = " ".join(proc.stderr.split())
    assert proc.returncode == 1 and "crash: its worker process died" in err, err
    assert json.loads((out / "before" / "run.json").read_text())["status"] == "complete"
    assert not list((tmp_path / "tmp").iterdir())  # the workers' folders, FMUs unpacked there, are gone


@pytest.mark.slow
def test_a_batch_whose_variant_crashes_its_workers_runs_again_one_variant_at_a_time(tmp_path, probe, fmus):
    """Batches of two (one batch per worker asked): the batch that crashes its worker on
    every retry is run again variant by variant, one at a time, so the crashing one alone
    is reported and its partner's run completes, as do the other batch's."""
    argv, env, out = _faulty_study(tmp_path, probe, {"crash": FAULTS["segfault"], "partner": 0, "third": 0,
                                                     "fourth": 0})
    argv[argv.index("--jobs") + 1] = "2"
    env["DASK_TELEOP_COSIM__BATCHES_PER_WORKER"] = "1"
    proc = subprocess.run(argv, env=env, cwd=PROJECT, capture_output=True, text=True, timeout=600)
    err = " ".join(proc.stderr.split())
    assert proc.returncode == 1 and "crash: its worker process died" in err, err
    assert not any(f"{name}: " in err for name in ("partner", "third", "fourth")), err
    for name in ("partner", "third", "fourth"):
        assert json.loads((out / name / "run.json").read_text())["status"] == "complete"
    rows = set(pq.read_table(out / "comparison.parquet").column("variant").to_pylist())
    assert rows == {"partner", "third", "fourth"}
    assert not list((tmp_path / "tmp").iterdir())
