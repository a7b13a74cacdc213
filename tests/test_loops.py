"""The two stepping loops: the same bytes, the same failures, the fallback."""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from orchestrator import loops
from orchestrator.algorithm import MasterAlgorithm, RunInterrupted
from orchestrator.build import BuildError
from orchestrator.loops import native
from orchestrator.observers.recorder import Recorder
from orchestrator.runner import columns, load_system, run_scenario
from orchestrator.writers import Column, parquet_writer
from orchestrator.writers.memory import Table
from orchestrator.scenario import with_overrides
from orchestrator.study import load_study, variant_system
from teleopmodels.timebase import ticks_at_or_after

from probe import build_probe

PROJECT = Path(__file__).resolve().parent.parent
SCENARIOS = PROJECT / "scenarios"


def _both(system, tmp_path: Path) -> dict[str, dict[str, bytes]]:
    """The result files of ``system`` run by each loop."""
    out = {}
    for loop in ("python", "native"):
        run_scenario(system, tmp_path / loop, figures_on=False, quiet=True, loop=loop)
        out[loop] = {f.name: f.read_bytes() for f in (tmp_path / loop).iterdir()
                     if f.name.startswith(("timeseries", "metrics"))}
    assert json.loads((tmp_path / "native" / "run.json").read_text())["loop"] == "native"
    return out


@pytest.mark.parametrize("case", ["paper", "packet", "jacobi", "formats"])
def test_both_loops_write_the_same_bytes(case, tmp_path, fmus, monkeypatch):
    if case == "paper":  # the converged step: 5000 steps of 0.2 ms, recorded at 1 ms
        system = load_system(SCENARIOS / "paper.json", stop=1.0)
    elif case == "packet":  # a variable step to every packet delivery
        system = load_system(SCENARIOS / "jitter.json", stop=1.0)
    elif case == "jacobi":
        system = load_system(SCENARIOS / "paper_1ms.json", stop=2.0, coupling="jacobi")
    else:  # every format; Parquet in several row groups
        monkeypatch.setattr(parquet_writer, "ROW_GROUP", 1000)
        system = load_system(SCENARIOS / "paper_1ms.json", stop=2.5, formats=["csv", "parquet", "mat"])
    out = _both(system, tmp_path)
    assert out["python"] == out["native"] and len(out["native"]["timeseries.csv"]) > 30_000
    if case == "formats":
        import pyarrow.parquet as pq
        assert pq.ParquetFile(tmp_path / "native" / "timeseries.parquet").metadata.num_row_groups == 3


def test_the_packet_run_does_step_to_deliveries(tmp_path, fmus):
    # the byte-identity above means something only if events shorten steps there
    system = load_system(SCENARIOS / "jitter.json", stop=0.5)
    table = Table()  # every communication point
    recorder = Recorder(columns(system, ["master_plant.q[1]"]), [table], system.experiment.start,
                        system.experiment.stop)
    stats = MasterAlgorithm(system, [recorder], loop="native").run()
    t, _ = table.table()
    assert stats.steps > 0.5 / 0.0002 + 100 and len(t) == stats.steps + 1
    assert np.any(np.abs(np.round(t / 0.0002) * 0.0002 - t) > 1e-9)  # off the nominal grid


@pytest.mark.slow
def test_every_study_variant_of_the_sweep_agrees(tmp_path, fmus):
    study = load_study(SCENARIOS / "packet_vs_continuous.json")
    for name, variant in study.variants.items():
        system = variant_system(study, variant)
        out = _both(with_overrides(system, stop=0.3), tmp_path / name)
        assert out["python"] == out["native"], name


def test_typed_values_and_a_models_own_end_in_both_loops(tmp_path):
    fmu = str(build_probe(tmp_path))
    doc = {"instances": {"a": {"fmu": fmu, "parameters": {"end_time": 0.55, "offset": 3, "invert": True}},
                         "c": {"fmu": fmu}},
           "connections": [["a.y_enum", "c.e_in"], ["a.y_bool", "c.b_in"], ["a.y_int", "c.k_in"],
                           ["a.count", "c.u", {"convert": True}]],
           "experiment": {"stop": 1.0, "step": 0.1}, "recording": {"formats": ["csv"]}}
    file = tmp_path / "s.json"
    file.write_text(json.dumps(doc))
    seen = {}
    for loop in ("python", "native"):
        out = tmp_path / loop
        proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(file), "--out", str(out), "--quiet",
                               "--loop", loop], cwd=PROJECT, capture_output=True, text=True, timeout=120)
        assert proc.returncode == 0, proc.stderr
        assert "a ended its simulation (fmi2Terminated) at t = 0.55 s" in " ".join(proc.stderr.split())
        run = json.loads((out / "run.json").read_text())
        assert run["status"] == "terminated" and run["steps"] == 5 and run["loop"] == loop
        seen[loop] = (out / "timeseries.csv").read_bytes()
    assert seen["python"] == seen["native"]
    rows = [line.split(",") for line in seen["native"].decode().splitlines()]
    column = {name: k for k, name in enumerate(rows[0])}
    assert [r[column["c.y_int"]] for r in rows[1:]] != [r[column["a.y_int"]] for r in rows[1:]]  # c sees a's
    assert {r[column["c.even"]] for r in rows[1:]} == {"0", "1"}  # Booleans, as whole numbers


