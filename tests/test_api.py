"""The Python API: a run's table equals its CSV to the bit, nothing is written without
``out``, parameters and recording are the scenario's with the changes, a study comes
back as a DataFrame."""
from __future__ import annotations

import json

import numpy as np
import pytest

import orchestrator
from conftest import SCENARIOS


def test_a_runs_table_is_its_csv_to_the_bit_and_nothing_is_written_without_out(tmp_path, fmus, monkeypatch):
    written = orchestrator.run(SCENARIOS / "paper_1ms.json", stop=0.3, out=tmp_path / "out")
    header = (tmp_path / "out" / "timeseries.csv").read_text().splitlines()[0].split(",")
    csv = np.loadtxt(tmp_path / "out" / "timeseries.csv", delimiter=",", skiprows=1)  # Python's exact float parsing
    df = written.to_pandas()
    assert ["time", *df.columns] == header
    assert np.array_equal(df.index.to_numpy(), csv[:, 0]) and np.array_equal(df.to_numpy(), csv[:, 1:])  # to the bit
    assert written.metrics == json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert df.attrs["units"]["master_plant.q[1]"] == "rad" and written.provenance["status"] == "complete"
    (tmp_path / "empty").mkdir()
    monkeypatch.chdir(tmp_path / "empty")
    in_memory = orchestrator.run("paper_1ms", stop=0.3)  # a bundled scenario, by name
    assert list((tmp_path / "empty").iterdir()) == [] and in_memory.out is None
    assert np.array_equal(in_memory.values, written.values) and in_memory.metrics == written.metrics


def test_parameters_and_record_change_the_scenario_and_bad_names_are_refused(fmus):
    base = orchestrator.run(SCENARIOS / "paper_1ms.json", stop=0.2, record=["master_ctrl.tau*"])
    assert base.columns == ["master_ctrl.tau[1]", "master_ctrl.tau[2]"]
    stiffer = orchestrator.run(SCENARIOS / "paper_1ms.json", stop=0.2, record=["master_ctrl.tau*"],
                               parameters={"master_ctrl.K1[1]": 20.0})
    assert stiffer.values.shape == base.values.shape and not np.array_equal(stiffer.values[:, 0], base.values[:, 0])
    with pytest.raises(ValueError, match="names no instance.variable"):
        orchestrator.run(SCENARIOS / "paper_1ms.json", parameters={"nobody.x": 1.0})


def test_a_study_comes_back_as_a_dataframe_with_its_swept_values(tmp_path, fmus):
    study = tmp_path / "loss.json"
    study.write_text(json.dumps({"base": str(SCENARIOS / "jitter.json"), "experiment": {"stop": 0.1},
                                 "sweep": [{"name": "loss", "set": ["channel_*.loss_rate"], "values": [0.0, 0.2],
                                            "names": ["l0", "l20"]}]}))
    df = orchestrator.compare(study, out=tmp_path / "out")
    assert list(df["variant"]) == ["l0", "l20"] and list(df["loss"]) == ["l0", "l20"]
    assert "rms_tau" in df and all((tmp_path / "out" / v / "metrics.json").is_file() for v in df["variant"])
    assert df["folder"].tolist() == [str(tmp_path / "out" / v) for v in ("l0", "l20")] and df.attrs["failed"] == {}


