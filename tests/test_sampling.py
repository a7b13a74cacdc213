"""A controller's ``sample_period``: the law sampled at ``start + k P`` exactly, its
outputs held in between, the instants announced and landed on by the master."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from conftest import SCENARIOS, Single
from orchestrator.runner import load_system, simulate

OUTPUTS = ("tau[1]", "tau[2]", "e[1]", "e[2]", "s[1]", "s[2]", "W_norm", "omega_hat")
MS = 1_000_000  # ticks


def _drive(fmu, period: float, step: float, n: int) -> list[tuple[float, list[float], float]]:
    """Step a controller alone with smoothly varying inputs; (time, outputs, next_event_time)
    after every step. Time in ticks, to keep the instants exact."""
    c = Single(fmu, {"sample_period": period})
    rows = []

    def inputs(t: float) -> dict[str, float]:
        return {"q[1]": 0.3 * math.sin(2 * t), "q[2]": 0.1 + 0.2 * t, "dq[1]": 0.6 * math.cos(2 * t), "dq[2]": 0.2,
                "qr[1]": 0.25 * math.sin(2 * t - 0.4), "qr[2]": 0.12, "dqr[1]": 0.5 * math.cos(2 * t - 0.4)}

    c.set_many(inputs(0.0))
    c.start()
    h = round(step * 1e9)
    for k in range(1, n + 1):
        t = k * h / 1e9
        c.set_many(inputs(t))  # as Gauss-Seidel sets a feedthrough FMU's inputs: the values at the step's end
        c.step_to(t)
        rows.append((k * h, c.get(*OUTPUTS), c.get("next_event_time")[0]))
    c.close()
    return rows


@pytest.mark.parametrize("model", ["NtsmController", "PdPlusDampingController"])
def test_outputs_change_only_at_sample_instants_and_the_next_one_is_announced(fmus, model):
    rows = _drive(fmus[model], 0.004, 0.001, 40)
    for (ticks, out, nxt), (_, before, _) in zip(rows[1:], rows):
        on_sample = ticks % (4 * MS) == 0
        if not on_sample:
            assert out == before, ticks  # held between samples
        assert nxt == (ticks // (4 * MS) + 1) * 4 * MS / 1e9  # the next instant after this one
    changed = [t for (t, out, _), (_, before, _) in zip(rows[1:], rows) if out != before]
    assert changed == [k * 4 * MS for k in range(1, 11)]  # it did change at every sample


def test_a_sampled_controller_matches_a_continuous_one_stepped_at_the_sample_period(fmus):
    sampled = _drive(fmus["NtsmController"], 0.004, 0.001, 40)
    continuous = _drive(fmus["NtsmController"], 0.0, 0.004, 10)
    assert all(nxt == math.inf for _, _, nxt in continuous)
    for (t, a, _), (u, b, _) in zip(sampled[3::4], continuous):
        assert t == u
        # four Euler steps of 1 ms with the sample held against one of 4 ms: equal but for rounding
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_the_master_lands_on_every_sample_instant_off_its_grid(tmp_path, fmus):
    # a 1.5 ms sampled controller on a 1 ms grid: the steps end on 1.5, 3, 4.5 ... ms too
    doc = json.loads((SCENARIOS / "paper_1ms.json").read_text())
    doc["instances"]["master_ctrl"]["parameters"]["sample_period"] = 0.0015
    (tmp_path / "sampled.json").write_text(json.dumps(doc))
    _, table = simulate(load_system(tmp_path / "sampled.json", stop=0.1))
    ticks = table.ticks()
    tau = table.table()[1][:, table.columns.index("master_ctrl.tau[1]")]
    instants = set(range(0, 100 * MS + 1, 1_500_000))
    assert instants <= set(ticks.tolist())
    changed = {int(t) for t, a, b in zip(ticks[1:], tau[1:], tau[:-1]) if a != b}
    assert changed and changed <= instants
    assert not any(ticks % (MS // 2) != 0)  # no other point than the grid and the instants


def test_a_negative_sample_period_fails_initialization(fmus):
    c = Single(fmus["NtsmController"], {"sample_period": -0.001})
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        c.start()
