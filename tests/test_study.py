"""Comparison studies: variant errors, the table recomputed from the time series,
independence from the number of processes, and PD1 under its stability condition."""
from __future__ import annotations

import copy
import csv
import json

import numpy as np
import pytest

from conftest import SCENARIOS
from orchestrator.cli import main
from orchestrator.runner import simulate
from orchestrator.scenario import with_overrides
from orchestrator.scenario import ScenarioError
from orchestrator.study import load_study, variant_system
from teleopmodels.delay import DelayModel
from teleopmodels.pd import p_damping_stable

COMPARE = json.loads((SCENARIOS / "paper_compare.json").read_text())
# an operator pulse early in a short run, so the force-window columns have samples
EARLY_PULSE = {"operator": {"parameters": {"start[1]": 0.3, "end[1]": 0.6, "Fy[1]": 30.0, "start[2]": 0.0, "end[2]": 0.0}}}


def _study(tmp_path, doc, name="study.json"):
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


def _short_study(tmp_path):
    doc = {"base": str(SCENARIOS / "paper_1ms.json"), "variants": {}, "figures": [
        {"file": "pd_master.png", "side": "master", "variants": ["proposed", "PD2"]}]}
    for name in ("proposed", "PD2"):
        doc["variants"][name] = {"instances": {**copy.deepcopy(COMPARE["variants"][name].get("instances", {})),
                                               **EARLY_PULSE}}
    return _study(tmp_path, doc)


