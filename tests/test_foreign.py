"""The FMUs outside fmpy: SSP export and import, libcosim, the ecos host, an
fmucontainer container, and the C TwoLinkArm swapped in for the pythonfmu one.

Each foreign run is compared with this orchestrator in fixed-step Jacobi mode (the
scheme the other hosts use) on the first 5 s of the paper scenario. The hosts'
own logs round (ecos prints 6 decimals), so a ``Recorder`` FMU in the system
writes what it receives, exactly, at every step in every host.
"""
from __future__ import annotations

import copy
import json
import os
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu

from conftest import SCENARIOS, Single
from orchestrator import container, ssp
from orchestrator.runner import load_system, simulate
from orchestrator.scenario import ScenarioError, expand

SPAN, STEP = 5.0, 1e-3
PAPER = json.loads((SCENARIOS / "paper_1ms.json").read_text())
PROBED = ["master_plant.q[1:2]", "master_plant.dq[1:2]", "slave_plant.q[1:2]", "slave_plant.dq[1:2]",
          "master_ctrl.tau[1:2]", "slave_ctrl.tau[1:2]"]
TOLERANCE = 1e-9


def _probed_names() -> list[str]:
    return [name for ref in PROBED for name in expand(ref)]


@pytest.fixture(scope="module")
def probed(tmp_path_factory, fmus):
    """The paper system in Jacobi mode with a Recorder on 12 signals: its scenario,
    the exported .ssp and SSP folder, and this orchestrator's values at each step."""
    tmp = tmp_path_factory.mktemp("foreign")
    doc = copy.deepcopy(PAPER)
    doc["instances"]["probe"] = {"fmu": "Recorder", "parameters": {"file": "recording.csv"}}
    for k, ref in enumerate(PROBED):
        doc["connections"].append([ref, f"probe.x[{2 * k + 1}:{2 * k + 2}]"])
    doc["experiment"].update({"coupling": "jacobi", "stop": SPAN, "step": STEP})
    scenario = tmp / "probed.json"
    scenario.write_text(json.dumps(doc))
    system = load_system(scenario)
    archive, folder = ssp.export(system, tmp / "probed.ssp"), ssp.export(system, tmp / "probed_ssp")
    cwd = os.getcwd()
    os.chdir(tmp)  # the Recorder writes recording.csv here
    try:
        _, rec = simulate(system)
    finally:
        os.chdir(cwd)
    t, data = rec.table()
    ours = np.column_stack([t] + [data[:, rec.columns.index(n)] for n in _probed_names()])
    return {"scenario": scenario, "system": system, "ssp": archive, "folder": folder, "ours": ours, "tmp": tmp}


def _recording(path: Path) -> np.ndarray:
    return np.loadtxt(path, delimiter=",", skiprows=1)[:, :1 + len(_probed_names())]


POSITIONS, VELOCITIES, TORQUES = [0, 1, 4, 5], [2, 3, 6, 7], [8, 9, 10, 11]  # columns of PROBED


