"""The declared analysis (issue 25): a system of FMUs that are not this project's
(tests/state_space.py: oscillators, carts and a PD law, all linear state-space C FMUs)
analysed by its declarations, checked against the closed loop's transfer function and
against the recorded steps; a study over them; the declarations' errors; and the
teleoperation preset against the same declarations written out."""
from __future__ import annotations

import copy
import csv
import json
from math import sin, sqrt

import numpy as np
import pytest

from conftest import SCENARIOS
from orchestrator import build
from orchestrator.runner import run_scenario
from orchestrator.scenario import ScenarioError, from_document
from orchestrator.study import load_study, run_study, write_tables
from state_space import AMPLITUDE, FRICTION, MASS, OMEGA, carts, leader, pd_law, scenario


@pytest.fixture(scope="module")
def foreign(tmp_path_factory):
    folder = tmp_path_factory.mktemp("foreign")
    return folder, {"leader": leader(folder), "carts": carts(folder), "pd": pd_law(folder)}


def _run(folder, doc, name="run"):
    file = folder / f"{name}.json"
    file.write_text(json.dumps(doc))
    return run_scenario(from_document(file, doc, lambda n: None), folder / name, quiet=True)


def _steady_rms(kp: float, kd: float, k: int, a: float, b: float) -> float:
    """RMS over [a, b] of the steady-state error x - x_leader of axis k: the leader's
    cosine through ``G(s) - 1``, ``G = kp / (m s^2 + (c + kd) s + kp)``."""
    w = OMEGA[k]
    h = kp / complex(kp - MASS * w * w, (FRICTION + kd) * w) - 1.0
    amp, phi = abs(h) * AMPLITUDE[k], np.angle(h)
    # mean of cos^2(w t + phi) over [a, b]
    mean = 0.5 + (sin(2 * (w * b + phi)) - sin(2 * (w * a + phi))) / (4 * w * (b - a))
    return amp * sqrt(mean)


def test_a_foreign_system_tracks_as_its_transfer_function_says(foreign, tmp_path):
    folder, fmus = foreign
    metrics, _ = _run(tmp_path, scenario(fmus))
    assert set(metrics["tracking"]["carts"]) == {"1", "2", "3"}
    for k in range(3):
        # the transient has died out by 3 s (poles at -5.1 +- 4.9j); the 1 ms hold adds ~0.1 %
        got = metrics["tracking"]["carts"][str(k + 1)]["rms_error"]["3-6"]
        assert got == pytest.approx(_steady_rms(100.0, 20.0, k, 3.0, 6.0), rel=5e-3)
    assert (tmp_path / "run" / "fig_tracking_carts.png").is_file() and (tmp_path / "run" / "fig_energy.png").is_file()


def test_the_ports_work_and_the_observer_are_the_recorded_steps(foreign, tmp_path):
    folder, fmus = foreign
    metrics, _ = _run(tmp_path, scenario(fmus))
    with open(tmp_path / "run" / "timeseries.csv") as f:
        rows = list(csv.DictReader(f))
    u = np.array([[float(r[f"pd.y[{k}]"]) for k in (1, 2, 3)] for r in rows])
    x = np.array([[float(r[f"follower.y[{k}]"]) for k in (1, 2, 3)] for r in rows])
    t = np.array([float(r["time"]) for r in rows])
    work = sum(float(u[i] @ (x[i + 1] - x[i])) for i in range(len(t) - 1))  # the held effort over each step
    assert metrics["ports"]["pd"]["work"] == pytest.approx(work, rel=1e-10, abs=1e-12)
    observer = -np.cumsum([0.0] + [float(u[i] @ (x[i + 1] - x[i])) for i in range(len(t) - 1)])
    block = metrics["blocks"]["controller"]
    assert block["final"] == pytest.approx(observer[-1], rel=1e-10, abs=1e-12)
    assert block["min"] == pytest.approx(observer.min(), rel=1e-10, abs=1e-12)
    assert block["min_time"] == t[int(np.argmin(observer))] and block["fields"] == {"pd": False}
    e = x - np.array([[float(r[f"leader.y[{k}]"]) for k in (1, 2, 3)] for r in rows])
    for k in range(3):  # the whole run's RMS error, by the trapezoid rule over the recorded steps
        rms = sqrt(np.trapezoid(e[:, k] ** 2, t) / (t[-1] - t[0]))
        assert metrics["tracking"]["carts"][str(k + 1)]["rms_error"]["0-6"] == pytest.approx(rms, rel=1e-12)
        effort = metrics["efforts"]["pd"][str(k + 1)]
        assert effort["peak"] == np.abs(u[:, k]).max()
        assert effort["total_variation"] == pytest.approx(np.abs(np.diff(u[:, k])).sum(), rel=1e-12)


