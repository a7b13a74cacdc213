"""The master algorithm: scenario errors, coupling order, events, repeatability, accuracy."""
from __future__ import annotations

import copy
import json
import subprocess
import sys

import numpy as np
import pytest

import reference
from conftest import PROJECT, SCENARIOS
from orchestrator.coupling import stages as coupling_order
from orchestrator.runner import load_system, run_scenario, simulate
from orchestrator.scenario import ScenarioError

PAPER = json.loads((SCENARIOS / "paper_1ms.json").read_text())


def _write(tmp_path, doc, name="s.json"):
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


def _broken(change):
    doc = copy.deepcopy(PAPER)
    change(doc)
    return doc


BAD = {
    "unknown instance": (lambda d: d["connections"].append(["nobody.q[1]", "master_ctrl.q[1]"]),
                         "$.connections[28][0]", "unknown instance 'nobody'"),
    "unknown variable": (lambda d: d["connections"].append(["master_plant.x[1]", "environment.q[1]"]),
                         "$.connections[28][0]", "has no variable 'x[1]'"),
    "wrong causality": (lambda d: d["connections"].append(["master_plant.tau[1]", "environment.q[1]"]),
                        "$.connections[28][0]", "is an input; a connection needs an output"),
    "input connected twice": (lambda d: d["connections"].append(["slave_plant.q[1]", "master_ctrl.q[1]"]),
                              "$.connections[28][1]", "already connected to 'master_plant.q[1]'"),
    "parameter that does not exist": (lambda d: d["instances"]["master_ctrl"]["parameters"].update({"gain": 1.0}),
                                      "$.instances.master_ctrl.parameters['gain']", "has no variable 'gain'"),
    "type mismatch": (lambda d: d["instances"]["master_plant"]["parameters"].update({"substeps": 1.5}),
                      "$.instances.master_plant.parameters['substeps']", "is Integer, got 1.5"),
    "schema violation": (lambda d: d["experiment"].update({"step": -1}),
                         "$.experiment.step", "less than or equal to the minimum"),
    "unknown model": (lambda d: d["instances"]["operator"].update({"fmu": "Nope"}),
                      "$.instances.operator.fmu", "neither a model of this project nor an .fmu file"),
    "slice lengths": (lambda d: d["connections"].append(["operator.F[1:2]", "slave_ctrl.q[1:1]"]),
                      "$.connections[28]", "has 2 elements"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_scenario_names_file_and_json_path(tmp_path, fmus, case):
    change, path, message = BAD[case]
    file = _write(tmp_path, _broken(change))
    with pytest.raises(ScenarioError) as err:
        load_system(file)
    assert err.value.file == str(file) and err.value.path == path
    assert message in err.value.message
    assert str(err.value).startswith(f"{file}: {path}: ")


def test_bad_scenario_exits_with_code_2_and_the_message(tmp_path, fmus):
    file = _write(tmp_path, _broken(BAD["unknown variable"][0]))
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(file)], capture_output=True, text=True, cwd=PROJECT)
    assert proc.returncode == 2
    assert "$.connections[28][0]" in proc.stderr and "s.json" in proc.stderr


def test_gauss_seidel_order_puts_feedthrough_fmus_after_their_sources(fmus):
    stages = coupling_order(load_system(SCENARIOS / "paper_1ms.json"))
    assert set(stages[0]) == {"operator", "master_plant", "slave_plant", "channel_ms", "channel_sm"}
    assert sorted(s[0] for s in stages[1:]) == ["environment", "master_ctrl", "slave_ctrl"]
    assert coupling_order(load_system(SCENARIOS / "paper_1ms.json", coupling="jacobi")) == [list(PAPER["instances"])]


def test_algebraic_loop_is_rejected(tmp_path, fmus):
    doc = {"instances": {"a": {"fmu": "Environment"}, "b": {"fmu": "Environment"}},
           "connections": [["a.F[1:2]", "b.q[1:2]"], ["b.F[1:2]", "a.q[1:2]"]],
           "experiment": {"stop": 0.01, "step": 0.001}}
    with pytest.raises(ScenarioError, match="algebraic loop"):
        coupling_order(load_system(_write(tmp_path, doc)))


