"""The comparison laws (NTSM1, NTSM2, PD1, PD2) and the boundary layer, each against a
direct numpy evaluation of its equations (MODEL-NOTES, "Comparison controllers")."""
from __future__ import annotations

import numpy as np
import pytest

import reference as ref
from conftest import Single
from teleopmodels.ntsm import NtsmGains, ntsm_law
from teleopmodels.ntsm1 import Ntsm1Gains, ntsm1_law, patched_power
from teleopmodels.ntsm2 import Ntsm2Gains, ntsm2_law
from teleopmodels.pd import PdGains, p_damping_stable, pd_law
from teleopmodels.sliding import RbfNetwork, ReachingGains

K = ref.MASTER_K  # the reaching gains every sliding-mode comparison shares


def _case(rng):
    v = {n: rng.uniform(-1, 1, 2) for n in ("q", "dq", "qr", "dqr", "ddqr")}
    return v, rng.uniform(-0.3, 0.3), rng.uniform(-1, 1), rng.uniform(-1, 1, (7, 2)), rng.uniform(0, 2)


def _reaching(q, dq, s, W, om, delta=0.0):
    """tau2 + tau3 of eqs. (16)-(17), with the boundary layer delta."""
    x = np.concatenate([q, dq])
    phi = np.exp(-((x[None, :] - ref.CENTRES[:, None]) ** 2).sum(axis=1) / (2 * 10.0**2))
    return -K["K1"] * s - K["K2"] * ref.sigp(s, K["sigma"]) - W.T @ phi - (om + K["eta"]) * s / (np.linalg.norm(s) + delta)


def _args(v):
    return tuple(tuple(v[n]) for n in ("q", "dq", "qr", "dqr", "ddqr"))


def test_patched_power_meets_sig_power_with_equal_value_and_slope_at_eps():
    gamma, eps = 0.6, 0.02
    for x in (eps, -eps):
        inside = patched_power(x * (1 - 1e-12), gamma, eps)
        outside = patched_power(x, gamma, eps)
        assert inside[0] == pytest.approx(outside[0], rel=1e-9)
        assert inside[1] == pytest.approx(outside[1], rel=1e-9)
    assert patched_power(0.0, gamma, eps) == (0.0, (2 - gamma) * eps ** (gamma - 1))
    x = 0.3
    assert patched_power(x, gamma, eps) == (x**gamma, gamma * x ** (gamma - 1))


