"""Energy through the ports and the passivity observer (issue 15): the held-effort
work against a plain loop, the energy balance of the arms on a contact run, and the
observer of a block that only compensates gravity."""
from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import SCENARIOS, recorded_run
from orchestrator.analysis.declarations import planar_gravity, planar_tip
from orchestrator.analysis.energy import Envelope, HeldWork
from teleopmodels.arm import gravity, kinetic_energy, potential_energy, tip_position, z_from_masses

RNG = np.random.default_rng(1515)


def test_held_work_block_by_block_is_the_sum_over_steps():
    effort, position = RNG.normal(0, 3, (1000, 2)), np.cumsum(RNG.normal(0, 0.01, (1000, 2)), axis=0)
    expected = [0.0]
    for k in range(999):
        expected.append(expected[-1] + effort[k] @ (position[k + 1] - position[k]))
    work = HeldWork()
    got = np.concatenate([work.add(effort[a:b], position[a:b]) for a, b in ((0, 1), (1, 300), (300, 301), (301, 1000))])
    np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12)
    assert work.total == pytest.approx(expected[-1], rel=1e-12)


def test_the_planar_tip_and_gravity_of_two_links_are_the_arm_functions():
    q = RNG.uniform(-3, 3, (50, 2))
    z = (2.5, 0.7, 0.8, 3.0, 0.8)
    np.testing.assert_allclose(planar_tip((0.87, 0.76), q), [tip_position(0.87, 0.76, *r) for r in q], rtol=0,
                               atol=1e-14)
    np.testing.assert_allclose(planar_gravity(z[3:], 9.8, q), [gravity(z, 9.8, *r) for r in q], rtol=0, atol=1e-13)


def test_planar_gravity_is_the_gradient_of_the_chain_potential():
    # V(q) = sum c_k g sin(q_1 + ... + q_k), by central differences, for three links
    c, g = (1.7, 0.9, 0.35), 9.81
    q = RNG.uniform(-3, 3, (20, 3))

    def potential(q):
        return sum(c[k] * g * np.sin(np.cumsum(q, axis=1)[:, k]) for k in range(3))

    h = 1e-6
    numeric = np.column_stack([(potential(q + h * np.eye(3)[i]) - potential(q - h * np.eye(3)[i])) / (2 * h)
                               for i in range(3)])
    np.testing.assert_allclose(planar_gravity(c, g, q), numeric, rtol=0, atol=1e-7)


def test_an_envelope_keeps_each_buckets_range():
    env = Envelope(0.0, 10.0)
    t = np.linspace(0, 10, 100_001)
    x = np.sin(t)
    env.add(t[:5000], x[:5000])
    env.add(t[5000:], x[5000:])
    centres, low, high = env.arrays()
    assert len(centres) == 1000
    width = 0.01
    k = 314  # the bucket [3.14, 3.15)
    inside = (t >= k * width) & (t < (k + 1) * width)
    assert low[k] == x[inside].min() and high[k] == x[inside].max()


def _run(tmp_path, name: str, changes, step: float = 2e-4, stop: float = 3.0):
    """wall_contact.json changed by ``changes(doc)``, recorded at every step: its
    metrics and the arms' recorded signals."""
    doc = json.loads((SCENARIOS / "wall_contact.json").read_text())
    changes(doc)
    doc["experiment"].update(stop=stop, step=step)
    doc["recording"] = {"variables": ["master_plant.*", "slave_plant.*"]}
    return recorded_run(SCENARIOS / "wall_contact.json", doc, tmp_path / name)


