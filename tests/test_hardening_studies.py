"""Hardening, round two: what a study and the caches accept. Names that become paths,
sizes, strict JSON input, and code in the caches that nobody here built."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import SCENARIOS

from orchestrator import build, cache, names, tasks
from orchestrator.loops import native
from orchestrator.scenario import ScenarioError, read_json
from orchestrator.study import load_study, read_study
from orchestrator.sweep import MOST_VARIANTS

BASE = str(SCENARIOS / "jitter.json")


def _study(tmp_path: Path, doc: dict | str) -> Path:
    file = tmp_path / "study.json"
    file.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return file


@pytest.mark.parametrize("level", ["..", ".", ".hidden", "timeseries", "comparison.csv", "paired.md",
                                   "figure.png", "a/b", "x" * (names.LONGEST + 1)])
def test_a_sweep_level_that_would_be_no_folder_of_its_own_is_refused_before_anything_runs(tmp_path, level):
    file = _study(tmp_path, {"base": BASE, "sweep": [
        {"name": "loss", "set": ["channel_*.loss_rate"], "values": [0.0, 0.1], "names": ["l0", level]}]})
    with pytest.raises(ScenarioError) as err:
        read_study(file)  # no FMU built, nothing run
    assert err.value.path.startswith("$.sweep") and level[:20] in err.value.message
    assert not (tmp_path / "results").exists()


@pytest.mark.parametrize("name", ["timeseries", "comparison.parquet", ".x"])
def test_a_hand_written_variant_name_follows_the_same_rule(tmp_path, name):
    file = _study(tmp_path, {"base": BASE, "variants": {name: {}}})
    with pytest.raises(ScenarioError) as err:
        read_study(file)
    assert err.value.path.startswith("$.variants") and name in err.value.message


def test_the_names_a_study_makes_from_values_pass(tmp_path):
    study = read_study(SCENARIOS / "network_sweep.json")  # levels like j2.5 and 0.05 joined with _
    assert all(names.problem(v) is None for v in study.variants)


def test_an_astronomically_large_sweep_is_refused_at_once(tmp_path):
    factors = [{"name": f"f{i}", "set": ["channel_ms.loss_rate"], "values": [0.0, 0.1, 0.2, 0.3, 0.4, 0.5]}
               for i in range(40)]  # 6^40 variants
    with pytest.raises(ScenarioError) as err:
        read_study(_study(tmp_path, {"base": BASE, "sweep": factors}))
    assert err.value.path == "$.sweep" and f"at most {MOST_VARIANTS:,}" in err.value.message


@pytest.mark.parametrize("field, value", [("seeds", 2.0), ("base", 1.0)])
def test_a_float_where_an_integer_belongs_is_refused_naming_the_path(tmp_path, field, value):
    factor = {"seeds": 2, "base": 1, field: value}
    with pytest.raises(ScenarioError) as err:
        read_study(_study(tmp_path, {"base": BASE, "sweep": [factor]}))
    assert err.value.path == f"$.sweep[0].{field}" and str(value) in err.value.message


def test_a_key_given_twice_is_refused_naming_the_object(tmp_path):
    text = '{"base": "%s", "sweep": [{"name": "l", "set": ["channel_ms.loss_rate"], "values": [0.1], ' \
           '"values": [0.2]}]}' % BASE
    with pytest.raises(ScenarioError) as err:
        read_study(_study(tmp_path, text))
    assert err.value.path == "$.sweep[0]" and "the key 'values' is given twice" in err.value.message
    scenario = tmp_path / "s.json"
    scenario.write_text('{"instances": {"a": {"fmu": "Operator", "parameters": {"amp[1]": 1, "amp[1]": 2}}}}')
    with pytest.raises(ScenarioError) as err:
        read_json(scenario)
    assert err.value.path == "$.instances.a.parameters" and "'amp[1]'" in err.value.message


def test_a_planted_fmu_in_the_cache_is_refused_and_built_again(fmus):
    path = build.fmu_path("OperatorC")
    genuine = path.read_bytes()
    path.write_bytes(fmus["EnvironmentC"].read_bytes())  # another FMU under the genuine name
    assert build.is_stale("OperatorC")  # not the file that was built: removed
    build.ensure_built(["OperatorC"])
    assert path.read_bytes() != fmus["EnvironmentC"].read_bytes() and len(path.read_bytes()) == len(genuine)


def test_a_planted_native_library_is_refused_and_built_again(tmp_path):
    # in a process of its own: this one has the genuine library loaded
    code = ("import os, sys; from orchestrator.loops import native; path = native.ensure_built(); "
            "planted = path.with_name('planted'); planted.write_bytes(b'not a loop'); os.replace(planted, path); "
            "native._library.cache_clear(); why = native.unavailable(); "
            "sys.exit(f'not loaded: {why}' if why else 0 if b'not a loop' not in path.read_bytes() else 'planted kept')")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "is not the file that was built" in proc.stderr  # and it says so


def test_a_cache_folder_others_can_write_is_not_used(tmp_path, monkeypatch):
    open_folder = tmp_path / "shared"
    open_folder.mkdir()
    open_folder.chmod(0o777)
    monkeypatch.setenv(cache.VARIABLE, str(open_folder))
    with pytest.raises(cache.CacheError, match="writable by others"):
        build.resolve_model("OperatorC")
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "build", "OperatorC"], capture_output=True, text=True,
                          cwd=tmp_path, timeout=300)
    assert proc.returncode == 1 and "is writable by others (mode 777)" in proc.stderr and "Traceback" not in proc.stderr
    assert not any(open_folder.iterdir())  # nothing built into it


def test_a_task_fmu_already_on_a_worker_is_used_only_if_its_bytes_are_the_tasks(tmp_path):
    data = b"the genuine FMU"
    name = tasks.packed_name(Path("X.fmu"), tasks.digest(data))
    folder = tasks._worker_fmus({name: data})
    (folder / name).write_bytes(b"planted")
    assert (tasks._worker_fmus({name: data}) / name).read_bytes() == data
    assert folder.stat().st_mode & 0o077 == 0 and folder.is_relative_to(cache.root())


@pytest.mark.parametrize("factor, path", [
    ({"seeds": [1, 2**63]}, "$.sweep[0].seeds"),
    ({"seeds": 2, "base": 2**63 - 1}, "$.sweep[0].base"),
    ({"seeds": 2, "set": ["channel_ms"]}, "$.sweep[0].set"),
    ({"name": "s", "samples": 2, "distributions": {"channel_ms": {"uniform": [0.0, 1.0]}}},
     "$.sweep[0].distributions"),
], ids=["seed beyond 64 bits", "base beyond 64 bits", "seed on an instance", "sample on an instance"])
def test_seeds_and_samples_out_of_reach_are_refused_naming_the_path(tmp_path, factor, path):
    with pytest.raises(ScenarioError) as err:
        read_study(_study(tmp_path, {"base": BASE, "sweep": [factor]}))
    assert err.value.path == path


def test_a_study_starts_no_more_workers_than_it_has_variants(tmp_path, monkeypatch, fmus):
    from orchestrator import engine
    from orchestrator.study import run_study

    started = []

    class Inline:  # stands for the Dask engine: records its size, runs the tasks here
        def __init__(self, jobs, scheduler=None):
            started.append(jobs)

        def prestart(self):
            return self

        def close(self):
            pass

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def run(self, todo, report=None, stop=None):
            return [tasks.run_task(t) for t in todo]

    monkeypatch.setattr(engine, "Engine", Inline)
    file = _study(tmp_path, {"base": BASE, "experiment": {"stop": 0.05},
                             "sweep": [{"name": "loss", "set": ["channel_*.loss_rate"], "values": [0.0, 0.1]}]})
    results = run_study(load_study(file), tmp_path / "out", 8, {})
    assert started == [2] and all(r.error is None for r in results.values())


def test_a_loaded_study_is_packed_without_reading_its_fmus_again(monkeypatch, fmus):
    """load_study validates every variant; packing the study's tasks then reuses those
    systems (resolving, hashing and parsing FMUs per variant was a tenth of a short
    study's time), while a variant that is not the study's own is made afresh."""
    from dataclasses import replace

    from orchestrator import loops
    from orchestrator import study as study_module

    study = load_study(SCENARIOS / "network_sweep.json")
    made = []
    real = study_module.from_document
    monkeypatch.setattr(study_module, "from_document", lambda *a: made.append(a[0]) or real(*a))
    code, loop, files = tasks.code_digest(), loops.choose("python"), {}
    packed = [study_module.pack(study, v, {}, loop, code, files) for v in study.variants.values()]
    assert made == [] and len(packed) == len(study.variants) == 24
    first = next(iter(study.variants.values()))
    assert study_module.variant_system(study, first) is study.systems[first.name]
    other = replace(first, document={**first.document, "experiment": {**first.document["experiment"], "stop": 0.5}})
    assert study_module.variant_system(study, other).experiment.stop != study.systems[first.name].experiment.stop
    assert len(made) == 1


def test_results_are_written_back_in_order_and_a_failed_write_is_raised(tmp_path, caplog):
    """The study's writer thread: every result given is on disk, in the order given,
    when it is left; a write that failed raises there, unless the study is already
    stopping with an error of its own, which stays the error raised (the failed write
    logged)."""
    import hashlib

    from orchestrator.study_folder import DIGESTS, Writer

    out = tmp_path / "out"
    with Writer(out) as writer:
        for k in range(20):  # the same variant again and again: the last given is what stays
            writer.put(tasks.TaskResult("v", {"metrics.json": f"{k}".encode(), f"only{k}.txt": b"x"}))
        writer.put(tasks.TaskResult("w", {"metrics.json": b"{}"}))
    assert sorted(p.name for p in (out / "v").iterdir()) == sorted([DIGESTS, "metrics.json", "only19.txt"])
    assert (out / "v" / "metrics.json").read_bytes() == b"19"
    assert f"{hashlib.sha256(b'19').hexdigest()}  v/metrics.json" in (out / "v" / DIGESTS).read_text()
    assert (out / "w" / "metrics.json").read_bytes() == b"{}"
    blocked = tmp_path / "a file"
    blocked.write_text("")
    with pytest.raises(OSError):
        with Writer(blocked) as writer:
            writer.put(tasks.TaskResult("v", {"metrics.json": b"{}"}))
    with pytest.raises(KeyboardInterrupt):
        with Writer(blocked) as writer:
            writer.put(tasks.TaskResult("v", {"metrics.json": b"{}"}))
            raise KeyboardInterrupt
    assert "writing a result back failed" in caplog.text


def test_short_variants_go_in_batches_that_leave_every_worker_sixteen_or_more():
    import dask.config

    from orchestrator.engine import BATCHES, batch_size

    assert BATCHES == 16
    # up to 16 per worker, one variant a batch; beyond, batches of whole variants, 16 or more per worker
    assert [batch_size(n, 2) for n in (1, 24, 32, 63, 64, 258, 1000)] == [1, 1, 1, 1, 2, 8, 31]
    for n, workers in ((258, 2), (1000, 3), (97, 1), (5000, 7), (10**6, 4)):
        batches = -(-n // batch_size(n, workers))
        assert 16 * workers <= batches <= 32 * workers + 1, (n, workers, batches)
    assert batch_size(10, 0) == 1  # a cluster that has no workers yet
    with dask.config.set({"teleop-cosim.batches-per-worker": 1}):
        assert batch_size(4, 2) == 2 and batch_size(258, 2) == 129


@pytest.fixture
def servers():
    """Two TCP servers on 127.0.0.1: one that accepts and never answers, one that
    answers every connection with an HTTP reply; their ports."""
    import socket
    import threading

    made = []

    def serve(answer: bytes | None) -> int:
        sock = socket.socket()
        sock.bind(("127.0.0.1", 0))
        sock.listen(8)
        made.append(sock)

        def loop() -> None:
            while True:
                try:
                    conn, _ = sock.accept()
                except OSError:
                    return
                made.append(conn)
                if answer is not None:
                    conn.sendall(answer)
        threading.Thread(target=loop, daemon=True).start()
        return sock.getsockname()[1]
    yield serve(None), serve(b"HTTP/1.0 200 OK\r\nContent-Length: 5\r\n\r\nhello")
    for sock in made:
        sock.close()


@pytest.mark.parametrize("address, said", [
    ("silent", "did not answer within 2 s"), ("http", "answered, but not as a Dask scheduler"),
    ("nonsense", "scheduler address 'nonsense'"), ("tcp://", "scheduler address 'tcp://'"),
    ("http://127.0.0.1:80", "unknown address scheme 'http'")])
def test_a_scheduler_address_that_is_no_answering_scheduler_is_one_line_within_the_timeout(tmp_path, fmus, servers,
                                                                                           address, said):
    import time
    address = {"silent": f"tcp://127.0.0.1:{servers[0]}", "http": f"tcp://127.0.0.1:{servers[1]}"}.get(address, address)
    file = _study(tmp_path, {"base": BASE, "experiment": {"stop": 0.05},
                             "sweep": [{"name": "loss", "set": ["channel_*.loss_rate"], "values": [0.0, 0.1]}]})
    env = {**os.environ, "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "2s"}
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "compare", str(file), "--scheduler", address,
                           "--out", str(tmp_path / "out")], capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 1 and said in proc.stderr, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr
    assert time.monotonic() - start < 60


def test_sizes_a_command_takes_are_bounded_before_anything_is_made(tmp_path):
    from teleopmodels.network import MOST_PACKETS

    from orchestrator.cli import MOST_JOBS

    trace = subprocess.run([sys.executable, "-m", "orchestrator", "make-trace", str(tmp_path / "t.csv"),
                            "--duration", "1e9", "--period", "1e-9"], capture_output=True, text=True, timeout=60)
    assert trace.returncode == 2 and f"a trace holds 1 to {MOST_PACKETS}" in trace.stderr, trace.stderr
    assert not (tmp_path / "t.csv").exists()
    jobs = subprocess.run([sys.executable, "-m", "orchestrator", "compare", "paper", "--jobs", str(MOST_JOBS + 1)],
                          capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert jobs.returncode == 2 and f"--jobs: at most {MOST_JOBS}" in jobs.stderr, jobs.stderr
    runs = subprocess.run([sys.executable, "-m", "orchestrator", "bench", "paper", "--runs", "1000000"],
                          capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert runs.returncode == 2 and "--runs: at most 1000" in runs.stderr, runs.stderr


def test_a_trace_of_more_packets_than_a_trace_may_hold_is_refused(monkeypatch):
    from teleopmodels import network
    monkeypatch.setattr(network, "MOST_PACKETS", 3)
    rows = "send_time,delay\n" + "".join(f"{k * 0.001:.3f},0.1\n" for k in range(4))
    with pytest.raises(ValueError, match="t.csv: more than 3 packets"):
        network.Trace.parse(rows, "t.csv")
    assert len(network.Trace.parse(rows.rsplit("\n", 2)[0] + "\n", "t.csv").send_ns) == 3