BAD = {
    "unknown instance": (lambda d: d["variants"]["PD1"]["instances"].update({"nobody": {"fmu": "Operator"}}),
                         "$.variants.PD1.instances.nobody", "no instance 'nobody'"),
    "parameter the new FMU lacks": (
        lambda d: d["variants"]["PD1"]["instances"]["master_ctrl"]["parameters"].update({"lam[1]": 1.0}),
        "$.variants.PD1.instances.master_ctrl.parameters['lam[1]']", "has no variable 'lam[1]'"),
    "unknown variant in a figure": (lambda d: d["figures"][0]["variants"].append("PD3"),
                                    "$.figures[0].variants[4]", "no variant 'PD3'"),
    "schema": (lambda d: d["variants"]["PD1"].update({"colour": "red"}),
               "$.variants.PD1", "Additional properties"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_study_errors_name_the_study_file_and_the_variant(tmp_path, fmus, case):
    change, path, message = BAD[case]
    doc = copy.deepcopy(COMPARE)
    doc["base"] = str(SCENARIOS / "paper_1ms.json")
    change(doc)
    file = _study(tmp_path, doc)
    with pytest.raises(ScenarioError) as err:
        load_study(file)
    assert err.value.file == str(file)
    assert err.value.path == path
    assert message in err.value.message


def _columns(path, names):
    with open(path) as f:
        header = f.readline().strip().split(",")
    return np.loadtxt(path, delimiter=",", skiprows=1, usecols=[header.index(n) for n in names])


@pytest.mark.slow
def test_comparison_row_is_recomputed_from_the_time_series(tmp_path, fmus):
    out = tmp_path / "out"
    assert main(["compare", str(_short_study(tmp_path)), "--stop", "1.0", "--jobs", "2", "--out", str(out)]) == 0
    with open(out / "comparison.csv") as f:
        rows = {r["controller"]: r for r in csv.DictReader(f)}
    assert list(rows) == ["proposed", "PD2"]
    assert (out / "pd_master.png").stat().st_size > 0
    # PD2's row, from its timeseries.csv with plain numpy (no orchestrator code)
    names = ["time"] + [f"{c}.{s}[{j}]" for s in ("e", "tau") for c in ("master_ctrl", "slave_ctrl") for j in (1, 2)]
    d = _columns(out / "PD2" / "timeseries.csv", names)
    t, e, tau = d[:, 0], d[:, 1:5], d[:, 5:9]

    def rms(x, a, b):
        m = (t >= a) & (t <= b)
        return np.sqrt(np.mean([np.trapezoid(xi[m] ** 2, t[m]) / (t[m][-1] - t[m][0]) for xi in x.T]))

    pulse = (t >= 0.3) & (t <= 0.6)
    expect = {"rms_e_0-1": rms(e, 0, 1), "rms_e_0.3-0.6": rms(e, 0.3, 0.6), "peak_e_0.3-0.6": np.abs(e[pulse]).max(),
              "rms_tau": rms(tau, 0, 1), "tv_tau": np.abs(np.diff(tau, axis=0)).sum()}
    for key, value in expect.items():
        assert float(rows["PD2"][key]) == pytest.approx(value, rel=1e-12), key
    # PD2 has not brought every joint below 0.01 rad within 1 s; the proposed law has
    assert (np.abs(e) >= 0.01).any(axis=0).all() and np.abs(e).min(axis=0).max() >= 0.01
    assert rows["PD2"]["reaching_0.01"] == rows["PD2"]["settling_0.01"] == ""
    p = _columns(out / "proposed" / "timeseries.csv", names)
    first = max(p[np.argmax(np.abs(p[:, j]) < 0.01), 0] for j in range(1, 5))
    assert float(rows["proposed"]["reaching_0.01"]) == first


@pytest.mark.slow
def test_results_do_not_depend_on_the_number_of_processes(tmp_path, fmus):
    study = _short_study(tmp_path)
    for jobs in ("1", "2"):
        assert main(["compare", str(study), "--stop", "0.5", "--jobs", jobs, "--out", str(tmp_path / jobs)]) == 0
    for f in ("comparison.csv", "proposed/timeseries.csv", "PD2/timeseries.csv", "PD2/metrics.json"):
        one, two = (tmp_path / "1" / f).read_bytes(), (tmp_path / "2" / f).read_bytes()
        assert one == two, f  # metrics.json too: the wall time is in run.json


@pytest.mark.slow
def test_pd1_with_gains_that_satisfy_its_condition_keeps_errors_bounded(fmus):
    study = load_study(SCENARIOS / "paper_compare.json")
    system = with_overrides(variant_system(study, study.variants["PD1"]), stop=4.0)
    p = {name: {k: v[2] for k, v in system.instances[name].parameters.items()}
         for name in ("master_ctrl", "slave_ctrl", "channel_ms", "channel_sm")}
    bound = {c: DelayModel(int(p[c]["delay_kind"]), p[c]["d0"], tuple(p[c][f"a[{i}]"] for i in (1, 2, 3)),
                           tuple(p[c][f"w[{i}]"] for i in (1, 2, 3))).upper_bound() for c in ("channel_ms", "channel_sm")}
    for j in (1, 2):
        m, s = p["master_ctrl"], p["slave_ctrl"]
        assert p_damping_stable(m[f"K[{j}]"], m[f"B[{j}]"], bound["channel_sm"], s[f"K[{j}]"], s[f"B[{j}]"], bound["channel_ms"])
    _, rec = simulate(system)
    t, data = rec.table()
    col = {c: i for i, c in enumerate(rec.columns)}
    e = np.abs(data[:, [col[f"{c}.e[{j}]"] for c in ("master_ctrl", "slave_ctrl") for j in (1, 2)]])
    e0 = e[0].max()  # 0.15 rad: the initial offset of the master's joint 2
    assert np.isfinite(e).all()
    assert e.max() < 2 * e0
    assert e[t >= 3.5].max() < e0  # and it is on its way down


def test_a_variant_can_replace_experiment_entries(fmus):
    study = load_study(SCENARIOS / "packet_vs_continuous.json")
    plain, packets = (variant_system(study, study.variants[n]) for n in ("continuous", "packets"))
    assert plain.experiment.min_step == 1000 and packets.experiment.min_step == 1  # ticks: 1 us, 1 ns
    assert packets.experiment.stop == plain.experiment.stop


def test_a_study_can_record_less_than_its_base(tmp_path, fmus):
    doc = json.loads((SCENARIOS / "network_sweep.json").read_text())
    doc["base"] = str(SCENARIOS / "jitter.json")
    doc["sweep"] = [{"set": ["channel_*.loss_rate"], "values": [0.0], "names": ["proposed_j0_l0"]}]
    doc.pop("figures")
    study = load_study(_study(tmp_path, doc))
    system = variant_system(study, study.variants["proposed_j0_l0"])
    recorded = set(system.recording.columns)
    assert "master_ctrl.tau[1]" in recorded and "channel_ms.packets_lost" in recorded
    assert not any(r.startswith(("master_plant.", "operator.")) for r in recorded)


@pytest.mark.slow
def test_a_metric_figure_plots_the_columns_against_a_setting(tmp_path, fmus):
    doc = json.loads(_short_study(tmp_path).read_text())
    doc["variants"] = {"h2": {"experiment": {"step": 0.002}}, "h1": {"experiment": {"step": 0.001}}}
    doc["figures"] = []
    doc["metric_figures"] = [{"file": "against_step.png", "against": "experiment.step", "scale": 1000}]
    out = tmp_path / "out"
    assert main(["compare", str(_study(tmp_path, doc)), "--stop", "0.2", "--jobs", "1", "--out", str(out)]) == 0
    assert (out / "against_step.png").read_bytes().startswith(b"\x89PNG")
    doc["metric_figures"][0]["against"] = "experiment.coupling"  # not a number
    with pytest.raises(ScenarioError) as err:
        load_study(_study(tmp_path, doc, "bad.json"))
    assert err.value.path == "$.metric_figures[0].against" and "not a number in variant 'h2'" in err.value.message


def test_a_variant_with_a_base_of_its_own_is_that_scenario_with_its_changes(fmus):
    """passivity_compare.json: the wave variants are paper_wave.json (wired otherwise)
    with the treatment set; the study's other variants stay on paper.json."""
    study = load_study(SCENARIOS / "passivity_compare.json")
    tdpa, pd2 = study.variants["wave_tdpa"], study.variants["PD2"]
    assert tdpa.base == SCENARIOS / "paper_wave.json" and pd2.base is None
    system = variant_system(study, tdpa)
    assert system.instances["slave_ctrl"].md.coSimulation.modelIdentifier == "WaveController"
    assert system.instances["slave_ctrl"].value("treatment") == 2
    assert system.instances["slave_ctrl"].value("Kp[1]") == 300.0  # kept from paper_wave.json
    assert any(c.output == "w_out[1]" for c in system.connections)
    assert variant_system(study, pd2).instances["slave_ctrl"].md.coSimulation.modelIdentifier == "PdPlusDampingController"


def test_errors_in_a_variants_own_base_name_the_variant(tmp_path, fmus):
    doc = json.loads((SCENARIOS / "passivity_compare.json").read_text())
    for name in list(doc["variants"]):
        if "base" in doc["variants"][name]:
            doc["variants"][name]["base"] = str(SCENARIOS / doc["variants"][name]["base"])
    doc["base"] = str(SCENARIOS / "paper.json")
    doc["variants"]["wave"]["instances"]["slave_ctrl"]["parameters"] = {"lam[1]": 1.0}
    with pytest.raises(ScenarioError) as err:
        load_study(_study(tmp_path, doc))
    assert err.value.path == "$.variants.wave.instances.slave_ctrl.parameters['lam[1]']"


def test_an_energy_figure_overlays_the_variants_passivity_observers(tmp_path, fmus):
    doc = json.loads(_short_study(tmp_path).read_text())
    doc["figures"] = [{"file": "energy.png", "signal": "E_obs", "variants": ["proposed", "PD2"]}]
    out = tmp_path / "out"
    assert main(["compare", str(_study(tmp_path, doc)), "--stop", "0.3", "--jobs", "1", "--out", str(out)]) == 0
    assert (out / "energy.png").read_bytes().startswith(b"\x89PNG")
    rows = {r["controller"]: r for r in csv.DictReader(open(out / "comparison.csv"))}
    metrics = json.loads((out / "PD2" / "metrics.json").read_text())
    assert float(rows["PD2"]["obs_min"]) == metrics["energy"]["block"]["min"]
    doc["figures"] = [{"file": "e.png", "variants": ["proposed"]}]  # an error figure needs its side
    with pytest.raises(ScenarioError):
        load_study(_study(tmp_path, doc, "bad.json"))


def test_a_study_on_the_c_twins_gives_the_same_results_and_runs_the_twins(tmp_path, fmus):
    import pandas as pd

    from orchestrator import api
    from orchestrator.study import read_study

    study = tmp_path / "twins.json"
    doc = {"base": str(SCENARIOS / "jitter.json"), "experiment": {"stop": 0.6},
           "variants": {"gamma": {}, "pareto": {"instances": {"channel_ms": {"parameters": {
               "jitter_kind": "pareto", "jitter_shape": 2.5, "jitter_scale": 0.004}}}}}}
    study.write_text(json.dumps(doc))
    plain = api.compare(study, out=tmp_path / "plain")
    twins = api.compare(study, out=tmp_path / "twins", c_twins=True)
    pd.testing.assert_frame_equal(plain.drop(columns="folder"), twins.drop(columns="folder"))
    for name in doc["variants"]:
        a, b = ((tmp_path / side / name / "timeseries.csv").read_bytes() for side in ("plain", "twins"))
        assert a == b and a.count(b"\n") > 500
        ran = {i["fmu"] for i in json.loads((tmp_path / "twins" / name / "resolved.json").read_text())["instances"]
               .values()}
        assert {"TwoLinkArmC", "NtsmControllerC", "OperatorC", "EnvironmentC", "DelayChannelC"} <= {
            p.split("/")[-1].removesuffix(".fmu") for p in ran}, ran
    # the study's own entry says the same; the flag overrides it
    study.write_text(json.dumps({**doc, "c_twins": True}))
    assert read_study(study).variants["gamma"].document["instances"]["channel_ms"]["fmu"] == "DelayChannelC"
    assert read_study(study, False).variants["gamma"].document["instances"]["channel_ms"]["fmu"] == "DelayChannel"