def _residuals(metrics: dict, s: dict, friction: dict) -> dict[str, float]:
    """Per side: the work through its ports (operator or environment, and the
    controller) minus the change of the arm's stored energy (kinetic and potential, of
    the true model) and the friction's dissipation (trapezoid rule on the steps)."""
    z = z_from_masses(2.51, 1.32, 0.87, 0.76)
    t = s["time"]
    out = {}
    for side, port in (("master", "operator"), ("slave", "environment")):
        q1, q2, v1, v2 = (s[f"{side}_plant.{n}"] for n in ("q[1]", "q[2]", "dq[1]", "dq[2]"))
        fv, fc = friction[side]
        stored = [kinetic_energy(z, q2[k], v1[k], v2[k]) + potential_energy(z, 9.8, q1[k], q2[k]) for k in (0, -1)]
        dissipated = np.trapezoid(fv * (v1 ** 2 + v2 ** 2) + fc * (np.abs(v1) + np.abs(v2)), t)
        work = metrics["energy"][port] + metrics["energy"]["controllers"][side]
        assert abs(work) > 0.1 and metrics["energy"][port] != 0.0  # energy does flow through both ports
        out[side] = work - (stored[1] - stored[0]) - dissipated
    return out


def _smooth(doc: dict) -> None:
    """PD2 on both sides, arms without uncertainty nor Coulomb friction."""
    for ctrl in ("master_ctrl", "slave_ctrl"):
        doc["instances"][ctrl] = {"fmu": "PdPlusDampingController"}
    for plant in ("master_plant", "slave_plant"):
        doc["instances"][plant]["parameters"].update({"uncertainty": 0, "fc[1]": 0.0, "fc[2]": 0.0})


def test_the_energy_balance_closes_to_the_trapezoid_rules_error(tmp_path, fmus):
    """With smooth dynamics (no Coulomb friction, PD2) the efforts' work is exact and
    RK4 is of fourth order, so what is left is the trapezoid rule's error on the
    viscous dissipation, of second order in the step: below 1e-8 J at 0.2 ms, a quarter
    of it at 0.1 ms. The slave touches the wall (the environment port's work is not 0)."""
    friction = {"master": (0.3, 0.0), "slave": (0.2, 0.0)}
    coarse = _residuals(*_run(tmp_path, "h", _smooth), friction)
    fine = _residuals(*_run(tmp_path, "h2", _smooth, step=1e-4), friction)
    for side in ("master", "slave"):
        assert abs(coarse[side]) < 1e-8
        assert 2.5 < coarse[side] / fine[side] < 6.0


def test_the_energy_balance_closes_under_coulomb_friction_and_the_proposed_law(tmp_path, fmus):
    """The proposed law (which chatters) and Coulomb friction: the arms dither about rest,
    and where a joint velocity changes sign inside a step neither RK4 nor the trapezoid
    rule is exact. The balance still closes to 1e-3 of the energy that flowed, and to
    first order in the step (measured: 2.1e-4 J master, 1.2e-4 J slave at 0.2 ms)."""
    def changes(doc):
        for plant in ("master_plant", "slave_plant"):
            doc["instances"][plant]["parameters"]["uncertainty"] = 0

    friction = {"master": (0.3, 0.2), "slave": (0.2, 0.1)}
    metrics, s = _run(tmp_path, "proposed", changes)
    coarse = _residuals(metrics, s, friction)
    fine = _residuals(*_run(tmp_path, "proposed2", changes, step=1e-4), friction)
    for side in ("master", "slave"):
        flowed = abs(metrics["energy"]["controllers"][side])
        assert abs(coarse[side]) < 1e-3 * flowed
        assert abs(fine[side]) < abs(coarse[side]) / 1.5


def test_a_block_that_only_compensates_gravity_has_no_energy(tmp_path, fmus):
    """PD2 with every gain 0 is ``tau = G0(q)``: the block's observer counts G0 with the
    arm, so it stays 0 to rounding while the arms fall (their controllers do work)."""
    def changes(doc):
        zero = {f"{g}[{j}]": 0.0 for g in ("K", "D", "B") for j in (1, 2)}
        for ctrl in ("master_ctrl", "slave_ctrl"):
            doc["instances"][ctrl] = {"fmu": "PdPlusDampingController", "parameters": zero}

    metrics, _ = _run(tmp_path, "gravity", changes, stop=1.0)
    e = metrics["energy"]
    assert abs(e["controllers"]["master"]) > 0.1
    assert abs(e["block"]["min"]) < 1e-12 and abs(e["block"]["final"]) < 1e-12
