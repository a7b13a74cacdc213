"""scenarios/three_dof.json (issue 25): a 3-DOF teleoperator of ThreeLinkArm plants and
joint-space PD laws over the paper's delay channels, analysed by its declarations: three
joints per side, the energy balance of each arm closing, and the passivity observer
recomputed from every recorded step."""
from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SCENARIOS, recorded_run
from teleopmodels import chain

MASSES, LENGTHS = (2.0, 1.5, 0.8), (0.6, 0.5, 0.35)
FRICTION = {"master": (0.3, 0.3, 0.2), "slave": (0.2, 0.2, 0.1)}


def _run(tmp_path, name: str, step: float, stop: float):
    """three_dof.json to ``stop`` at ``step``, every step recorded."""
    doc = json.loads((SCENARIOS / "three_dof.json").read_text())
    doc["experiment"].update(stop=stop, step=step)
    doc["recording"] = {"variables": ["master_plant.*", "slave_plant.*", "master_ctrl.tau*", "slave_ctrl.tau*",
                                      "operator.F*"]}
    return recorded_run(SCENARIOS / "three_dof.json", doc, tmp_path / name, figures_on=True)


def _vectors(s: dict, prefix: str) -> np.ndarray:
    return np.column_stack([s[f"{prefix}[{j}]"] for j in (1, 2, 3)])


def _dissipated(p: chain.ChainParams, t: np.ndarray, q: np.ndarray, dq: np.ndarray, tau: np.ndarray,
                force: np.ndarray) -> float:
    """``integral of fv . q'^2`` over the steps, by the trapezoid rule with its end
    corrections on each step, ``-h^2/12 (f'(end) - f'(start))``: the torque jumps at every
    communication point, so ``f' = 2 fv . q' q''`` is taken inside each step (``q''`` of
    the model with the step's held torque and force), and the rule is of fourth order."""
    fv = np.array(p.fv)
    h = np.diff(t)
    f = (dq ** 2) @ fv
    total = 0.0
    for k in range(len(t) - 1):
        a0 = chain.acceleration(p, q[k], dq[k], tau[k], force[k])
        a1 = chain.acceleration(p, q[k + 1], dq[k + 1], tau[k], force[k])
        d0, d1 = 2.0 * float(fv @ (dq[k] * a0)), 2.0 * float(fv @ (dq[k + 1] * a1))
        total += 0.5 * h[k] * (f[k] + f[k + 1]) - h[k] ** 2 / 12.0 * (d1 - d0)
    return total


def _residuals(metrics: dict, s: dict) -> dict[str, float]:
    """Per side: the work through its ports (the operator's on the master tip, the
    controller's) minus the change of the arm's energy and the viscous dissipation."""
    t, out = s["time"], {}
    for side in ("master", "slave"):
        p = chain.ChainParams(MASSES, LENGTHS, 9.8, FRICTION[side], (0.0, 0.0, 0.0))
        q, dq = _vectors(s, f"{side}_plant.q"), _vectors(s, f"{side}_plant.dq")
        tau = _vectors(s, f"{side}_ctrl.tau")
        force = np.column_stack((s["operator.F[1]"], s["operator.F[2]"])) if side == "master" else np.zeros((len(t), 2))
        stored = [chain.kinetic_energy(p, q[k], dq[k]) + chain.potential_energy(p, q[k]) for k in (0, -1)]
        dissipated = _dissipated(p, t, q, dq, tau, force)
        ports = metrics["ports"]
        work = ports[f"{side}_controller"]["work"] + (ports["operator"]["work"] if side == "master" else 0.0)
        assert abs(work) > 0.1
        out[side] = work - (stored[1] - stored[0]) - dissipated
    return out


@pytest.fixture(scope="module")
def three_dof(tmp_path_factory, fmus):
    """The scenario as it is (20 s at 1 ms), every step recorded."""
    folder = tmp_path_factory.mktemp("three_dof")
    return folder, *_run(folder, "run", 1e-3, stop=20.0)


@pytest.mark.slow
def test_three_dof_reports_three_joints_per_side_and_its_energy_balance_closes(three_dof):
    """Viscous friction only and PD laws: with the dissipation integrated to fourth
    order, the balance of each arm closes within the 1e-8 J the two-link energy test
    allows (measured: 2e-11 J master, 2e-12 J slave, over 15 J through the ports)."""
    folder, metrics, s = three_dof
    for side in ("master", "slave"):
        assert set(metrics["tracking"][side]) == {"1", "2", "3"}
        assert set(metrics["efforts"][side]) == {"1", "2", "3"}
        assert (folder / "run" / f"fig_tracking_{side}.png").is_file()
    assert metrics["ports"]["operator"]["work"] > 1.0  # the pulses pushed the master
    for side, residual in _residuals(metrics, s).items():
        assert abs(residual) < 1e-8, side


@pytest.mark.slow
def test_the_passivity_observer_is_recomputed_from_every_step(three_dof):
    """E_obs = - sum over sides and steps of (tau_k - G0(q_k)) . (q_{k+1} - q_k), with each
    controller's own nominal gravity G0 (its c_nom and g), from the recorded steps."""
    _, metrics, s = three_dof
    observer = np.zeros(len(s["time"]))
    for side in ("master", "slave"):
        q, tau = _vectors(s, f"{side}_plant.q"), _vectors(s, f"{side}_ctrl.tau")
        g0 = np.array([chain.gravity((2.5, 1.1, 0.3), 9.8, row) for row in q])
        steps = np.einsum("ij,ij->i", (tau - g0)[:-1], np.diff(q, axis=0))
        observer -= np.concatenate(([0.0], np.cumsum(steps)))
    block = metrics["blocks"]["communication"]
    assert block["fields"] == {"master_controller": True, "slave_controller": True}
    assert block["final"] == pytest.approx(observer[-1], rel=1e-9, abs=1e-12)
    assert block["min"] == pytest.approx(min(0.0, observer.min()), rel=1e-9, abs=1e-12)
    assert block["min_time"] == pytest.approx(s["time"][int(np.argmin(observer))], abs=1e-12)
    assert abs(block["final"]) > 0.1
