"""A monolithic numpy simulation of the paper system: no FMUs, no shared code.

Written from the paper's equations (with the MODEL-NOTES resolutions) in matrix
form, independently of ``teleopmodels``: M, C, G, J as numpy arrays, the RBF layer
as a matrix expression, the delays as ``np.interp`` on the stored trajectory. Both
controllers are sampled every ``h`` and held (the limit h -> 0 is the continuous
closed loop), the arms integrated by RK4 with the torque held, the integral and
adaptive states by explicit Euler. Used to check the co-simulation converges to it.
"""
from __future__ import annotations

import numpy as np

G_ACC = 9.8
Z_NOM = np.array([2.5, 0.7, 0.8, 3.0, 0.8])


def z_of(m1, m2, l1, l2):
    return np.array([(m1 + m2) * l1**2, m2 * l2**2, m2 * l1 * l2, (m1 + m2) * l1, m2 * l2])


def M(z, q):
    c = np.cos(q[1])
    return np.array([[z[0] + z[1] + 2 * z[2] * c, z[1] + z[2] * c], [z[1] + z[2] * c, z[1]]])


def C(z, q, dq):
    s = np.sin(q[1])
    return np.array([[-z[2] * dq[1] * s, -z[2] * (dq[0] + dq[1]) * s], [z[2] * dq[0] * s, 0.0]])


def G(z, q):
    return np.array([z[3] * G_ACC * np.cos(q[0]) + z[4] * G_ACC * np.cos(q[0] + q[1]), z[4] * G_ACC * np.cos(q[0] + q[1])])


def J(l1, l2, q):
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array([[-l1 * s1 - l2 * s12, -l2 * s12], [l1 * c1 + l2 * c12, l2 * c12]])


def plant_accel(arm, t, q, dq, tau, f):
    zt = z_of(arm["m1"], arm["m2"], arm["l1"], arm["l2"])
    km, kc, kg = (arm["aM"] * np.sin(arm["wM"] * t), arm["aC"] * np.sin(arm["wC"] * t), arm["aG"] * np.sin(arm["wG"] * t))
    Mq = M(zt, q) + km * M(Z_NOM, q)
    Cq = C(zt, q, dq) + kc * C(Z_NOM, q, dq)
    Gq = G(zt, q) + kg * G(Z_NOM, q)
    fric = arm["fv"] * dq + arm["fc"] * np.sign(dq)
    return np.linalg.solve(Mq, tau + J(arm["l1"], arm["l2"], q).T @ f - Cq @ dq - Gq - fric)


def sigp(x, r):
    return np.abs(x) ** r * np.sign(x)


CENTRES = -1.5 + 0.5 * np.arange(7)


def controller(k, state, q, dq, qr, dqr, ddqr, dd, ddd):
    e = q - qr
    de = dq - dqr * (1 - dd)
    s = de + k["lam"] * e + k["alpha"] * sigp(e, k["r1"]) + k["beta"] * state["I"]
    x = np.concatenate([q, dq])
    phi = np.exp(-((x[None, :] - CENTRES[:, None]) ** 2).sum(axis=1) / (2 * 10.0**2))
    bracket = (ddqr * (1 - dd) ** 2 - dqr * ddd - k["lam"] * de - k["alpha"] * k["r1"] * np.abs(e) ** (k["r1"] - 1) * de
               - k["beta"] * sigp(e, k["r2"]))
    tau1 = M(Z_NOM, q) @ bracket + C(Z_NOM, q, dq) @ (dq - s) + G(Z_NOM, q)
    tau2 = -k["K1"] * s - k["K2"] * sigp(s, k["sigma"])
    ns = np.linalg.norm(s)
    tau3 = -state["W"].T @ phi - ((state["om"] + k["eta"]) * s / ns if ns > 1e-9 else 0.0)
    return tau1 + tau2 + tau3, e, s, phi


def delay(t, w3):
    return (0.2 + 0.05 * np.sin(t) + 0.06 * np.sin(3 * t) + 0.02 * np.sin(w3 * t),
            0.05 * np.cos(t) + 0.18 * np.cos(3 * t) + 0.02 * w3 * np.cos(w3 * t),
            -0.05 * np.sin(t) - 0.54 * np.sin(3 * t) - 0.02 * w3**2 * np.sin(w3 * t))