def test_ntsm1_equals_its_equations():
    rng, k, net = np.random.default_rng(21), Ntsm1Gains(), RbfNetwork()
    l1, l2, gam, eps = np.array(k.l1), np.array(k.l2), k.gamma, k.eps
    for _ in range(100):
        v, _, _, W, om = _case(rng)
        v["qr"] = v["q"] - rng.choice([0.01, 0.5], 2) * rng.uniform(-1, 1, 2)  # both branches of b(e)
        q, dq = v["q"], v["dq"]
        e, de = q - v["qr"], dq - v["dqr"]  # constant-delay design: no d', d''
        r1, r2 = (2 - gam) * eps ** (gam - 1), (gam - 1) * eps ** (gam - 2)
        b = np.where(np.abs(e) >= eps, ref.sigp(e, gam), r1 * e + r2 * np.sign(e) * e**2)
        db = np.where(np.abs(e) >= eps, gam * np.abs(e) ** (gam - 1), r1 + 2 * r2 * np.abs(e))
        s = de + l1 * e + l2 * b
        a = v["ddqr"] - l1 * de - l2 * db * de
        tau = ref.M(ref.Z_NOM, q) @ a + ref.C(ref.Z_NOM, q, dq) @ (dq - s) + ref.G(ref.Z_NOM, q) + _reaching(q, dq, s, W, om)
        out = ntsm1_law(k, net, *_args(v), [list(r) for r in W], om)
        np.testing.assert_allclose(out.e, e, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(out.s, s, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(out.tau, tau, rtol=1e-11, atol=1e-10)


def test_ntsm2_equals_its_equations():
    rng, k, net = np.random.default_rng(22), Ntsm2Gains(), RbfNetwork()
    beta, rho = np.array(k.beta), k.rho
    for _ in range(100):
        v, dd, ddd, W, om = _case(rng)
        q, dq = v["q"], v["dq"]
        e, de = q - v["qr"], dq - v["dqr"] * (1 - dd)
        s = e + ref.sigp(de, rho) / beta
        a = v["ddqr"] * (1 - dd) ** 2 - v["dqr"] * ddd - beta / rho * ref.sigp(de, 2 - rho)
        tau = ref.M(ref.Z_NOM, q) @ a + ref.C(ref.Z_NOM, q, dq) @ dq + ref.G(ref.Z_NOM, q) + _reaching(q, dq, s, W, om)
        out = ntsm2_law(k, net, *_args(v), dd, ddd, [list(r) for r in W], om)
        np.testing.assert_allclose(out.s, s, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(out.tau, tau, rtol=1e-11, atol=1e-10)


def test_ntsm2_surface_dynamics_reach_zero_error_in_finite_time():
    # On s = 0 the error obeys e' = -sig(beta e)^(1/rho): from e0 it reaches 0 at
    # t* = rho / (rho - 1) * e0^(1 - 1/rho) / beta^(1/rho). Integrate and compare.
    k = Ntsm2Gains()
    beta, rho, e0 = k.beta[0], k.rho, 0.1
    t_star = rho / (rho - 1) * e0 ** (1 - 1 / rho) / beta ** (1 / rho)
    e, t, h = e0, 0.0, 1e-6
    while e > 0:
        e -= h * (beta * e) ** (1 / rho)
        t += h
    assert t == pytest.approx(t_star, rel=1e-3)


@pytest.mark.parametrize("D", [(0.0, 0.0), (4.0, 4.0)])
def test_pd_laws_equal_their_equations(D):
    rng = np.random.default_rng(23)
    k = PdGains(K=(40.0, 35.0), D=D, B=(12.0, 10.0))
    for _ in range(50):
        v = _case(rng)[0]
        q, dq = v["q"], v["dq"]
        tau = ref.G(ref.Z_NOM, q) - np.array(k.K) * (q - v["qr"]) - np.array(D) * (dq - v["dqr"]) - np.array(k.B) * dq
        got, e = pd_law(k, *_args(v)[:4])
        np.testing.assert_allclose(got, tau, rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(e, q - v["qr"], rtol=0, atol=0)


def test_p_damping_condition():
    # 4 B_m B_s > (D_m^2 + D_s^2) K_m K_s; the paper's delays are bounded by 0.33 s.
    assert p_damping_stable(40, 12, 0.33, 40, 12, 0.33)  # 576 > 348.5
    assert not p_damping_stable(40, 8, 0.33, 40, 8, 0.33)  # 256 < 348.5


def test_boundary_layer_replaces_s_over_norm_s_and_zero_is_the_paper_law():
    rng, net = np.random.default_rng(24), RbfNetwork()
    for _ in range(50):
        v, dd, ddd, W, om = _case(rng)
        integral = (0.0, 0.0)
        base = ntsm_law(NtsmGains(), net, *_args(v), dd, ddd, integral, [list(r) for r in W], om)
        smooth = ntsm_law(NtsmGains(reach=ReachingGains(delta=0.05)), net, *_args(v), dd, ddd, integral,
                          [list(r) for r in W], om)
        s = np.array(base.s)
        # only the switching term differs: (omega + eta) s (1/||s|| - 1/(||s|| + delta))
        diff = (om + K["eta"]) * s * (1 / np.linalg.norm(s) - 1 / (np.linalg.norm(s) + 0.05))
        np.testing.assert_allclose(np.array(smooth.tau) - np.array(base.tau), diff, rtol=1e-9, atol=1e-9)
        assert smooth.s == base.s


@pytest.mark.parametrize("model", ["Ntsm1Controller", "Ntsm2Controller", "PdDampingController", "PdPlusDampingController"])
def test_fmu_evaluates_its_law_and_holds_absent_outputs_at_zero(fmus, model):
    rng = np.random.default_rng(25)
    v, dd, ddd, _, _ = _case(rng)
    c = Single(fmus[model])
    c.set_many({**{f"{n}[{j}]": float(v[n][j - 1]) for n in v for j in (1, 2)},
                "delay_rate": dd, "delay_accel": ddd, "delay": 0.2})
    c.start()
    got = c.get("tau[1]", "tau[2]", "e[1]", "e[2]", "s[1]", "s[2]", "W_norm", "omega_hat")
    zero_state = ([[0.0, 0.0] for _ in range(7)], 0.0)
    if model == "Ntsm1Controller":
        out = ntsm1_law(Ntsm1Gains(), RbfNetwork(), *_args(v), *zero_state)
    elif model == "Ntsm2Controller":
        out = ntsm2_law(Ntsm2Gains(), RbfNetwork(), *_args(v), dd, ddd, *zero_state)
    else:
        k = PdGains(D=(0.0, 0.0), B=(12.0, 12.0)) if model == "PdDampingController" else PdGains()
        tau, e = pd_law(k, *_args(v)[:4])
        np.testing.assert_allclose(got[:4], [*tau, *e], rtol=1e-12)
        assert got[4:] == [0.0, 0.0, 0.0, 0.0]
        c.close()
        return
    np.testing.assert_allclose(got[:6], [*out.tau, *out.e, *out.s], rtol=1e-12)
    assert got[6:] == [0.0, 0.0]  # W_hat(0) = 0, omega_hat(0) = 0
    c.step_to(1e-3)
    assert c.get("W_norm")[0] > 0.0  # the adaptive law (18) moved W_hat over the step
    c.close()
