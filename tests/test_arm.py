"""TwoLinkArm: conservation, equilibrium, and the dynamics against an independent evaluation."""
from __future__ import annotations

import numpy as np
import pytest

import reference as ref
from conftest import Single
from teleopmodels.arm import (ArmParams, acceleration, coriolis, gravity, inertia, kinetic_energy, potential_energy,
                              z_from_masses)
from teleopmodels.kinds import Uncertainty

FREE = {"uncertainty": 0, "fv[1]": 0.0, "fv[2]": 0.0, "fc[1]": 0.0, "fc[2]": 0.0}


def _energy_drift(fmu, h: float, T: float = 5.0) -> float:
    arm = Single(fmu, {**FREE, "q0[1]": 0.3, "q0[2]": -0.5, "dq0[1]": 1.0, "dq0[2]": -0.5})
    arm.start()
    z = z_from_masses(2.51, 1.32, 0.87, 0.76)

    def energy() -> float:
        q1, q2, v1, v2 = arm.get("q[1]", "q[2]", "dq[1]", "dq[2]")
        return kinetic_energy(z, q2, v1, v2) + potential_energy(z, 9.8, q1, q2)

    e0, worst = energy(), 0.0
    for k in range(1, int(round(T / h)) + 1):
        arm.step_to(k * h)
        worst = max(worst, abs(energy() - e0))
    arm.close()
    return worst


def test_energy_is_conserved_without_friction_uncertainty_or_input(fmus):
    # RK4 is not symplectic: its energy error is its truncation error, O(h^4) per unit
    # time. At h = 1 ms over 5 s of a swinging arm (about 30 J exchanged between
    # kinetic and potential energy) we allow 1e-6 J, and require the drift to fall by
    # more than 8x (the h^4 rate would give 16x) when h is halved.
    coarse, fine = _energy_drift(fmus["TwoLinkArm"], 1e-3), _energy_drift(fmus["TwoLinkArm"], 5e-4)
    assert coarse < 1e-6
    assert fine < coarse / 8


def test_gravity_torque_holds_the_arm_at_rest(fmus):
    q0 = (0.4, -0.7)
    z = z_from_masses(2.51, 1.32, 0.87, 0.76)
    g1, g2 = gravity(z, 9.8, *q0)
    arm = Single(fmus["TwoLinkArm"], {"uncertainty": 0, "q0[1]": q0[0], "q0[2]": q0[1]})
    arm.set_many({"tau[1]": g1, "tau[2]": g2})
    arm.start()
    for k in range(1, 2001):
        arm.step_to(k * 1e-3)
    q1, q2, v1, v2, a1, a2 = arm.get("q[1]", "q[2]", "dq[1]", "dq[2]", "ddq[1]", "ddq[2]")
    arm.close()
    assert abs(q1 - q0[0]) < 1e-12 and abs(q2 - q0[1]) < 1e-12
    assert max(abs(v1), abs(v2), abs(a1), abs(a2)) < 1e-12


@pytest.mark.parametrize("mode", [Uncertainty.NONE, Uncertainty.ADDITIVE, Uncertainty.LITERAL])
def test_acceleration_matches_a_direct_evaluation(mode):
    rng = np.random.default_rng(7 + mode)
    p = ArmParams(fv=(0.3, 0.25), fc=(0.2, 0.15), uncertainty=mode)
    zt, zn = ref.z_of(p.m1, p.m2, p.l1, p.l2), ref.Z_NOM
    for _ in range(50):
        t = rng.uniform(0, 30)
        q, dq, tau, f = rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2), rng.uniform(-50, 50, 2), rng.uniform(-40, 40, 2)
        km, kc, kg = p.aM * np.sin(p.wM * t), p.aC * np.sin(p.wC * t), p.aG * np.sin(p.wG * t)
        if mode == Uncertainty.NONE:
            Mq, Cq, Gq = ref.M(zt, q), ref.C(zt, q, dq), ref.G(zt, q)
        elif mode == Uncertainty.ADDITIVE:
            Mq, Cq, Gq = ref.M(zt, q) + km * ref.M(zn, q), ref.C(zt, q, dq) + kc * ref.C(zn, q, dq), ref.G(zt, q) + kg * ref.G(zn, q)
        else:
            Mq, Cq, Gq = (1 + km) * ref.M(zn, q), (1 + kc) * ref.C(zn, q, dq), (1 + kg) * ref.G(zn, q)
        fric = np.array(p.fv) * dq + np.array(p.fc) * np.sign(dq)
        expected = np.linalg.solve(Mq, tau + ref.J(p.l1, p.l2, q).T @ f - Cq @ dq - Gq - fric)
        got = acceleration(p, p.z_true, t, tuple(q), tuple(dq), tuple(tau), tuple(f))
        np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-10)