def _gains(kp: float, kd: float = 20.0) -> dict:
    """The PD law's D matrix entries for the gains kp, kd."""
    out = {}
    for k in (1, 2, 3):
        out.update({f"D[{k},{k}]": kp, f"D[{k},{3 + k}]": -kp, f"D[{k},{6 + k}]": -kd})
    return out


def test_a_study_over_foreign_fmus_writes_its_comparison(foreign, tmp_path):
    folder, fmus = foreign
    doc = scenario(fmus)
    (tmp_path / "base.json").write_text(json.dumps(doc))
    bare = copy.deepcopy(doc)
    bare.pop("analysis")
    (tmp_path / "bare.json").write_text(json.dumps(bare))
    study = {"description": "PD gains on carts of another tool", "base": "base.json",
             "variants": {f"kp{kp:g}": {"label": f"kp = {kp:g}", "instances": {"pd": {"parameters": _gains(kp)}}}
                          for kp in (25.0, 100.0, 400.0)}}
    study["variants"]["bare"] = {"label": "no analysis", "base": "bare.json"}
    gains = ["kp25", "kp100", "kp400"]
    study["figures"] = [{"file": "fig_pd.png", "variants": gains, "side": "pd", "signal": "tau"},
                        {"file": "fig_obs.png", "variants": gains, "signal": "E_obs"},
                        {"file": "fig_bare.png", "variants": ["bare"], "side": "pd", "signal": "tau"}]
    (tmp_path / "study.json").write_text(json.dumps(study))
    loaded = load_study(tmp_path / "study.json")
    results = run_study(loaded, tmp_path / "out", jobs=1)
    rows, skipped = write_tables(loaded, tmp_path / "out", results)
    # the declared effort's overlay (three panels) and the block's observer; the bare base has no such series
    assert skipped == ["fig_bare.png"]
    assert (tmp_path / "out" / "fig_pd.png").is_file() and (tmp_path / "out" / "fig_obs.png").is_file()
    assert set(results["kp100"].series) == {"time", "pd.tau[1]", "pd.tau[2]", "pd.tau[3]"}
    with open(tmp_path / "out" / "comparison.csv") as f:
        table = {r["controller"]: r for r in csv.DictReader(f)}
    assert set(table) == {"kp = 25", "kp = 100", "kp = 400", "no analysis"}
    for label, r in table.items():
        assert r["status"] == "complete" and r["steps"] == "6000" and float(r["time_reached"]) == 6.0
    assert table["no analysis"]["carts: rms_error 3-6"] == ""  # nothing declared: missing, not 0
    rms = {kp: float(table[f"kp = {kp:g}"]["carts: rms_error 3-6"]) for kp in (25.0, 100.0, 400.0)}
    for kp, value in rms.items():  # the three axes together: sqrt of the mean square
        expected = sqrt(sum(_steady_rms(kp, 20.0, k, 3.0, 6.0) ** 2 for k in range(3)) / 3)
        assert value == pytest.approx(expected, rel=1e-2)
    assert rms[25.0] > rms[100.0] > rms[400.0]  # a stiffer law follows closer
    assert "carts: rms_error 3-6" in (tmp_path / "out" / "comparison.md").read_text()


@pytest.mark.parametrize("change, path, words", [
    (lambda a: a["tracking"]["carts"].update(follower="nobody.y[*]"), "$.analysis.tracking.carts.follower",
     "unknown instance 'nobody'"),
    (lambda a: a["tracking"]["carts"].update(follower="follower.q[*]"), "$.analysis.tracking.carts.follower",
     "has no 'q[1]'"),
    (lambda a: a["tracking"]["carts"].update(leader="leader.y[1]"), "$.analysis.tracking.carts.leader",
     "1 elements, but the follower has 3"),
    (lambda a: a["tracking"]["carts"].update(follower=["follower.u[1]"]), "$.analysis.tracking.carts.follower[0]",
     "no output 'u[1]'"),
    (lambda a: a["tracking"]["carts"].pop("leader"), "$.analysis.tracking.carts", "needs an error"),
    (lambda a: a["ports"]["pd"].update(position="follower.y[*]"), "$.analysis.ports.pd.position",
     "a position of 6 elements for an effort of 3"),
    (lambda a: a["blocks"]["controller"].update(ports=["pd", "wall"]), "$.analysis.blocks.controller.ports[1]",
     "unknown port 'wall'"),
    (lambda a: a.update(windows=[[4.0, 3.0]]), "$.analysis.windows[0]", "must start before it ends"),
    (lambda a: a.update(master={"plant": "follower", "controller": "pd", "channel": "pd"}), "$.analysis.tracking",
     "write either, not both"),
    (lambda a: a.update(contacts={"wall": {"port": "pd", "normal": [0, 1], "offset": 0.0}}),
     "$.analysis.contacts.wall.normal", "not a direction of the port's 3 position elements"),
])
def test_a_bad_declaration_names_its_json_path(foreign, tmp_path, change, path, words):
    folder, fmus = foreign
    doc = scenario(fmus)
    change(doc["analysis"])
    with pytest.raises(ScenarioError) as err:
        from_document(tmp_path / "s.json", doc, lambda n: None)
    assert err.value.path == path and words in err.value.message