def _failed_run(loop: str, tmp_path: Path) -> str:
    """A run whose arm fails on a huge torque, stepped by ``loop``: its error line. The
    arms are the C twins: a pythonfmu FMU that fails is left unfreed, and pythonfmu
    0.7.0 then sometimes aborts the process at exit (FMI-NOTES), which would hide
    what is tested here."""
    doc = json.loads((SCENARIOS / "paper_1ms.json").read_text())
    doc["instances"]["master_ctrl"]["parameters"].update({"K1[1]": 1e12, "K1[2]": 1e12})
    for arm in ("master_plant", "slave_plant"):
        doc["instances"][arm]["fmu"] = "TwoLinkArmC"
    tmp_path.mkdir(parents=True, exist_ok=True)
    file = tmp_path / "bad.json"
    file.write_text(json.dumps(doc))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(file), "--out", str(out), "--quiet",
                           "--loop", loop], capture_output=True, text=True, cwd=PROJECT, timeout=300)
    assert proc.returncode == 1
    err = " ".join(proc.stderr.split())
    assert "master_plant: fmi2DoStep(h = 0.001 s) returned fmi2Error at t = " in err, err
    run = json.loads((out / "run.json").read_text())
    assert run["status"] == "failed" and run["steps"] > 0
    assert "state not finite" in (out / "run.log").read_text()  # the FMU's own message, forwarded
    assert len((out / "timeseries.csv").read_text().splitlines()) == 2 + run["steps"]  # header, start, each step
    return err.split("error: ")[-1].split(" warning: ")[0]  # not a crash at exit after it (supervisor)


def test_both_loops_fail_naming_the_same_instance_call_and_time(tmp_path, fmus):
    errors = {loop: _failed_run(loop, tmp_path / loop) for loop in ("python", "native")}
    assert errors["python"] == errors["native"]


class _StopAt:
    """An observer that asks the algorithm to stop once it has seen ``ticks``."""

    needs = ()

    def __init__(self, ticks: int) -> None:
        self.algorithm, self._ticks, self.seen = None, ticks, 0

    def on_start(self, index, ticks, values) -> None:
        pass

    def on_steps(self, ticks, rows) -> None:
        self.seen = int(ticks[-1])
        if self.seen >= self._ticks:
            self.algorithm.request_stop(15)

    def on_end(self, error) -> None:
        pass


def test_a_stop_request_ends_the_native_loop(fmus):
    system = load_system(SCENARIOS / "paper_1ms.json", stop=20.0)
    stop = _StopAt(1_000_000_000)
    algorithm = MasterAlgorithm(system, [stop], loop="native")
    stop.algorithm = algorithm
    with pytest.raises(RunInterrupted) as raised:
        algorithm.run()
    assert raised.value.signal == 15 and algorithm.ticks == stop.seen < system.experiment.stop


def test_announced_instants_become_the_same_ticks_in_c():
    rng = np.random.default_rng(11)
    whole = rng.integers(0, 10**12, 5000) / 1e9  # announced as whole nanoseconds
    anywhere = rng.uniform(-5, 1e3, 5000)
    halves = (rng.integers(0, 10**9, 2000) + 0.5) / 1e9  # near a half tick
    near = (rng.integers(0, 10**9, 2000) + rng.choice([1e-3, -1e-3, 0.99e-3, 1.01e-3], 2000)) / 1e9
    special = [0.0, -0.0, 1e-300, 5e-324, -1e-12, 1.5e-9, 2.5e-9, 1e6, 1e30, -1e30, 9.2e9]
    far = 1 << 62  # beyond any stop time (146 years): the C loop saturates there
    for s in [*whole, *anywhere, *halves, *near, *special]:
        assert native.at_or_after(float(s)) == max(min(ticks_at_or_after(float(s)), far), -far), s
    for s in (np.inf, -np.inf, np.nan):
        assert native.at_or_after(s) is None
    assert native.at_or_after(1e300) == far and native.at_or_after(4.6e9) == ticks_at_or_after(4.6e9) < far


def test_without_a_compiler_auto_falls_back_to_python(tmp_path, monkeypatch, caplog):
    monkeypatch.setattr(native, "FOLDER", tmp_path / "native")  # nothing built there
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    native._library.cache_clear()
    try:
        assert native.unavailable() is not None
        with caplog.at_level("INFO", logger="orchestrator"):
            assert loops.choose("auto") == "python"
        assert "the native loop is not available" in caplog.text
        with pytest.raises(BuildError, match="the native loop is not available"):
            loops.choose("native")
        assert loops.choose("python") == "python"
    finally:
        native._library.cache_clear()
    assert not list((tmp_path / "native").glob("*.so"))  # no half-built library left


