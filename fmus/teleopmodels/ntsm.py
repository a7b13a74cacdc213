"""The proposed controller: integral nonsingular terminal sliding mode, eqs. (10)-(20).

For side i with local joint state ``(q, q')`` and the remote signal received through
the channel, ``qr = q_j(t - d)``, ``qr' = q_j'(t - d)``, ``qr'' = q_j''(t - d)``:

* ``e = q - qr`` and ``e' = q' - qr' (1 - d')``                         (10), (11)
* ``s = e' + lambda e + alpha sig(e)^r1 + beta int_0^t sig(e)^r2``       (12), typo 4
* ``tau1 = M0 [qr'' (1-d')^2 - qr' d'' - lambda e' - alpha r1 |e|^(r1-1) e'
  - beta sig(e)^r2] + C0 (q' - s) + G0``                                  (15)
* ``tau2 = -K1 s - K2 sig(s)^sigma``                                      (16)
* ``tau3 = -W^T phi - (omega + eta) s / ||s||`` (``-W^T phi`` if ``||s|| <= s_eps``) (17)
* ``W' = Gamma phi s^T``; ``omega' = xi ||s||`` if ``||s|| >= mu`` else 0 (18), (20)

The controller is sampled: the law is evaluated at a communication point and its
torque held until the next one; the integral term and the adaptive laws are then
advanced over the step by explicit Euler with the values of that sample.
``M0, C0, G0`` are the nominal model (``z_nom``), see :mod:`teleopmodels.arm`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from math import sqrt
from typing import List

from .arm import Vec2, Z, coriolis, gravity, inertia
from .sliding import RbfNetwork, norm2, sig


@dataclass(frozen=True)
class NtsmGains:
    """Gains of eqs. (12)-(20); defaults are the master side of section IV."""

    lam: Vec2 = (6.6, 6.1)
    alpha: Vec2 = (11.5, 11.8)
    beta: Vec2 = (5.15, 3.15)
    r1: float = 1.2
    r2: float = 0.48
    K1: Vec2 = (11.8, 11.2)
    K2: Vec2 = (8.0, 7.8)
    sigma: float = 0.12
    Gamma: float = 17.8
    mu: float = 0.05
    xi: float = 1.1
    eta: float = 0.5
    #: ``||s||`` at or below which the switching term of eq. (17) is off (typo 8).
    s_eps: float = 1e-9
    z_nom: Z = (2.5, 0.7, 0.8, 3.0, 0.8)
    g: float = 9.8


@dataclass(frozen=True)
class LawOutput:
    """One evaluation of the law: torque (N m), error (rad), surface s (rad/s), phi."""

    tau: Vec2
    e: Vec2
    s: Vec2
    phi: List[float]


def ntsm_law(k: NtsmGains, net: RbfNetwork, q: Vec2, dq: Vec2, qr: Vec2, dqr: Vec2,
             ddqr: Vec2, d_rate: float, d_accel: float, integral: Vec2,
             W: List[List[float]], omega: float) -> LawOutput:
    """Evaluate eqs. (10)-(17) with the internal states ``integral``, ``W``, ``omega``."""
    one_m = 1.0 - d_rate
    e1, e2 = q[0] - qr[0], q[1] - qr[1]
    de1, de2 = dq[0] - dqr[0] * one_m, dq[1] - dqr[1] * one_m
    s1 = de1 + k.lam[0] * e1 + k.alpha[0] * sig(e1, k.r1) + k.beta[0] * integral[0]
    s2 = de2 + k.lam[1] * e2 + k.alpha[1] * sig(e2, k.r1) + k.beta[1] * integral[1]
    # Bracket of eq. (15): the reference acceleration minus the surface's own terms.
    a1 = (ddqr[0] * one_m * one_m - dqr[0] * d_accel - k.lam[0] * de1
          - k.alpha[0] * k.r1 * abs(e1) ** (k.r1 - 1.0) * de1 - k.beta[0] * sig(e1, k.r2))
    a2 = (ddqr[1] * one_m * one_m - dqr[1] * d_accel - k.lam[1] * de2
          - k.alpha[1] * k.r1 * abs(e2) ** (k.r1 - 1.0) * de2 - k.beta[1] * sig(e2, k.r2))
    m11, m12, m22 = inertia(k.z_nom, q[1])
    c11, c12, c21, c22 = coriolis(k.z_nom, q[1], dq[0], dq[1])
    g1, g2 = gravity(k.z_nom, k.g, q[0], q[1])
    v1, v2 = dq[0] - s1, dq[1] - s2
    t1 = m11 * a1 + m12 * a2 + c11 * v1 + c12 * v2 + g1
    t2 = m12 * a1 + m22 * a2 + c21 * v1 + c22 * v2 + g2
    t1 -= k.K1[0] * s1 + k.K2[0] * sig(s1, k.sigma)
    t2 -= k.K1[1] * s2 + k.K2[1] * sig(s2, k.sigma)
    phi = net((q[0], q[1], dq[0], dq[1]))
    for pj, wj in zip(phi, W):
        t1 -= wj[0] * pj
        t2 -= wj[1] * pj
    ns = norm2(s1, s2)
    if ns > k.s_eps:
        gain = (omega + k.eta) / ns
        t1 -= gain * s1
        t2 -= gain * s2
    return LawOutput((t1, t2), (e1, e2), (s1, s2), phi)


@dataclass
class AdaptiveState:
    """Internal states of the law: ``int sig(e)^r2`` (rad^r2 s), W_hat (nodes x 2), omega_hat."""

    integral: Vec2 = (0.0, 0.0)
    W: List[List[float]] = field(default_factory=lambda: [[0.0, 0.0] for _ in range(7)])
    omega: float = 0.0

    def advance(self, k: NtsmGains, out: LawOutput, h: float) -> None:
        """Explicit Euler over a step of h seconds with the sample ``out`` held:
        the integral term, eq. (18) and the dead-zone law (20)."""
        e1, e2 = out.e
        s1, s2 = out.s
        self.integral = (self.integral[0] + h * sig(e1, k.r2), self.integral[1] + h * sig(e2, k.r2))
        gh = k.Gamma * h
        for pj, wj in zip(out.phi, self.W):
            wj[0] += gh * pj * s1
            wj[1] += gh * pj * s2
        ns = norm2(s1, s2)
        if ns >= k.mu:
            self.omega += h * k.xi * ns

    def w_norm(self) -> float:
        """Frobenius norm of W_hat."""
        return sqrt(sum(a * a + b * b for a, b in self.W))