def _written_out(doc: dict) -> dict:
    """wall_contact.json's roles as the declarations the preset expands them to."""
    tip = {"planar_tip": {"angles": "master_plant.q[*]", "lengths": ["master_plant.l1", "master_plant.l2"]}}
    slave_tip = {"planar_tip": {"angles": "slave_plant.q[*]", "lengths": ["slave_plant.l1", "slave_plant.l2"]}}
    gravity = {side: {"planar_gravity": {"coefficients": [f"{side}_ctrl.z_nom[4]", f"{side}_ctrl.z_nom[5]"],
                                         "g": f"{side}_ctrl.g"}} for side in ("master", "slave")}
    return {
        "windows": doc["analysis"]["windows"], "settle_threshold": doc["analysis"].get("settle_threshold", 0.01),
        "tracking": {side: {"error": f"{side}_ctrl.e[*]", "follower": f"{side}_plant.q[*]",
                            "rate": f"{side}_plant.dq[*]", "leader": f"{other}_plant.q[*]"}
                     for side, other in (("master", "slave"), ("slave", "master"))},
        "efforts": {side: f"{side}_ctrl.tau[*]" for side in ("master", "slave")},
        "states": {f"{side}.{name}": f"{side}_ctrl.{name}" for side in ("master", "slave")
                   for name in ("omega_hat", "W_norm")},
        "ports": {"operator": {"effort": "operator.F[*]", "position": tip},
                  "environment": {"effort": "environment.F[*]", "position": slave_tip},
                  "master_controller": {"effort": "master_ctrl.tau[*]", "position": "master_plant.q[*]"},
                  "slave_controller": {"effort": "slave_ctrl.tau[*]", "position": "slave_plant.q[*]"}},
        "blocks": {"communication": {"ports": ["master_controller", "slave_controller"],
                                     "fields": {f"{side}_controller": gravity[side] for side in ("master", "slave")}}},
        "contacts": {"wall": {"port": "environment", "normal": "environment.n[*]", "offset": "environment.c",
                              "operator": "operator", "position": {"planar_tip": {
                                  "angles": "slave_plant.q[*]", "lengths": ["environment.l1", "environment.l2"]}}}},
    }


@pytest.mark.slow
def test_the_preset_is_its_declarations_written_out(tmp_path, fmus):
    """wall_contact.json to 4 s with its roles, and with the declarations the preset
    expands them to written in the scenario: the same numbers, to the bit."""
    doc = json.loads((SCENARIOS / "wall_contact.json").read_text())
    doc["experiment"]["stop"] = 4.0
    for inst in doc["instances"].values():
        inst["fmu"] = str(build.fmu_path(inst["fmu"]))
    roles, _ = _run(tmp_path, doc, "roles")
    declared = copy.deepcopy(doc)
    declared["analysis"] = {**_written_out(doc), "events": roles["force_windows"]}
    mine, _ = _run(tmp_path, declared, "declared")
    for side in ("master", "slave"):
        for j in (1, 2):
            joint, tr, ef = (roles["sides"][side]["joints"][f"joint{j}"], mine["tracking"][side][str(j)],
                             mine["efforts"][side][str(j)])
            assert joint["rms_error"] == tr["rms_error"] and joint["settling_time"] == tr["settling_time"]
            assert joint["quiet"] == {w: {"rms_dq": q["rms_rate"], "peak_to_peak_q": q["peak_to_peak"]}
                                      for w, q in tr["quiet"].items()}
            assert (joint["rms_torque"], joint["torque_total_variation"]) == (ef["rms"], ef["total_variation"])
        assert roles["sides"][side]["final_omega_hat"] == mine["states"][f"{side}.omega_hat"]["final"]
    energy = roles["energy"]
    assert energy["operator"] == mine["ports"]["operator"]["work"]
    assert energy["environment"] == mine["ports"]["environment"]["work"]
    assert energy["block"]["min"] == mine["blocks"]["communication"]["min"]
    assert energy["block"]["final"] == mine["blocks"]["communication"]["final"]
    same = json.dumps  # NaN (a window without samples) is the same NaN in both
    assert same(roles["contact"]) == same(mine["contacts"]["wall"])
    assert same(roles["operator"]["windows"]) == same({w: {"mean_push": m["mean_effort"],
                                                           "mean_master_travel": m["mean_travel"]}
                                                       for w, m in mine["ports"]["operator"]["windows"].items()})