def _differences(foreign: np.ndarray, ours: np.ndarray, min_rows: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Per probed signal, the largest difference over the time points both have
    (matched on the 1 ms grid); the peak of each signal; the largest deviation of
    the foreign host's communication times from the exact grid (s)."""
    mine = {round(t / STEP): row for t, row in zip(ours[:, 0], ours[:, 1:])}
    pairs = [(row, mine[round(row[0] / STEP)]) for row in foreign if round(row[0] / STEP) in mine]
    assert len(pairs) >= min_rows
    theirs, reference = np.array([a[1:] for a, _ in pairs]), np.array([b for _, b in pairs])
    grid = np.array([abs(a[0] - round(a[0] / STEP) * STEP) for a, _ in pairs])
    return np.abs(theirs - reference).max(axis=0), np.abs(reference).max(axis=0), float(grid.max())


def _assert_same(diff: np.ndarray, peak: np.ndarray) -> None:
    """Joint positions and velocities within 1e-9 (rad, rad/s); torques within 1e-9 of
    their peak (they swing by hundreds of N m)."""
    assert diff[POSITIONS].max() < TOLERANCE, diff
    assert diff[VELOCITIES].max() < TOLERANCE, diff
    assert (diff[TORQUES] < TOLERANCE * peak[TORQUES]).all(), diff


def test_exported_ssp_is_schema_valid_and_reloads_to_the_same_run(probed, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # where the Recorder writes
    with zipfile.ZipFile(probed["ssp"]) as z:
        names = set(z.namelist())
        ssd = z.read(ssp.SSD_NAME)
    assert ssp.validate(ssd) == []
    assert {f"resources/{m}.fmu" for m in ("TwoLinkArm", "NtsmController", "DelayChannel", "Operator",
                                           "Environment", "Recorder")} <= names
    broken = ssd.replace(b'version="1.0" name="probed"', b'name="probed"', 1)
    assert any("version" in problem for problem in ssp.validate(broken))  # the validator does check
    for source in (probed["ssp"], probed["folder"]):
        system = load_system(source, stop=0.05)
        assert {(c.source, c.output, c.destination, c.input) for c in system.connections} == \
               {(c.source, c.output, c.destination, c.input) for c in probed["system"].connections}
        _, rec = simulate(system)
        _, data = rec.table()
        mine = probed["ours"][:len(data), 1:]
        assert np.array_equal(data[:, [rec.columns.index(n) for n in _probed_names()]], mine)


def test_an_ssd_without_our_annotation_needs_a_step(probed, tmp_path):
    folder = tmp_path / "plain"
    ssp.export(probed["system"], folder)
    ssd = folder / ssp.SSD_NAME
    text = ssd.read_text()
    start = text.index("<ssd:Annotations>")
    ssd.write_text(text[:start] + text[text.index("</ssd:Annotations>") + len("</ssd:Annotations>"):])
    with pytest.raises(ScenarioError) as err:
        load_system(folder)
    assert "give --step" in str(err.value)
    system = load_system(folder, step=STEP)
    assert system.experiment.step == 1_000_000 and system.experiment.coupling == "gauss-seidel"


_LIBCOSIM = """
import sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
log_output_level(CosimLogLevel.ERROR)
ex = CosimExecution.from_ssp_file(sys.argv[1], step_size=int(sys.argv[2]))
ex.simulate_until(target_time=int(sys.argv[3]))
del ex  # terminates the slaves: the Recorder writes its file
"""


@pytest.mark.interop
def test_libcosim_gives_the_same_trajectories(probed, tmp_path):
    try:
        import libcosimpy  # noqa: F401
    except ImportError as exc:
        pytest.skip(f"libcosimpy cannot be imported here: {exc}")
    proc = subprocess.run([sys.executable, "-c", _LIBCOSIM, str(probed["folder"]), str(round(STEP * 1e9)),
                           str(round(SPAN * 1e9))], cwd=tmp_path, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-3000:]
    diff, peak, off_grid = _differences(_recording(tmp_path / "recording.csv"), probed["ours"], round(SPAN / STEP) - 1)
    assert off_grid < 1e-15  # integer-nanosecond time: within an ulp of the grid
    _assert_same(diff, peak)


def _ecos() -> tuple[Path, dict]:
    """The ecos executable and its environment (libpython preloaded: a C++ host
    loading pythonfmu FMUs), or a skip with the reason."""
    try:
        import ecospy  # noqa: F401 - loads libecosc, which needs libtbb.so.12
    except (ImportError, OSError) as exc:
        pytest.skip(f"ecospy cannot be loaded here (apt-get install libtbb12): {exc}")
    exe = Path(ecospy.__file__).parent / "binaries" / "ecos"
    if not exe.is_file():
        pytest.skip(f"ecospy ships no ecos executable for this platform ({exe})")
    exe.chmod(exe.stat().st_mode | 0o111)
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("LDLIBRARY")
    return exe, {**os.environ, "LD_PRELOAD": str(libpython)}


@pytest.mark.interop
def test_ecos_host_gives_the_same_trajectories(probed, tmp_path):
    exe, env = _ecos()
    cmd = [str(exe), "simulate", "--path", str(probed["ssp"]), "--stopTime", repr(SPAN), "--stepSize", repr(STEP),
           "--parameterSet", ssp.PARAMETER_SET, "--noParallel", "--noCsv", "-l", "warn"]
    proc = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    diff, peak, off_grid = _differences(_recording(tmp_path / "recording.csv"), probed["ours"], round(SPAN / STEP) - 1)
    # ecos accumulates its time by floating addition: its communication points drift
    # off the exact grid (3.3e-13 s by 5 s), the time-varying plant and delays see
    # that, and the switching controllers amplify it in the velocities and torques
    # (measured: 3.8e-9 rad/s, 6.4e-7 N m). The trajectories still agree within 1e-9.
    assert off_grid > 0.0
    assert diff[POSITIONS].max() < TOLERANCE, diff


@pytest.mark.interop
def test_fmucontainer_packs_the_system_into_one_fmu_with_the_same_result(probed, tmp_path):
    system = load_system(SCENARIOS / "paper_1ms.json", stop=SPAN, coupling="jacobi")
    fmu = container.build(system, tmp_path / "paper.fmu")
    names = _probed_names()
    result = simulate_fmu(str(fmu), stop_time=SPAN, step_size=STEP, output_interval=STEP, output=names)
    rows = np.column_stack([result["time"]] + [result[n] for n in names])
    diff, peak, _ = _differences(rows, probed["ours"], round(SPAN / STEP))
    _assert_same(diff, peak)


#: Each C twin, the pythonfmu FMU it swaps in for, and the paper's instances of it.
TWINS = {"TwoLinkArmC": ("TwoLinkArm", ("master_plant", "slave_plant")), "OperatorC": ("Operator", ("operator",)),
         "EnvironmentC": ("Environment", ("environment",)), "DelayChannelC": ("DelayChannel", ("channel_ms", "channel_sm")),
         "NtsmControllerC": ("NtsmController", ("master_ctrl", "slave_ctrl"))}


@pytest.mark.parametrize("twin", sorted(TWINS))
def test_each_c_twin_swaps_in_by_changing_one_line_and_gives_the_same_bits(fmus, tmp_path, twin):
    original, instances = TWINS[twin]
    python_md, c_md = (read_model_description(str(fmus[m])) for m in (original, twin))
    assert c_md.coSimulation.needsExecutionTool is False

    def start(v):
        if v.start is None or v.type == "String":
            return v.start
        return str(v.start).lower() if v.type == "Boolean" else float(v.start)

    def declared(v):  # an Enumeration's type, with its items
        t = v.declaredType
        return t and (t.name, t.description, tuple((i.name, i.value, i.description) for i in t.items))

    def interface(md):  # value references may differ: a host connects by name
        return {v.name: (v.type, v.causality, v.variability, v.unit, start(v), declared(v)) for v in md.modelVariables}
    assert interface(c_md) == interface(python_md)
    original_doc = copy.deepcopy(PAPER)
    if twin == "EnvironmentC":  # a wall the slave presses into, so that the force is not zero
        original_doc["instances"]["environment"]["parameters"] = {"wall": True, "n[1]": 1.0, "n[2]": 0.0, "c": 1.6}
    doc = copy.deepcopy(original_doc)
    for name in instances:
        doc["instances"][name]["fmu"] = twin
    swapped, base = tmp_path / "swapped.json", tmp_path / "base.json"
    swapped.write_text(json.dumps(doc))
    base.write_text(json.dumps(original_doc))
    runs = [simulate(load_system(f, stop=SPAN))[1] for f in (base, swapped)]
    (_, a), (_, b) = (r.table() for r in runs)
    assert runs[0].columns == runs[1].columns and np.array_equal(a, b)  # bit for bit, inf included
    if twin == "EnvironmentC":
        assert np.abs(a[:, runs[0].columns.index("environment.F[1]")]).max() > 1.0  # the wall did push


def test_the_export_commands_write_what_run_reads(tmp_path, fmus, monkeypatch):
    from orchestrator.cli import main
    from teleopmodels.network import TRACES
    monkeypatch.chdir(tmp_path)
    assert main(["export-ssp", str(SCENARIOS / "paper_1ms.json"), "paper.ssp"]) == 0
    assert main(["run", "paper.ssp", "--stop", "0.02", "--quiet", "--no-figures", "--out", "from_ssp"]) == 0
    assert main(["run", str(SCENARIOS / "paper_1ms.json"), "--stop", "0.02", "--quiet", "--no-figures", "--out", "from_json"]) == 0
    assert (tmp_path / "from_ssp" / "timeseries.csv").read_bytes() == (tmp_path / "from_json" / "timeseries.csv").read_bytes()
    assert main(["make-trace", "trace.csv"]) == 0
    assert (tmp_path / "trace.csv").read_bytes() == (TRACES / "wan_30s.csv").read_bytes()
    assert main(["run", "missing.ssp"]) == 2  # a scenario error: the file is named


def test_the_c_environment_pushes_like_the_python_one_at_any_normal(fmus):
    """Single FMUs, an oblique wall, joint states all around it: the same bits."""
    import random
    rng = random.Random(7)
    for normal in ((0.6, 0.8), (-0.3, 1.7), (1.0, -2.5)):
        params = {"wall": True, "n[1]": normal[0], "n[2]": normal[1], "c": 0.2, "k": 1234.5, "b": 6.7}
        python, c = Single(fmus["Environment"], params), Single(fmus["EnvironmentC"], params)
        for single in (python, c):
            single.start()
        pushed = 0
        for k in range(1, 301):
            state = {"q[1]": rng.uniform(-3, 3), "q[2]": rng.uniform(-3, 3), "dq[1]": rng.uniform(-2, 2),
                     "dq[2]": rng.uniform(-2, 2)}
            for single in (python, c):
                single.set_many(state)
                single.step_to(k * 1e-3)
            a, b = python.get("F[1]", "F[2]"), c.get("F[1]", "F[2]")
            assert a == b, (normal, state)
            pushed += a != [0.0, 0.0]
        assert pushed > 30  # the wall was met, not only free space
        for single in (python, c):
            single.close()


CONTROLLER_OUTPUTS = ("tau[1]", "tau[2]", "e[1]", "e[2]", "s[1]", "s[2]", "W_norm", "omega_hat", "next_event_time")


@pytest.mark.parametrize("source", [0, 1, 2, 3])
def test_the_c_controller_computes_like_the_python_one_in_every_mode(fmus, source):
    """Single FMUs under random inputs with a varying delay, each acceleration source,
    a 3 ms sample period over 1 ms steps, initialization mode included: the same bits."""
    import random
    rng = random.Random(source)
    params = {"ddqr_source": source, "ddqr_filter": 0.02, "sample_period": 0.003, "rbf_nodes": 5, "rbf_c0": -1.0,
              "delta": 0.01 * (source == 3), "lam[1]": 8.5, "r1": 1.3, "r2": 0.5, "Gamma": 15.8, "mu": 0.2}
    python, c = Single(fmus["NtsmController"], params), Single(fmus["NtsmControllerC"], params)

    def inputs() -> dict[str, float]:
        names = [f"{n}[{j}]" for n in ("q", "dq", "qr", "dqr", "ddqr") for j in (1, 2)]
        values = {n: rng.uniform(-1.5, 1.5) for n in names}
        values.update({"delay": rng.uniform(0.05, 0.3), "delay_rate": rng.uniform(-0.5, 0.5),
                       "delay_accel": rng.uniform(-3, 3)})
        return values

    start = inputs()
    for single in (python, c):
        single.set_many(start)
    assert python.get(*CONTROLLER_OUTPUTS) == c.get(*CONTROLLER_OUTPUTS)  # in initialization mode
    for single in (python, c):
        single.start()
    for k in range(1, 401):
        state = inputs()
        for single in (python, c):
            single.set_many(state)
            single.step_to(k * 1e-3)
        a, b = python.get(*CONTROLLER_OUTPUTS), c.get(*CONTROLLER_OUTPUTS)
        assert a == b, (source, k)
    assert b[6] > 0.0 and b[7] > 0.0 and np.isfinite(b[8])  # W_hat and omega_hat adapted; samples announced
    for single in (python, c):
        single.close()


_REFUSALS = """
import json, os, sys
sys.path.insert(0, sys.argv[2])
from conftest import Single
from orchestrator.slave import SlaveError
refused = []
for bad in json.loads(sys.argv[3]):
    try:
        Single(sys.argv[1], bad).start()
        refused.append(False)
    except SlaveError as exc:
        refused.append("fmi2ExitInitializationMode" in str(exc))
print(json.dumps(refused), flush=True)
os._exit(0)  # a pythonfmu FMU left after fmi2Fatal can abort the interpreter's exit (pythonfmu 0.7.0)
"""

BAD_CONTROLLER_PARAMETERS = [{"sigma": 0.0}, {"r1": 2.0}, {"rbf_nodes": 0}, {"ddqr_source": 7}, {"K2[2]": -1.0},
                             {"ddqr_source": 1, "ddqr_filter": 0.0}, {"sample_period": -1e-3}, {}]


@pytest.mark.parametrize("model", ["NtsmController", "NtsmControllerC"])
def test_the_c_controller_refuses_what_the_python_one_refuses(fmus, model):
    # in a process of its own: refused pythonfmu instances are never freed (see slave.py)
    proc = subprocess.run([sys.executable, "-c", _REFUSALS, str(fmus[model]), str(Path(__file__).parent),
                           json.dumps(BAD_CONTROLLER_PARAMETERS)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert json.loads(proc.stdout.splitlines()[-1]) == [True] * 7 + [False]  # the defaults start
