"""NtsmController: eqs. (12)-(17) against a direct numpy evaluation; the dead zone of (20)."""
from __future__ import annotations

import numpy as np

import reference as ref
from conftest import Single
from teleopmodels.ntsm import NtsmGains, NtsmState, ntsm_law
from teleopmodels.sliding import RbfNetwork

INPUTS = ("q", "dq", "qr", "dqr", "ddqr")


def _random_case(rng):
    v = {name: rng.uniform(-1, 1, 2) for name in INPUTS}
    return v, rng.uniform(-0.3, 0.3), rng.uniform(-1, 1)


def test_law_equals_direct_evaluation_of_eqs_12_to_17():
    rng = np.random.default_rng(11)
    k, net = NtsmGains(), RbfNetwork()
    kd = ref.MASTER_K
    for _ in range(100):
        v, dd, ddd = _random_case(rng)
        state = {"I": rng.uniform(-0.2, 0.2, 2), "W": rng.uniform(-1, 1, (7, 2)), "om": rng.uniform(0, 2)}
        tau, e, s, _ = ref.controller(kd, state, v["q"], v["dq"], v["qr"], v["dqr"], v["ddqr"], dd, ddd)
        out = ntsm_law(k, net, *(tuple(v[n]) for n in INPUTS), dd, ddd, tuple(state["I"]),
                       [list(row) for row in state["W"]], state["om"])
        np.testing.assert_allclose(out.e, e, rtol=1e-13, atol=1e-14)
        np.testing.assert_allclose(out.s, s, rtol=1e-12, atol=1e-13)
        np.testing.assert_allclose(out.tau, tau, rtol=1e-11, atol=1e-11)


def _controller(fmu, v, dd, ddd, **params):
    c = Single(fmu, params)
    values = {f"{n}[{j}]": float(v[n][j - 1]) for n in INPUTS for j in (1, 2)}
    values.update({"delay_rate": dd, "delay_accel": ddd, "delay": 0.2})
    c.set_many(values)
    return c


def test_fmu_outputs_and_adaptive_states_follow_the_laws(fmus):
    rng = np.random.default_rng(5)
    v, dd, ddd = _random_case(rng)
    c = _controller(fmus["NtsmController"], v, dd, ddd)
    c.start()
    h, kd = 1e-3, ref.MASTER_K
    state = {"I": np.zeros(2), "W": np.zeros((7, 2)), "om": 0.0}
    for k in range(1, 51):  # inputs held: the FMU's Euler updates against numpy's
        tau, e, s, phi = ref.controller(kd, state, v["q"], v["dq"], v["qr"], v["dqr"], v["ddqr"], dd, ddd)
        got = c.get("tau[1]", "tau[2]", "e[1]", "e[2]", "s[1]", "s[2]", "W_norm", "omega_hat")
        np.testing.assert_allclose(got[:6], np.concatenate([tau, e, s]), rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(got[6:], [np.linalg.norm(state["W"]), state["om"]], rtol=1e-10, atol=1e-12)
        state["I"] = state["I"] + h * ref.sigp(e, kd["r2"])
        state["W"] = state["W"] + h * kd["Gamma"] * np.outer(phi, s)
        if np.linalg.norm(s) >= kd["mu"]:
            state["om"] += h * kd["xi"] * np.linalg.norm(s)
        c.step_to(k * h)
    c.close()


def test_dead_zone_freezes_omega_hat_inside_mu(fmus):
    # q = qr and q' = qr' with d' = 0 give e = e' = 0 and s = 0 (integral starts at 0).
    v = {n: np.array([0.3, -0.2]) for n in ("q", "qr")}
    v.update({n: np.array([0.01, 0.0]) for n in ("dq", "dqr")})
    v["ddqr"] = np.zeros(2)
    c = _controller(fmus["NtsmController"], v, 0.0, 0.0)
    c.start()
    for k in range(1, 101):
        c.step_to(k * 1e-3)
        s1, s2, om = c.get("s[1]", "s[2]", "omega_hat")
        assert np.hypot(s1, s2) < 0.05
        assert om == 0.0
    c.close()
    # and outside the dead zone it integrates xi ||s||
    st, k = NtsmState(), NtsmGains()
    out = ntsm_law(k, RbfNetwork(), (0.5, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), (0.0, 0.0), 0.0, 0.0,
                   st.integral, st.est.W, st.est.omega)
    st.advance(k, out, 1e-3)
    assert st.est.omega == 1e-3 * k.reach.xi * np.hypot(*out.s) > 0


def test_the_written_out_sliding_torque_is_the_plain_functions_to_the_bit():
    # sliding_torque writes the nominal model out and the RBF layer precomputes its
    # centre terms, for speed; the plain functions, term by term, give the same bits
    import random
    from math import exp
    from teleopmodels.arm import coriolis, gravity, inertia
    from teleopmodels.sliding import ReachingGains, norm2, sig, sliding_torque

    def composed(k, centres, inv_2b2, q, dq, a, v, s, W, omega):
        m11, m12, m22 = inertia(k.z_nom, q[1])
        c11, c12, c21, c22 = coriolis(k.z_nom, q[1], dq[0], dq[1])
        g1, g2 = gravity(k.z_nom, k.g, q[0], q[1])
        t1 = m11 * a[0] + m12 * a[1] + c11 * v[0] + c12 * v[1] + g1
        t2 = m12 * a[0] + m22 * a[1] + c21 * v[0] + c22 * v[1] + g2
        t1 -= k.K1[0] * s[0] + k.K2[0] * sig(s[0], k.sigma)
        t2 -= k.K1[1] * s[1] + k.K2[1] * sig(s[1], k.sigma)
        x = (q[0], q[1], dq[0], dq[1])
        s1, s2 = 0.0, 0.0
        for xi in x:
            s1, s2 = s1 + xi, s2 + xi * xi
        phi = [exp(-(s2 - 2.0 * c * s1 + len(x) * c * c) * inv_2b2) for c in centres]
        for pj, wj in zip(phi, W):
            t1, t2 = t1 - wj[0] * pj, t2 - wj[1] * pj
        den = norm2(*s) + k.delta
        if den > k.s_eps:
            t1, t2 = t1 - (omega + k.eta) / den * s[0], t2 - (omega + k.eta) / den * s[1]
        return (t1, t2), phi

    rng = random.Random(2)
    for delta in (0.0, 0.02):
        k, net = ReachingGains(delta=delta), RbfNetwork(5, -1.0, 0.4, 3.0)
        for _ in range(3000):
            def pair():
                return rng.choice([0.0, rng.uniform(-2, 2)]), rng.uniform(-2, 2)
            q, dq, a, v, s = pair(), pair(), pair(), pair(), pair()
            W = [[rng.uniform(-1, 1), rng.uniform(-1, 1)] for _ in range(5)]
            omega = rng.uniform(0, 3)
            assert sliding_torque(k, net, q, dq, a, v, s, W, omega) == composed(k, net.centres, net.inv_2b2, q, dq, a,
                                                                                   v, s, W, omega)
