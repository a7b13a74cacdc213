"""Studies on Dask: a real scheduler and workers, a worker killed, the cache, the dataset,
the statistics over seeds."""
from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

from orchestrator.analysis import seeds

#: Every test here starts Dask clusters (or times one): the slow lane.
pytestmark = pytest.mark.slow

PROJECT = Path(__file__).resolve().parent.parent
SCENARIOS = PROJECT / "scenarios"
DASK = Path(sys.executable).parent / "dask"


def _study(tmp_path: Path, losses=(0.0, 0.2), n_seeds=2, stop=0.3) -> Path:
    file = tmp_path / "mc.json"
    file.write_text(json.dumps({
        "base": str(SCENARIOS / "jitter.json"), "experiment": {"stop": stop},
        "recording": {"variables": ["master_ctrl.*", "slave_ctrl.*"]},
        "sweep": [{"name": "loss", "set": ["channel_*.loss_rate"], "values": list(losses),
                   "names": [f"l{int(100 * x)}" for x in losses], "labels": [f"{100 * x:g}% loss" for x in losses]},
                  {"seeds": n_seeds, "base": 1}]}))
    return file


def _compare(study: Path, out: Path, *options: str, env: dict | None = None) -> subprocess.CompletedProcess:
    """``compare`` of ``study`` into ``out``, with ``env`` added to this environment."""
    return subprocess.run([sys.executable, "-m", "orchestrator", "compare", str(study), "--out", str(out), *options],
                          cwd=PROJECT, capture_output=True, text=True, timeout=600, env={**os.environ, **(env or {})})


@contextlib.contextmanager
def _cluster(tmp_path: Path, workers: int = 2, worker_env: dict | None = None):
    """A ``dask scheduler`` and ``workers`` ``dask worker`` processes on 127.0.0.1 (each
    in its own folder, not this checkout; the workers with ``worker_env``, if given),
    always torn down; yields the address and the workers' processes."""
    file = tmp_path / "scheduler.json"
    procs = []

    def start(*args: str, cwd: Path, env: dict | None = None) -> subprocess.Popen:
        cwd.mkdir(parents=True, exist_ok=True)
        p = subprocess.Popen([str(DASK), *args], cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                             start_new_session=True, env=env)
        procs.append(p)
        return p

    try:
        start("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file", str(file),
              cwd=tmp_path / "scheduler")
        deadline = time.monotonic() + 60
        while not file.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(file.read_text())["address"]
        nodes = [start("worker", address, "--nthreads", "1", "--nworkers", "1", "--no-dashboard",
                       "--host", "127.0.0.1", cwd=tmp_path / f"worker{k}", env=worker_env) for k in range(workers)]
        from distributed import Client
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(workers, timeout=60)
        yield address, nodes
    finally:
        for p in procs:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=30)


def _results(out: Path) -> dict[str, bytes]:
    """Every result file but run.json and run.log (wall time, command line), and the
    digests of those (results.sha256)."""
    return {p.relative_to(out).as_posix(): p.read_bytes() for p in sorted(out.rglob("*"))
            if p.is_file() and p.name not in ("run.json", "run.log", "results.sha256") and p.suffix != ".parquet"}


def _tables(out: Path) -> dict[str, object]:
    return {p.relative_to(out).as_posix(): pq.read_table(p) for p in sorted(out.rglob("*.parquet"))}