def test_fmu_ddq_output_is_the_dynamics(fmus):
    params = {"q0[1]": 0.3, "q0[2]": 1.1, "dq0[1]": -0.4, "dq0[2]": 0.9}
    tau, f = np.array([12.0, -3.0]), np.array([5.0, 30.0])
    arm = Single(fmus["TwoLinkArm"], params)
    arm.set_many({"tau[1]": tau[0], "tau[2]": tau[1], "F[1]": f[0], "F[2]": f[1]})
    assert arm.get("ddq[1]", "ddq[2]") == [0.0, 0.0]  # no step yet: the zero history of t <= 0
    arm.start()
    assert arm.get("ddq[1]", "ddq[2]") == [0.0, 0.0]
    arm.step_to(1e-3)
    q1, q2, v1, v2, a1, a2 = arm.get("q[1]", "q[2]", "dq[1]", "dq[2]", "ddq[1]", "ddq[2]")
    arm.close()
    expected = ref.plant_accel(ref.MASTER_ARM, 1e-3, np.array([q1, q2]), np.array([v1, v2]), tau, f)
    np.testing.assert_allclose([a1, a2], expected, rtol=1e-12)


def test_inertia_is_spd_and_mdot_minus_2c_is_skew():
    rng = np.random.default_rng(3)
    for z in (z_from_masses(2.51, 1.32, 0.87, 0.76), (2.5, 0.7, 0.8, 3.0, 0.8)):
        for _ in range(200):
            q2, dq1, dq2 = rng.uniform(-np.pi, np.pi), rng.uniform(-5, 5), rng.uniform(-5, 5)
            m11, m12, m22 = inertia(z, q2)
            assert np.all(np.linalg.eigvalsh(np.array([[m11, m12], [m12, m22]])) > 0)
            eps = 1e-6  # M depends on q2 only: M' = dM/dq2 * q2', by central difference
            mp, mm = np.array(inertia(z, q2 + eps)), np.array(inertia(z, q2 - eps))
            d11, d12, d22 = (mp - mm) / (2 * eps) * dq2
            c11, c12, c21, c22 = coriolis(z, q2, dq1, dq2)
            N = np.array([[d11, d12], [d12, d22]]) - 2 * np.array([[c11, c12], [c21, c22]])
            np.testing.assert_allclose(N + N.T, 0.0, atol=1e-7)


def test_the_written_out_acceleration_is_the_plain_functions_to_the_bit():
    # _accel writes inertia, coriolis, gravity, jacobian and sign out for speed; the
    # composition of the documented functions, term by term, must give the same bits
    import random
    from teleopmodels.arm import _accel, coriolis, effective_z, gravity, inertia, jacobian, sign

    def composed(p, zs, q1, q2, dq1, dq2, tau, force):
        zm, zc, zg = zs
        m11, m12, m22 = inertia(zm, q2)
        c11, c12, c21, _ = coriolis(zc, q2, dq1, dq2)
        g1, g2 = gravity(zg, p.g, q1, q2)
        j11, j12, j21, j22 = jacobian(p.l1, p.l2, q1, q2)
        r1 = (tau[0] + j11 * force[0] + j21 * force[1] - c11 * dq1 - c12 * dq2 - g1
              - p.fv[0] * dq1 - p.fc[0] * sign(dq1))
        r2 = tau[1] + j12 * force[0] + j22 * force[1] - c21 * dq1 - g2 - p.fv[1] * dq2 - p.fc[1] * sign(dq2)
        det = m11 * m22 - m12 * m12
        return ((m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det)

    rng = random.Random(1)
    for mode in (Uncertainty.NONE, Uncertainty.ADDITIVE, Uncertainty.LITERAL):
        p = ArmParams(uncertainty=mode, fv=(0.3, 0.25), fc=(0.2, 0.15))
        for _ in range(5000):
            zs = effective_z(p, p.z_true, rng.uniform(0, 30))
            state = [rng.choice([0.0, -0.0, rng.uniform(-4, 4)]) for _ in range(4)]
            tau, force = (rng.uniform(-60, 60), rng.uniform(-60, 60)), (rng.uniform(-40, 40), rng.uniform(-40, 40))
            assert _accel(p, zs, *state, tau, force) == composed(p, zs, *state, tau, force)