def test_step_lands_exactly_on_announced_events(tmp_path, fmus):
    # Nominal grid of 4.5 ms from 9.9 s: neither 10 s nor 12 s nor the stop is on it.
    doc = {"instances": {"operator": {"fmu": "Operator"}, "arm": {"fmu": "TwoLinkArm"}},
           "connections": [["operator.F[1:2]", "arm.F[1:2]"]],
           "experiment": {"start": 9.9, "stop": 12.1, "step": 0.0045}}
    _, rec = simulate(load_system(_write(tmp_path, doc)))
    t, data = rec.table()
    fy = data[:, rec.columns.index("operator.F[2]")]
    for edge, before, after in ((10.0, 0.0, 30.0), (12.0, 30.0, 0.0)):
        k = int(np.nonzero(t == edge)[0][0])  # a communication point exactly on the edge
        assert fy[k - 1] == before and fy[k] == after
    ticks = np.round(t * 1e9).astype(np.int64)  # ns ticks, as the master keeps time
    off_grid = t[(ticks - 9_900_000_000) % 4_500_000 != 0]
    np.testing.assert_array_equal(off_grid, [10.0, 12.0, 12.1])  # the grid resumes after each event


def test_runs_are_bit_for_bit_repeatable(tmp_path, fmus):
    system = load_system(SCENARIOS / "paper_1ms.json", stop=0.5)
    run_scenario(system, tmp_path / "a", figures_on=False, quiet=True)
    run_scenario(load_system(SCENARIOS / "paper_1ms.json", stop=0.5), tmp_path / "b", figures_on=False, quiet=True)
    a, b = (tmp_path / "a" / "timeseries.csv").read_bytes(), (tmp_path / "b" / "timeseries.csv").read_bytes()
    assert len(a) > 10_000 and a == b
    header = a.split(b"\n", 1)[0].decode().split(",")
    assert header[0] == "time" and "master_ctrl.tau[1]" in header and len(header) == 1 + 63  # every Real output


def test_failure_names_instance_call_and_time_and_keeps_results(tmp_path, fmus):
    doc = copy.deepcopy(PAPER)
    doc["instances"]["master_ctrl"]["parameters"].update({"K1[1]": 1e12, "K1[2]": 1e12})
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(_write(tmp_path, doc)), "--out", str(out),
                           "--quiet"], capture_output=True, text=True, cwd=PROJECT)
    assert proc.returncode == 1
    assert "master_plant: fmi2DoStep(h = 0.001 s) returned fmi2" in proc.stderr and "at t = " in proc.stderr
    rows = (out / "timeseries.csv").read_text().splitlines()
    assert rows[0].startswith("time,") and len(rows) > 2  # what was recorded before the failure
    assert "state not finite" in (out / "run.log").read_text()  # the FMU's own message, forwarded


@pytest.mark.slow
def test_short_run_converges_to_the_monolithic_reference(fmus):
    # The co-simulation holds each torque over a communication step h; the reference
    # samples the same laws every 0.125 ms. The difference is the zero-order-hold
    # error, first order in h: measured 2.9e-3 rad at 2 ms and 0.94e-3 rad at 1 ms.
    T = 1.0
    ref = reference.simulate(T, 1.25e-4)
    errors = []
    for h in (0.002, 0.001):
        _, rec = simulate(load_system(SCENARIOS / "paper_1ms.json", stop=T, step=h))
        t, data = rec.table()
        q = data[:, [rec.columns.index(c) for c in ("master_plant.q[1]", "master_plant.q[2]",
                                                     "slave_plant.q[1]", "slave_plant.q[2]")]]
        r = np.column_stack([np.interp(t, ref["time"], ref[k][:, j]) for k in ("qm", "qs") for j in (0, 1)])
        errors.append(np.abs(q - r).max())
    assert errors[1] < 1.5e-3  # rad, at the paper's 1 ms
    assert errors[1] < 0.6 * errors[0]  # shrinks with the step (first order: 0.5)


def test_an_instant_announced_as_whole_nanoseconds_lands_on_that_tick():
    # n / 1e9 as a double is a hair above or below n ns; the step must end on tick n
    from teleopmodels.timebase import ticks_at_or_after
    rng = np.random.default_rng(4)
    for n in rng.integers(0, 60 * 10**9, 20000):
        assert ticks_at_or_after(int(n) / 1e9) == n
    assert ticks_at_or_after(0.0010000004) == 1_000_001  # between ticks: the next one