MASTER_ARM = dict(m1=2.51, m2=1.32, l1=0.87, l2=0.76, fv=0.3, fc=0.2, aM=0.1, wM=2.0, aC=0.08, wC=3.0, aG=0.05, wG=3.0)
SLAVE_ARM = dict(m1=2.51, m2=1.32, l1=0.87, l2=0.76, fv=0.2, fc=0.1, aM=0.1, wM=2.0, aC=0.1, wC=4.0, aG=0.06, wG=4.0)
MASTER_K = dict(lam=np.array([6.6, 6.1]), alpha=np.array([11.5, 11.8]), beta=np.array([5.15, 3.15]), r1=1.2, r2=0.48,
                K1=np.array([11.8, 11.2]), K2=np.array([8.0, 7.8]), sigma=0.12, Gamma=17.8, mu=0.05, xi=1.1, eta=0.5)
SLAVE_K = dict(lam=np.array([8.5, 7.9]), alpha=np.array([9.5, 9.3]), beta=np.array([3.15, 3.35]), r1=1.3, r2=0.5,
               K1=np.array([12.5, 12.1]), K2=np.array([8.3, 7.8]), sigma=0.12, Gamma=15.8, mu=0.05, xi=0.8, eta=0.5)


def simulate(T: float, h: float) -> dict[str, np.ndarray]:
    """The paper system (no operator force before 10 s) over [0, T] with step h.
    Returns times and the master/slave joint positions at every step."""
    n = int(round(T / h))
    t_hist = np.zeros(n + 1)
    hist = {side: np.zeros((n + 1, 6)) for side in "ms"}
    x = {"m": [np.array([0.1, 0.15]), np.zeros(2)], "s": [np.zeros(2), np.zeros(2)]}
    st = {side: {"I": np.zeros(2), "W": np.zeros((7, 2)), "om": 0.0} for side in "ms"}
    arms, gains = {"m": MASTER_ARM, "s": SLAVE_ARM}, {"m": MASTER_K, "s": SLAVE_K}
    initial_remote = {"m": np.zeros(6), "s": np.array([0.1, 0.15, 0, 0, 0, 0])}  # what each side sees before t = d
    other, w3 = {"m": "s", "s": "m"}, {"m": 8.0, "s": 6.0}  # the master sees d_s (w3 = 8)
    tau = {side: np.zeros(2) for side in "ms"}
    ddq = {side: np.zeros(2) for side in "ms"}  # the arm reports 0 before its first step
    for k in range(n + 1):
        t = k * h
        t_hist[k] = t
        for side in "ms":
            hist[side][k] = np.concatenate([x[side][0], x[side][1], ddq[side]])
        out = {}
        for side in "ms":
            d, dd, ddd = delay(t, w3[side])
            o = other[side]
            tq = t - d
            if tq < 0:
                r = initial_remote[side]
            else:
                r = np.array([np.interp(tq, t_hist[:k + 1], hist[o][:k + 1, i]) for i in range(6)])
            out[side] = controller(gains[side], st[side], *x[side], r[:2], r[2:4], r[4:], dd, ddd)
            tau[side] = out[side][0]
        if k == n:
            break
        for side in "ms":
            arm, (q, dq), u = arms[side], x[side], tau[side]
            f = lambda tt, qq, vv: plant_accel(arm, tt, qq, vv, u, np.zeros(2))  # noqa: E731
            a1 = f(t, q, dq)
            a2 = f(t + h / 2, q + h / 2 * dq, dq + h / 2 * a1)
            a3 = f(t + h / 2, q + h / 2 * (dq + h / 2 * a1), dq + h / 2 * a2)
            a4 = f(t + h, q + h * (dq + h / 2 * a2), dq + h * a3)
            v2, v3, v4 = dq + h / 2 * a1, dq + h / 2 * a2, dq + h * a3
            x[side] = [q + h / 6 * (dq + 2 * v2 + 2 * v3 + v4), dq + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)]
            ddq[side] = f(t + h, *x[side])
            _, e, s, phi = out[side]
            kk = gains[side]
            st[side]["I"] = st[side]["I"] + h * sigp(e, kk["r2"])
            st[side]["W"] = st[side]["W"] + h * kk["Gamma"] * np.outer(phi, s)
            if np.linalg.norm(s) >= kk["mu"]:
                st[side]["om"] += h * kk["xi"] * np.linalg.norm(s)
    return {"time": t_hist, "qm": hist["m"][:, :2], "qs": hist["s"][:, :2]}