def test_a_study_on_a_dask_cluster_gives_the_embedded_results(tmp_path, fmus):
    study = _study(tmp_path)
    embedded = _compare(study, tmp_path / "embedded", "--jobs", "2")
    assert embedded.returncode == 0, embedded.stderr
    with _cluster(tmp_path) as (address, _):
        remote = _compare(study, tmp_path / "remote", "--scheduler", address)
    assert remote.returncode == 0, remote.stderr
    a, b = _results(tmp_path / "embedded"), _results(tmp_path / "remote")
    assert a == b and "l20_seed2/timeseries.csv" in a and "statistics.csv" in a
    ta, tb = _tables(tmp_path / "embedded"), _tables(tmp_path / "remote")
    assert list(ta) == list(tb) and all(ta[k].equals(tb[k]) for k in ta)  # the numbers; metadata holds the command
    assert "timeseries/variant=l0_seed1/timeseries.parquet" in ta
    # one dataset: every variant's time series in one read, with the variant as a column
    data = pq.read_table(tmp_path / "remote" / "timeseries").to_pandas()
    assert sorted(data["variant"].unique()) == ["l0_seed1", "l0_seed2", "l20_seed1", "l20_seed2"]
    cmp = pq.read_table(tmp_path / "remote" / "comparison.parquet").to_pandas()
    assert list(cmp["variant"]) == ["l0_seed1", "l0_seed2", "l20_seed1", "l20_seed2"]
    assert list(cmp["seed"]) == [1, 2, 1, 2] and list(cmp["loss"]) == ["l0", "l0", "l20", "l20"]
    assert list(cmp["channel_*.loss_rate"]) == [0.0, 0.0, 0.2, 0.2] and "rms_tau" in cmp


def test_a_study_in_batches_gives_the_results_of_one_variant_a_task(tmp_path, fmus):
    study = _study(tmp_path, losses=(0.0, 0.1, 0.2), n_seeds=2, stop=0.2)  # 6 variants
    alone = _compare(study, tmp_path / "alone", "--jobs", "2")
    assert alone.returncode == 0, alone.stderr
    batched = _compare(study, tmp_path / "batched", "--jobs", "2",
                       env={"DASK_TELEOP_COSIM__BATCHES_PER_WORKER": "1"})  # 3 a batch
    assert batched.returncode == 0, batched.stderr
    a, b = _results(tmp_path / "alone"), _results(tmp_path / "batched")
    assert a == b and len([name for name in a if name.endswith("/metrics.json")]) == 6
    ta, tb = _tables(tmp_path / "alone"), _tables(tmp_path / "batched")
    assert list(ta) == list(tb) and all(ta[k].equals(tb[k]) for k in ta)


def test_a_worker_killed_in_the_middle_of_a_study_does_not_stop_it(tmp_path, fmus):
    study = _study(tmp_path, losses=(0.0, 0.05, 0.2), n_seeds=2, stop=1.5)
    out = tmp_path / "out"
    with _cluster(tmp_path) as (address, nodes):
        proc = subprocess.Popen([sys.executable, "-m", "orchestrator", "compare", str(study), "--out", str(out),
                                 "--scheduler", address], cwd=PROJECT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True)
        deadline = time.monotonic() + 300
        while not list(out.glob("*/metrics.json")) and time.monotonic() < deadline:  # the study is under way
            time.sleep(0.1)
        os.killpg(nodes[0].pid, signal.SIGKILL)  # the worker and its nanny
        stdout, stderr = proc.communicate(timeout=600)
    assert proc.returncode == 0, stderr
    done = sorted(p.parent.name for p in out.glob("*/metrics.json"))
    assert len(done) == 6
    assert all(json.loads((out / n / "run.json").read_text())["status"] == "complete" for n in done)


def test_a_worker_running_other_code_refuses_the_studys_tasks(tmp_path, fmus):
    import shutil
    other = tmp_path / "other"  # this package with one line more: another code digest
    shutil.copytree(PROJECT / "orchestrator", other / "orchestrator", ignore=shutil.ignore_patterns("__pycache__"))
    with (other / "orchestrator" / "runner.py").open("a") as f:
        f.write("# a change on the worker's side\n")
    study, out = _study(tmp_path, losses=(0.0,), n_seeds=2, stop=0.1), tmp_path / "out"
    with _cluster(tmp_path, workers=1, worker_env={**os.environ, "PYTHONPATH": str(other)}) as (address, _):
        proc = _compare(study, out, "--scheduler", address)
    err = " ".join(proc.stderr.split())
    assert proc.returncode == 1 and "l0_seed1: OtherCode: this worker runs other code than the study's" in err, err
    assert not list(out.glob("*/run.json"))  # nothing ran, nothing to read back as this code's results


