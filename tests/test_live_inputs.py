"""Live inputs: unconnected inputs set between steps from a source, at communication
points, recorded in inputs.csv, and replayed by replay.json to the bit."""
from __future__ import annotations

import json
import threading
import time

import numpy as np
import pytest

import orchestrator
from conftest import SCENARIOS
from orchestrator import loops
from orchestrator.live_inputs import LiveInputs, ScriptedInputs
from orchestrator.loops.pacing import Pace
from orchestrator.runner import load_system, run_scenario
from orchestrator.scenario import ScenarioError, from_document

LOOPS = ["python", "native"]


def _unpushed(tmp_path):
    """paper_1ms with the master's operator force unconnected: a person's to give."""
    doc = json.loads((SCENARIOS / "paper_1ms.json").read_text())
    doc["connections"] = [c for c in doc["connections"] if not c[1].startswith("master_plant.F")]
    doc["experiment"]["stop"] = 0.3
    file = tmp_path / "unpushed.json"
    file.write_text(json.dumps(doc))
    return file, doc


def _native(loop: str) -> None:
    if loop == "native" and loops.native.unavailable():
        pytest.skip("no C compiler here")


@pytest.mark.parametrize("loop", LOOPS)
def test_scripted_changes_take_effect_at_the_first_point_at_or_after_their_time_and_replay_to_the_bit(tmp_path,
                                                                                                     fmus, loop):
    _native(loop)
    file, doc = _unpushed(tmp_path)
    script = ScriptedInputs([(0.1, "master_plant.F[2]", 40.0), (0.1505, "master_plant.F[1]", -5.0),
                             (0.2, "master_plant.F[2]", 0.0)])
    run_scenario(load_system(file), tmp_path / "live", figures_on=False, quiet=True, loop=loop, inputs=script)
    lines = (tmp_path / "live" / "inputs.csv").read_text().splitlines()
    assert lines == ["tick,variable,value", "100000000,master_plant.F[2],40.0", "151000000,master_plant.F[1],-5.0",
                     "200000000,master_plant.F[2],0.0"]  # 0.1505 s: at the point 0.151 s, not inside a step
    # the same changes through the step-wise API: the same bits
    with orchestrator.Simulation(doc, loop=loop) as sim:
        sim.initialize()
        for t, name, value in ((0.1, "master_plant.F[2]", 40.0), (0.151, "master_plant.F[1]", -5.0),
                               (0.2, "master_plant.F[2]", 0.0)):
            sim.simulate_until(t)
            sim.set(name, value)
        sim.simulate_until(0.3)
        stepped = sim.result()
    live = np.genfromtxt(tmp_path / "live" / "timeseries.csv", delimiter=",", names=True)
    assert np.array_equal(live["master_plantq1"], stepped.values[:, stepped.columns.index("master_plant.q[1]")])
    # replay.json applies the recorded changes again: the live run's bytes
    replay = tmp_path / "live" / "replay.json"
    assert json.loads(replay.read_text())["inputs"] == "inputs.csv"
    run_scenario(load_system(replay), tmp_path / "replayed", figures_on=False, quiet=True, loop=loop)
    for name in ("timeseries.csv", "metrics.json", "inputs.csv"):
        assert (tmp_path / "live" / name).read_bytes() == (tmp_path / "replayed" / name).read_bytes()


def test_changes_pushed_from_another_thread_while_paced_are_recorded_and_replay_to_the_bit(tmp_path, fmus):
    file, _ = _unpushed(tmp_path)
    live = LiveInputs(["master_plant.F[1]", "master_plant.F[2]"])

    def person() -> None:  # a drag: a few values, as a console would send them
        for k in range(6):
            time.sleep(0.03)
            live.push("master_plant.F[2]", 10.0 * k)
    pushing = threading.Thread(target=person)
    pushing.start()
    run_scenario(load_system(file), tmp_path / "live", figures_on=False, quiet=True, pace=Pace.of(1.0), inputs=live)
    pushing.join()
    rows = (tmp_path / "live" / "inputs.csv").read_text().splitlines()[1:]
    assert [float(r.split(",")[2]) for r in rows] == [10.0 * k for k in range(6)]  # every one applied, in order
    ticks = [int(r.split(",")[0]) for r in rows]
    assert ticks == sorted(ticks) and all(t % 1_000_000 == 0 for t in ticks)  # at points of the 1 ms grid
    run_scenario(load_system(tmp_path / "live" / "replay.json"), tmp_path / "replayed", figures_on=False, quiet=True)
    assert (tmp_path / "live" / "timeseries.csv").read_bytes() == (tmp_path / "replayed" / "timeseries.csv").read_bytes()


def test_inputs_the_run_cannot_set_are_refused_before_it_runs(tmp_path, fmus):
    file, doc = _unpushed(tmp_path)
    with pytest.raises(ValueError, match="connected input"):
        run_scenario(load_system(file), tmp_path / "out", quiet=True, inputs=ScriptedInputs([(0.1, "slave_plant.F[1]", 1)]))
    assert not (tmp_path / "out").exists()
    (tmp_path / "bad.csv").write_text("tick,variable,value\n1000,master_plant.l1,2.0\n")
    with pytest.raises(ScenarioError) as err:
        from_document(file, {**doc, "inputs": "bad.csv"}, orchestrator.build.resolve_model)
    assert err.value.path == "$.inputs" and "fixed parameter" in err.value.message
    (tmp_path / "odd.csv").write_text("tick,variable,value\nsoon,master_plant.F[1],2.0\n")
    with pytest.raises(ScenarioError, match="odd.csv, line 2: expected tick,variable,value"):
        from_document(file, {**doc, "inputs": "odd.csv"}, orchestrator.build.resolve_model)
    with pytest.raises(KeyError):
        LiveInputs(["master_plant.F[1]"]).push("master_plant.F[2]", 1.0)
    with pytest.raises(ValueError, match="not a finite value"):
        LiveInputs(["master_plant.F[1]"]).push("master_plant.F[1]", float("nan"))


