"""The planar n-link arm (teleopmodels.chain, issue 25): two links are the paper's arm
to rounding, the energy is conserved without friction and torque, the tip torques are
the virtual work of the tip force, and the inertia is the kinetic energy of the masses."""
from __future__ import annotations

import numpy as np
import pytest

from teleopmodels import arm, chain
from teleopmodels.kinds import Uncertainty

RNG = np.random.default_rng(2525)


def _two_links():
    p = arm.ArmParams(uncertainty=Uncertainty.NONE, fv=(0.3, 0.2), fc=(0.2, 0.1))
    return p, chain.ChainParams((p.m1, p.m2), (p.l1, p.l2), p.g, p.fv, p.fc)


def test_two_links_are_the_paper_arm_to_rounding():
    p, c = _two_links()
    z = p.z_true
    for _ in range(50):
        q, dq = tuple(RNG.uniform(-3, 3, 2)), tuple(RNG.uniform(-2, 2, 2))
        tau, force = tuple(RNG.uniform(-20, 20, 2)), tuple(RNG.uniform(-10, 10, 2))
        m11, m12, m22 = arm.inertia(z, q[1])
        np.testing.assert_allclose(chain.inertia(c, q), [[m11, m12], [m12, m22]], rtol=1e-14, atol=1e-14)
        cc = arm.coriolis(z, q[1], *dq)
        np.testing.assert_allclose(chain.velocity_terms(c, q, dq),
                                   [cc[0] * dq[0] + cc[1] * dq[1], cc[2] * dq[0] + cc[3] * dq[1]], rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(chain.gravity(chain.gravity_coefficients(c.masses, c.lengths), c.g, q),
                                   arm.gravity(z, p.g, *q), rtol=1e-14, atol=1e-13)
        np.testing.assert_allclose(chain.acceleration(c, q, dq, tau, force),
                                   arm.acceleration(p, z, 0.0, q, dq, tau, force), rtol=1e-12, atol=1e-11)
        assert chain.potential_energy(c, q) == pytest.approx(arm.potential_energy(z, p.g, *q), rel=1e-14, abs=1e-14)
        assert chain.kinetic_energy(c, q, dq) == pytest.approx(arm.kinetic_energy(z, q[1], *dq), rel=1e-14)
        np.testing.assert_allclose(chain.tip(c.lengths, q), arm.tip_position(p.l1, p.l2, *q), rtol=0, atol=1e-15)
    q, dq = (0.3, -0.4), (0.5, 1.0)
    two = arm.rk4_step(p, z, 0.0, 1e-3, q, dq, (1.0, -2.0), (3.0, 0.5), 2)
    np.testing.assert_allclose(chain.rk4_step(c, 1e-3, q, dq, (1.0, -2.0), (3.0, 0.5), 2), two[:2], rtol=1e-13)


def _three(fv=(0.0, 0.0, 0.0)):
    return chain.ChainParams((2.0, 1.5, 0.8), (0.6, 0.5, 0.35), 9.8, fv, (0.0, 0.0, 0.0))


def test_three_links_conserve_energy_without_friction_or_torque():
    """RK4 at 1 ms over 3 s of a swinging 3-link pendulum: the energy drifts by less
    than 1e-7 of its swing, and 16 times less at half the step (fourth order)."""
    p = _three()

    def drift(h: float) -> float:
        q, dq = (0.9, -0.6, 1.2), (0.0, 0.5, -1.0)
        e0 = chain.kinetic_energy(p, q, dq) + chain.potential_energy(p, q)
        worst = 0.0
        for _ in range(round(3.0 / h)):
            q, dq = chain.rk4_step(p, h, q, dq, (0.0,) * 3, (0.0, 0.0))
            worst = max(worst, abs(chain.kinetic_energy(p, q, dq) + chain.potential_energy(p, q) - e0))
        return worst

    swing = sum(m for m in p.masses) * 9.8 * sum(p.lengths)  # the order of the energy exchanged
    coarse, fine = drift(1e-3), drift(5e-4)
    assert coarse < 1e-7 * swing
    assert 8.0 < coarse / fine < 40.0


def test_friction_and_torques_change_the_energy_as_their_power_says():
    """dE/dt = tau . q' + F . x' - fv q'^2 (no Coulomb): integrated over 1 s by the
    trapezoid rule on 0.1 ms steps, to that rule's error."""
    p = _three(fv=(0.4, 0.3, 0.2))
    tau, force = (3.0, -1.0, 0.5), (2.0, -4.0)
    q, dq, h = (0.2, 0.4, -0.3), (0.0, 0.0, 0.0), 1e-4
    e0 = chain.kinetic_energy(p, q, dq) + chain.potential_energy(p, q)
    power, x = [], [chain.tip(p.lengths, q)]
    for _ in range(10000):
        power.append(sum(t * v for t, v in zip(tau, dq)) - sum(f * v * v for f, v in zip(p.fv, dq)))
        q, dq = chain.rk4_step(p, h, q, dq, tau, force)
        x.append(chain.tip(p.lengths, q))
    power.append(sum(t * v for t, v in zip(tau, dq)) - sum(f * v * v for f, v in zip(p.fv, dq)))
    x = np.array(x)
    work = np.trapezoid(power, dx=h) + float(np.sum(np.diff(x, axis=0) @ np.array(force)))  # F held: exact
    e1 = chain.kinetic_energy(p, q, dq) + chain.potential_energy(p, q)
    assert abs(work) > 0.5
    assert e1 - e0 == pytest.approx(work, abs=1e-6)


def test_the_tip_torques_are_the_virtual_work_of_the_tip_force_and_the_inertia_the_masses_energy():
    p = _three()
    for _ in range(20):
        q, dq, force = RNG.uniform(-3, 3, 3), RNG.uniform(-2, 2, 3), RNG.uniform(-5, 5, 2)
        h = 1e-6
        jac = np.column_stack([(np.array(chain.tip(p.lengths, q + h * e)) - np.array(chain.tip(p.lengths, q - h * e)))
                               / (2 * h) for e in np.eye(3)])
        np.testing.assert_allclose(chain.tip_torques(p.lengths, q, force), jac.T @ force, rtol=1e-7, atol=1e-8)
        # kinetic energy of the point masses: each at the tip of the chain of its first links
        speed = [np.array(chain.tip(p.lengths[:i + 1], q[:i + 1] + h * dq[:i + 1])) -
                 np.array(chain.tip(p.lengths[:i + 1], q[:i + 1] - h * dq[:i + 1])) for i in range(3)]
        energy = sum(0.5 * m * float(v @ v) / (2 * h) ** 2 for m, v in zip(p.masses, speed))
        assert chain.kinetic_energy(p, q, dq) == pytest.approx(energy, rel=1e-7)
        m = np.array(chain.inertia(p, q))
        assert np.allclose(m, m.T) and np.all(np.linalg.eigvalsh(m) > 0)
        np.testing.assert_allclose(chain.solve_spd(chain.inertia(p, q), list(force) + [1.0]),
                                   np.linalg.solve(m, list(force) + [1.0]), rtol=1e-12)