def test_a_study_run_again_runs_only_what_is_missing(tmp_path, fmus):
    study = _study(tmp_path, stop=0.2)
    out = tmp_path / "out"
    assert _compare(study, out, "--jobs", "1").returncode == 0
    stamps = {p: p.stat().st_mtime_ns for p in out.glob("*/run.json")}
    (out / "l20_seed1" / "metrics.json").unlink()  # as if that run had been interrupted
    again = _compare(study, out, "--jobs", "1")
    assert again.returncode == 0, again.stderr
    changed = sorted(p.parent.name for p, t in stamps.items() if p.stat().st_mtime_ns != t)
    assert changed == ["l20_seed1"]
    before = (out / "comparison.csv").read_text()
    assert _compare(study, out, "--jobs", "1", "--stop", "0.1").returncode == 0  # other content: all run again
    assert all(p.stat().st_mtime_ns != stamps[p] for p in stamps) and (out / "comparison.csv").read_text() != before


def test_seed_statistics_are_numpys():
    from scipy import stats
    rng = np.random.default_rng(3)
    labels, levels, seeds_of, rows = {}, {}, {}, {}
    for cond in ("a", "b"):
        for s in range(1, 9):
            name = f"{cond}_seed{s}"
            labels[name], levels[name], seeds_of[name] = f"{cond}, seed {s}", {"c": cond}, (s,)
            rows[name] = {"rms_e_0-30": float(rng.lognormal()), "rms_tau": float(rng.normal(10, 2)),
                          "settling_0.01": None if s == 3 else float(s)}
    labels["plain"], levels["plain"], seeds_of["plain"] = "plain", {}, ()
    rows["plain"] = {"rms_e_0-30": 1.0, "rms_tau": 1.0, "settling_0.01": 1.0}
    groups = seeds.conditions(seeds.Design(levels, seeds_of, {"c": "a"}), labels)
    assert [(c.label, list(c.runs.values())) for c in groups] == [
        (cond, [f"{cond}_seed{s}" for s in range(1, 9)]) for cond in ("a", "b")]
    records = {(r["condition"], r["column"]): r for r in seeds.table(rows, groups)}
    for cond in ("a", "b"):
        for column in ("rms_e_0-30", "rms_tau", "settling_0.01"):
            x = np.array([rows[f"{cond}_seed{s}"][column] for s in range(1, 9)
                          if rows[f"{cond}_seed{s}"][column] is not None])
            r = records[(cond, column)]
            half = stats.t.ppf(0.975, len(x) - 1) * x.std(ddof=1) / np.sqrt(len(x))
            assert r["n"] == len(x) and np.isclose(r["mean"], x.mean(), rtol=1e-15, atol=0)
            assert np.isclose(r["sd"], x.std(ddof=1), rtol=1e-14)
            assert np.isclose(r["ci_low"], x.mean() - half, rtol=1e-14) and np.isclose(r["ci_high"], x.mean() + half,
                                                                                        rtol=1e-14)
    assert records[("a", "settling_0.01")]["n"] == 7  # the run that never settled is left out
    # the interval covers the true mean about 95 % of the time (a property of the method, 2000 trials)
    trials = [seeds.summary(list(rng.normal(5.0, 2.0, 8))) for _ in range(2000)]
    hits = sum(t["ci_low"] <= 5.0 <= t["ci_high"] for t in trials)
    assert 0.93 < hits / 2000 < 0.97