def test_a_live_entry_names_settable_reals_with_ranges_and_a_hand_to_drag(tmp_path, fmus):
    from orchestrator.console import live_system

    file, doc = _unpushed(tmp_path)
    for tunable, path, said in (({"master_plant.l1": [0.5, 1.0]}, "$.live.tunable['master_plant.l1']", "fixed parameter"),
                                ({"channel_ms.d0": [1.0, 0.5]}, "$.live.tunable['channel_ms.d0']", "no range"),
                                ({"nobody.d0": [0.1, 0.5]}, "$.live.tunable['nobody.d0']", "no instance.variable"),
                                ({"channel_ms.mode": [0, 1]}, "$.live.tunable['channel_ms.mode']", "fixed parameter")):
        with pytest.raises(ScenarioError) as err:
            from_document(file, {**doc, "live": {"tunable": tunable}}, orchestrator.build.resolve_model)
        assert err.value.path == path and said in err.value.message, err.value
    system = from_document(file, {**doc, "live": {"drag": "hand"}}, orchestrator.build.resolve_model)
    with pytest.raises(ScenarioError) as err:  # paper_1ms's operator is no hand, and here it is not connected
        live_system(system)
    assert err.value.path == "$.live.drag" and "come from nothing" in err.value.message
    hand = load_system(SCENARIOS / "wall_contact.json")
    kept, drive = live_system(hand)
    assert kept.connections == hand.connections and drive.names() == [
        "operator.drag", "operator.x_drag[1]", "operator.x_drag[2]", "channel_ms.d0", "channel_sm.d0"]
    with pytest.raises(ScenarioError) as err:  # a declared analysis names no two-link arms for the page to draw
        live_system(load_system(SCENARIOS / "three_dof.json"))
    assert err.value.path == "$.analysis" and "teleoperation roles" in err.value.message


def test_a_study_replays_a_recorded_run_over_other_networks(tmp_path, fmus):
    """One person's motion (a recorded run's inputs) under two delays: each variant
    applies the same changes at the same ticks; the unchanged delay gives the recorded
    run's bytes."""
    from orchestrator.study import load_study, run_study
    file, _ = _unpushed(tmp_path)
    script = ScriptedInputs([(0.05, "master_plant.F[2]", 30.0), (0.2, "master_plant.F[2]", 0.0)])
    run_scenario(load_system(file), tmp_path / "live", figures_on=False, quiet=True, inputs=script)
    (tmp_path / "study.json").write_text(json.dumps({
        "base": str(tmp_path / "live" / "replay.json"),
        "variants": {"same": {}, "longer": {"instances": {"channel_ms": {"parameters": {"d0": 0.3}}}}}}))
    results = run_study(load_study(tmp_path / "study.json"), tmp_path / "out", 1)
    assert all(r.error is None for r in results.values()), {n: r.error for n, r in results.items()}
    recorded = (tmp_path / "live" / "inputs.csv").read_bytes()
    assert (tmp_path / "out" / "same" / "inputs.csv").read_bytes() == recorded
    assert (tmp_path / "out" / "longer" / "inputs.csv").read_bytes() == recorded
    assert (tmp_path / "out" / "same" / "timeseries.csv").read_bytes() == (tmp_path / "live" / "timeseries.csv").read_bytes()
    assert (tmp_path / "out" / "longer" / "timeseries.csv").read_bytes() != \
        (tmp_path / "live" / "timeseries.csv").read_bytes()


def test_a_held_run_waits_and_its_pace_does_not_count_the_hold_as_lag(tmp_path, fmus):
    file, _ = _unpushed(tmp_path)
    live = LiveInputs(["master_plant.F[1]"])

    def person() -> None:
        time.sleep(0.1)
        live.hold()  # Pause
        time.sleep(0.6)
        live.push("master_plant.F[1]", 5.0)  # pushed while paused: applied at the same point
        live.release()  # Resume
    pushing = threading.Thread(target=person)
    pushing.start()
    start = time.monotonic()
    _, stats = run_scenario(load_system(file), tmp_path / "held", figures_on=False, quiet=True, pace=Pace.of(1.0),
                            inputs=live)
    pushing.join()
    assert time.monotonic() - start >= 0.3 + 0.6  # 0.3 s paced, and the pause
    assert stats.realtime["lag_max_s"] < 0.3  # the pause is no lag
    assert (tmp_path / "held" / "inputs.csv").read_text().count("\n") == 2
    run_scenario(load_system(tmp_path / "held" / "replay.json"), tmp_path / "replayed", figures_on=False, quiet=True)
    assert (tmp_path / "held" / "timeseries.csv").read_bytes() == (tmp_path / "replayed" / "timeseries.csv").read_bytes()
