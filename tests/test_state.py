"""FMU state: every FMU saves and restores its whole internal state, in memory and
serialized, so a run rolled back and replayed gives the same bits."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import Single
from orchestrator import build

STEPS, SAVE_AT, H = 400, 250, 1e-3
#: Parameters that make each model's outputs move within the 0.4 s of the test.
PARAMETERS = {"Operator": {"start[1]": 0.3, "end[1]": 0.35}, "OperatorC": {"start[1]": 0.3, "end[1]": 0.35},
              "Environment": {"wall": True, "c": 0.0}, "EnvironmentC": {"wall": True, "c": 0.0},
              "DelayChannel": {"d0": 0.1, "a[1]": 0.02, "a[2]": 0.02, "a[3]": 0.01},
              "DelayChannelC": {"d0": 0.1, "a[1]": 0.02, "a[2]": 0.02, "a[3]": 0.01}}
#: Extra cases: (model, parameters) under a name of their own.
PACKETS = {"mode": 1, "delay_kind": 0, "d0": 0.05, "jitter_kind": 3, "jitter_scale": 0.003, "jitter_shape": 2.0,
           "loss_kind": 2, "ge_p": 0.05, "ge_r": 0.3, "ge_loss_bad": 0.7, "seed": 4}
CASES = {"DelayChannel-packets": ("DelayChannel", PACKETS), "DelayChannelC-packets": ("DelayChannelC", PACKETS),
         "DelayChannelC-trace": ("DelayChannelC", {**PACKETS, "delay_kind": 2, "trace": "wan_30s.csv"}),
         # the slave end's commanded position and the passivity controller's books are state too
         **{f"{m}-slave-tdpa": (m, {"side": 1, "treatment": 2}) for m in ("WaveController", "WaveControllerC")},
         **{f"{m}-move": (m, {"moves": 1, "move_start[1]": 0.1, "move_duration[1]": 0.2, "move_x[1]": 1.0,
                              "move_y[1]": 0.5}) for m in ("HandOperator", "HandOperatorC")},
         # its reference the moving x_drag
         **{f"{m}-drag": (m, {"drag": True}) for m in ("HandOperator", "HandOperatorC")}}


def _inputs(single: Single) -> list[dict[str, float]]:
    """One set of input values per step, smooth enough to keep every model in range."""
    names = [v.name for v in single.md.modelVariables if v.causality == "input" and v.type == "Real"]
    phase = np.random.default_rng(7).uniform(0, 6, len(names))
    return [{n: float(0.3 * np.sin(3 * k * H + p)) for n, p in zip(names, phase)} for k in range(STEPS)]


def _run(single: Single, inputs, start: int, stop: int) -> list[list[float]]:
    """Steps ``start .. stop - 1`` with their inputs; the outputs after each step."""
    outputs = [v.name for v in single.md.modelVariables if v.causality == "output"]
    rows = []
    for k in range(start, stop):
        single.set_many(inputs[k])
        single.step_to((k + 1) * H)
        rows.append(single.get(*outputs))
    return rows


@pytest.mark.parametrize("case", sorted(set(build.MODELS) - {"Recorder"}) + sorted(CASES))
def test_rollback_and_replay_give_the_same_bits(fmus, case):
    model, params = CASES.get(case, (case, PARAMETERS.get(case)))
    c = Single(fmus[model], params)
    assert c.md.coSimulation.canGetAndSetFMUstate and c.md.coSimulation.canSerializeFMUstate
    inputs = _inputs(c)
    c.set_many(inputs[0])
    c.start()
    _run(c, inputs, 0, SAVE_AT)
    fmu, t_saved = c.slave._fmu, c.t
    saved = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(saved)
    reference = _run(c, inputs, SAVE_AT, STEPS)
    assert any(row != reference[0] for row in reference), "outputs must move for the test to mean anything"

    fmu.setFMUstate(saved)  # roll back in memory
    c.t = t_saved
    assert _run(c, inputs, SAVE_AT, STEPS) == reference

    restored = fmu.deSerializeFMUstate(blob)  # and from the serialized bytes
    fmu.setFMUstate(restored)
    c.t = t_saved
    assert _run(c, inputs, SAVE_AT, STEPS) == reference
    fmu.freeFMUstate(saved)
    fmu.freeFMUstate(restored)
    c.close()


def test_a_rolled_back_recorder_forgets_the_undone_steps(fmus, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the Recorder writes below the working directory

    def recording(rollback: bool) -> str:
        path = tmp_path / f"rec_{rollback}.csv"
        c = Single(fmus["Recorder"], {"file": path.name})
        inputs = _inputs(c)
        c.set_many(inputs[0])
        c.start()
        _run(c, inputs, 0, SAVE_AT)
        if rollback:
            fmu, t_saved = c.slave._fmu, c.t
            saved = fmu.getFMUstate()
            _run(c, [{n: -v for n, v in row.items()} for row in inputs], SAVE_AT, STEPS)  # to be undone
            fmu.setFMUstate(saved)
            c.t = t_saved
        _run(c, inputs, SAVE_AT, STEPS)
        c.close()
        return path.read_text()

    straight = recording(False)
    assert len(straight.splitlines()) == STEPS + 1
    assert recording(True) == straight


def test_a_crafted_state_runs_no_code_and_is_refused(fmus, tmp_path):
    """A byte string that would run a command when unpickled (the classic os.system
    reduce) is refused by fmi2DeSerializeFMUstate, and the command never runs. Each
    refusal is an fmi2Fatal, after which pythonfmu has released the instance: every
    blob gets an instance of its own, left alone afterwards."""
    import pickle

    marker = tmp_path / "pwned"

    class Payload:
        def __reduce__(self):
            import os
            return os.system, (f"touch {marker}",)

    for blob in (pickle.dumps(Payload(), protocol=pickle.HIGHEST_PROTOCOL),
                 pickle.dumps({"F_1": Payload()}, protocol=0), b"not a pickle"):
        c = Single(fmus["Operator"])
        c.start()
        with pytest.raises(Exception, match="fmi2DeSerializeFMUstate"):
            c.slave._fmu.deSerializeFMUstate(blob)
        c.slave.failed = True  # released by pythonfmu: not to be freed
    assert not marker.exists()
    c = Single(fmus["Operator"])  # a genuine state still restores
    c.start()
    fmu = c.slave._fmu
    fmu.setFMUstate(fmu.deSerializeFMUstate(fmu.serializeFMUstate(fmu.getFMUstate())))
    c.close()