def test_bench_measures_a_studys_overhead_and_scaling(tmp_path, fmus):
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "bench", str(_study(tmp_path, stop=0.1)), "--runs", "1"],
                          cwd=PROJECT, capture_output=True, text=True, timeout=600, env={**os.environ, "COLUMNS": "200"})
    assert proc.returncode == 0, proc.stderr
    assert "one after the other" in proc.stdout and "the study with --jobs 2 (2 local Dask workers)" in proc.stdout
    assert "the study with --jobs 1 (one watched worker process)" in proc.stdout
    assert "2 workers:" in proc.stdout and "times the throughput of 1" in proc.stdout
    assert "the study with --jobs 1: " in proc.stdout and "times the wall time of the runs one by one" in proc.stdout
    # the machine's own scaling: a bare pool of 2 set against a bare pool of 1
    assert "bare pool of 2:" in proc.stdout and "(this machine's own scaling)" in proc.stdout
    assert "the study with --jobs 2 gets" in proc.stdout and "of the throughput of a bare pool of 2" in proc.stdout
    # each configuration's CPU split: with one watched worker, the runs' CPU is the worker's, not this process's
    assert "CPU: this process / workers (s)" in proc.stdout
    row = next(line for line in proc.stdout.splitlines() if "the study with --jobs 1 (one watched" in line)
    own, workers = (float(x) for x in re.search(r"([\d.]+) / ([\d.]+) │\s*$", row).groups())
    assert workers > 5 * own


def test_sigterm_during_a_study_on_dask_stops_it_keeping_what_finished(tmp_path, fmus):
    study = tmp_path / "long.json"
    study.write_text(json.dumps({"base": str(SCENARIOS / "paper_1ms.json"), "experiment": {"stop": 30.0},
                                 "sweep": [{"name": "d", "set": ["channel_*.d0"],
                                            "values": [0.2, 0.21, 0.22, 0.23, 0.24, 0.25]}]}))
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "orchestrator", "compare", str(study), "--jobs", "2", "--out",
                             str(out)], cwd=PROJECT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None and not list(out.glob("*/metrics.json")):
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=120)
    err = " ".join(stderr.split())
    assert proc.returncode == 143 and "the study was interrupted: the" in err, err
    done = [p.parent for p in out.glob("*/metrics.json")]
    assert 1 <= len(done) < 6 and not (out / "comparison.csv").exists()
    assert all(json.loads((d / "run.json").read_text())["status"] == "complete" for d in done)
    assert "WARNING" not in stderr


_UNZIPS = """
import json, sys
import numpy as np
from orchestrator import execution
from orchestrator.runner import load_system, simulate

unzipped = []
extract = execution.extract
execution.extract = lambda fmu, target: unzipped.append(fmu) or extract(fmu, target)
system = load_system(sys.argv[1], stop=0.05)
files = len({inst.fmu for inst in system.instances.values()})
tables = [np.column_stack(simulate(system)[1].table())]
per_run = [len(unzipped)]
execution.keep_unpacked()  # as a study's worker does
for _ in range(2):
    tables.append(np.column_stack(simulate(system)[1].table()))
    per_run.append(len(unzipped) - sum(per_run))
print(json.dumps({"files": files, "per_run": per_run, "root": str(execution._unpacked_root),
                  "same": all(np.array_equal(tables[0], t) for t in tables)}))
"""


def test_a_worker_unzips_each_fmu_once_for_all_its_runs(fmus):
    proc = subprocess.run([sys.executable, "-c", _UNZIPS, str(SCENARIOS / "paper.json")], cwd=PROJECT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    got = json.loads(proc.stdout.splitlines()[-1])
    assert got["files"] >= 4 and got["per_run"] == [got["files"], got["files"], 0] and got["same"]
    assert not Path(got["root"]).exists()  # removed when the process ended


def test_a_local_clusters_workers_run_without_the_statistical_profiler():
    """The profiler samples a worker's stack every 10 ms, a fifth of the CPU time of
    pythonfmu runs (docs/studies.md): a local cluster's workers get it switched off,
    and the study's process gets its own configuration back when the cluster closes."""
    import dask.config
    import distributed  # noqa: F401 - its configuration's defaults

    from orchestrator import engine

    before = dask.config.get("distributed.worker.profile.enabled")
    with engine.Engine(1) as eng:
        got = eng.client.run(lambda: {k: dask.config.get(k) for k in engine.LOCAL_CONFIG})
    assert list(got.values()) == [engine.LOCAL_CONFIG]
    assert engine.LOCAL_CONFIG["distributed.worker.profile.enabled"] is False
    assert dask.config.get("distributed.worker.profile.enabled") == before