def test_two_studies_on_one_cluster_give_what_each_gives_alone(tmp_path, fmus):
    study = tmp_path / "loss.json"
    study.write_text(json.dumps({"base": str(SCENARIOS / "jitter.json"), "experiment": {"stop": 0.1},
                                 "sweep": [{"name": "loss", "set": ["channel_*.loss_rate"], "values": [0.0, 0.2]}]}))
    alone = orchestrator.compare(study, out=tmp_path / "alone")
    with pytest.raises(ValueError, match="not started"):
        orchestrator.compare(study, cluster=orchestrator.cluster(2))
    with orchestrator.cluster(2) as c:
        workers = set(c.client.scheduler_info()["workers"])
        first = orchestrator.compare(study, out=tmp_path / "first", cluster=c)
        second = orchestrator.compare(study, out=tmp_path / "second", cluster=c, stop=0.05)
        assert set(c.client.scheduler_info()["workers"]) == workers  # the same workers, still there
        with pytest.raises(ValueError, match="not both"):
            orchestrator.compare(study, cluster=c, jobs=2)
    columns = [k for k in alone if k != "folder"]
    assert alone[columns].equals(first[columns]) and list(second["variant"]) == list(alone["variant"])
    for variant in alone["variant"]:
        csv = (tmp_path / "alone" / variant / "timeseries.csv").read_bytes()
        assert (tmp_path / "first" / variant / "timeseries.csv").read_bytes() == csv
        shorter = (tmp_path / "second" / variant / "timeseries.csv").read_bytes()
        assert len(shorter) < len(csv) and csv.startswith(shorter.split(b"\n")[0])  # its own stop, same columns


@pytest.mark.parametrize("loop", ["python", "native"])
def test_stepping_from_python_gives_the_runs_bytes(fmus, loop):
    ref = orchestrator.run(SCENARIOS / "paper_1ms.json", stop=0.3, loop=loop)
    with orchestrator.Simulation(SCENARIOS / "paper_1ms.json", stop=0.3, loop=loop) as sim:
        sim.initialize()
        sim.simulate_until(0.1)
        sim.step()
        assert sim.time == pytest.approx(0.101, abs=1e-12)
        sim.simulate_until(0.25)
        sim.simulate_until(0.3)
        assert sim.get("master_plant.q[1]") == ref.values[-1, ref.columns.index("master_plant.q[1]")]
        got = sim.result()
    assert np.array_equal(got.time, ref.time) and np.array_equal(got.values, ref.values)
    assert got.metrics == ref.metrics


def test_a_value_set_between_steps_changes_what_follows_and_a_connected_input_is_refused(fmus):
    doc = json.loads((SCENARIOS / "paper_1ms.json").read_text())
    doc["connections"] = [c for c in doc["connections"] if not c[1].startswith("master_plant.F")]
    free = orchestrator.run(doc, stop=0.2)
    with orchestrator.Simulation(doc, stop=0.2) as sim:
        sim.initialize()
        sim.simulate_until(0.1)
        with pytest.raises(ValueError, match="connected input"):
            sim.set("master_plant.tau[1]", 1.0)
        with pytest.raises(ValueError, match="fixed parameter"):
            sim.set("master_plant.l1", 2.0)
        sim.set("master_plant.F[2]", 40.0)  # an unconnected input: a push from 0.1 s on
        assert sim.get("master_plant.F[2]") == 40.0
        sim.simulate_until(0.2)
        pushed = sim.result()
    k = int(np.searchsorted(free.time, 0.1))
    assert np.array_equal(pushed.values[:k + 1], free.values[:k + 1])  # the same up to the push
    q2 = free.columns.index("master_plant.q[2]")
    assert not np.array_equal(pushed.values[k + 2:, q2], free.values[k + 2:, q2])  # and not after it


def test_save_and_restore_replay_to_the_same_bits(fmus):
    ref = orchestrator.run(SCENARIOS / "paper_1ms.json", stop=0.3)
    with orchestrator.Simulation(SCENARIOS / "paper_1ms.json", stop=0.3) as sim:
        sim.initialize()
        sim.simulate_until(0.1)
        saved = sim.save_state()
        sim.simulate_until(0.2)
        first = sim.get("slave_plant.q[2]"), sim.get("master_ctrl.omega_hat")
        sim.restore_state(saved)
        assert sim.time == pytest.approx(0.1, abs=1e-12)
        sim.simulate_until(0.2)
        assert (sim.get("slave_plant.q[2]"), sim.get("master_ctrl.omega_hat")) == first
        sim.restore_state(saved)  # a saved state serves more than once
        sim.simulate_until(0.3)
        replayed = sim.result()
    assert np.array_equal(replayed.time, ref.time) and np.array_equal(replayed.values, ref.values)
    assert replayed.metrics == ref.metrics