def test_a_run_without_a_compiler_steps_in_python(tmp_path, monkeypatch, fmus):
    # the quick start with no compiler: the run completes, stepped in Python
    monkeypatch.setattr(native, "FOLDER", tmp_path / "native")
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    native._library.cache_clear()
    try:
        system = load_system(SCENARIOS / "paper_1ms.json", stop=0.2)
        run_scenario(system, tmp_path / "out", figures_on=False, quiet=True)
    finally:
        native._library.cache_clear()
    assert json.loads((tmp_path / "out" / "run.json").read_text())["loop"] == "python"


def test_bench_times_both_loops_and_libcosim_side_by_side(fmus):
    try:
        import libcosimpy  # noqa: F401
        peer = ["--libcosim"]
    except ImportError:  # the interop extra is missing: the loops alone
        peer = []
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "bench", str(SCENARIOS / "paper_native.json"),
                           "--stop", "0.1", "--runs", "1", "--coupling", "jacobi", *peer],
                          cwd=PROJECT, capture_output=True, text=True, timeout=300, env={**os.environ, "COLUMNS": "200"})
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "python loop" in out and "native loop" in out, out
    for row in ("real-time factor of stepping", "inside master_ctrl", "loop and observers per step"):
        assert row in out
    assert "native / python loop:" in out
    if peer:
        assert "libcosim" in out and "native loop / libcosim:" in out


def test_bench_times_the_c_twins_beside_the_pythonfmu_fmus(fmus):
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "bench", str(SCENARIOS / "wall_contact_wave.json"),
                           "--stop", "0.05", "--runs", "1", "--loop", "python", "--c-twins"],
                          cwd=PROJECT, capture_output=True, text=True, timeout=300, env={**os.environ, "COLUMNS": "200"})
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "python loop, C twins" in out and "inside operator" in out, out
    assert "C twins / pythonfmu FMUs, python loop:" in out


def test_the_native_paper_scenario_is_the_paper_scenario_to_the_bit(tmp_path, fmus):
    runs = {}
    for name in ("paper", "paper_native"):
        system = load_system(SCENARIOS / f"{name}.json", stop=0.5)
        run_scenario(system, tmp_path / name, figures_on=False, quiet=True)
        runs[name] = [(tmp_path / name / f).read_bytes() for f in ("timeseries.csv", "metrics.json")]
    assert runs["paper"] == runs["paper_native"]
    fmu_names = {i.fmu.stem for i in load_system(SCENARIOS / "paper_native.json").instances.values()}
    assert fmu_names == {"TwoLinkArmC", "NtsmControllerC", "DelayChannelC", "OperatorC", "EnvironmentC"}


def test_the_build_command_builds_the_loop_or_says_why_not(tmp_path, monkeypatch):
    import io
    from rich.console import Console
    from orchestrator.cli import _build_native_loop
    monkeypatch.setattr(native, "FOLDER", tmp_path / "native")
    native._library.cache_clear()
    try:
        said = io.StringIO()
        _build_native_loop(False, Console(file=said, width=400))
        assert native.library_path().is_file() and str(native.library_path()) in said.getvalue()
        monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
        said = io.StringIO()
        _build_native_loop(True, Console(file=said, width=400))  # --force: compiled again, which fails here
        assert "native loop not built (runs will step in Python)" in said.getvalue()
        assert not native.library_path().exists()
    finally:
        native._library.cache_clear()


def test_run_log_names_the_loop_and_why_python(tmp_path, monkeypatch, fmus):
    system = load_system(SCENARIOS / "paper_1ms.json", stop=0.05)
    run_scenario(system, tmp_path / "native", figures_on=False, quiet=True)
    assert "stepping loop: native" in (tmp_path / "native" / "run.log").read_text()
    monkeypatch.setattr(native, "FOLDER", tmp_path / "lib")
    monkeypatch.setenv("CC", str(tmp_path / "no-such-cc"))
    native._library.cache_clear()
    try:
        run_scenario(system, tmp_path / "python", figures_on=False, quiet=True)
    finally:
        native._library.cache_clear()
    log = (tmp_path / "python" / "run.log").read_text()
    assert "stepping loop: python (the native loop is not available: " in log and "no-such-cc" in log


def test_the_recorder_keeps_the_point_a_stopped_run_ended_at():
    """With an interval, the first point of each interval and the last point of the
    run: the stop time, or where a stopped run ended (its replay to there ends alike)."""
    for last, recorded in ((15, [0, 12, 15]), (12, [0, 12])):
        table = Table()
        recorder = Recorder([Column("a.y", "", "", "output")], [table], 0, 1000, interval=10)
        recorder.on_start({"a.y": 0}, 0, np.zeros(1))
        ticks = np.arange(3, last + 1, 3, dtype=np.int64)
        recorder.on_steps(ticks, ticks[:, np.newaxis].astype(float))
        recorder.on_end(RuntimeError("stopped"))
        t, values = table.table()
        assert np.round(t * 1e9).astype(int).tolist() == recorded and values[:, 0].tolist() == recorded
