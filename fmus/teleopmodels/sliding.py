"""What the sliding-mode laws share: the received error, the torque, the adaptive laws.

Every sliding-mode controller here (the proposed law, NTSM1, NTSM2) is the same
machine around a different surface ``s``. For side i with local joint state
``(q, q')`` and the remote signal as received, ``qr = q_j(t - d)`` with its
derivatives, a law:

1. forms the error and its derivatives with :func:`received_error`;
2. evaluates its surface ``s`` and the joint acceleration ``a`` that keeps ``s``
   still on the nominal model (the bracket of eq. 15), plus the velocity ``v`` that
   multiplies ``C0`` (``q' - s`` for a surface of the form ``e' + f(e)``, which makes
   ``s' = M^-1 (-C s + ...)`` and so uses the skew symmetry of ``M' - 2C``);
3. applies :func:`sliding_torque`: ``tau = M0 a + C0 v + G0`` (eq. 15)
   ``- K1 s - K2 sig(s)^sigma`` (eq. 16) ``- W^T phi - (omega + eta) s / (||s|| + delta)``
   (eq. 17, ``delta = 0`` for the paper's law; ``s = 0`` switches the term off);
4. advances ``W_hat`` and ``omega_hat`` by :class:`Estimates` (eqs. 18, 20).

``M0, C0, G0`` are the nominal model of :mod:`teleopmodels.arm`.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from math import copysign, cos, exp, sin, sqrt
from typing import List, Sequence, Tuple

from .arm import Vec2, Z


def sig(x: float, r: float) -> float:
    """``sig(x)^r = |x|^r sign(x)`` (paper, after eq. 12); continuous for r > 0."""
    return copysign(abs(x) ** r, x) if x != 0.0 else 0.0


def norm2(a: float, b: float) -> float:
    """Euclidean norm of a 2-vector."""
    return sqrt(a * a + b * b)


class RbfNetwork:
    """Gaussian RBF layer ``phi_j(x) = exp(-||x - c_j||^2 / (2 b^2))`` (typo 6 fixed).

    Node j (0-based) has the centre ``c0 + j dc`` in every input dimension and the
    common width b. Defaults (MODEL-NOTES): 7 nodes, ``c0 = -1.5``, ``dc = 0.5``,
    ``b = 10``, input ``[q1, q2, q1', q2']``.
    """

    def __init__(self, nodes: int = 7, c0: float = -1.5, dc: float = 0.5, b: float = 10.0) -> None:
        if nodes < 1 or b <= 0.0:
            raise ValueError(f"RBF network needs nodes >= 1 and b > 0 (got {nodes}, {b})")
        self.centres: Tuple[float, ...] = tuple(c0 + j * dc for j in range(nodes))
        self.inv_2b2 = 1.0 / (2.0 * b * b)
        self._terms: dict[int, Tuple[Tuple[float, float], ...]] = {}

    def __call__(self, x: Sequence[float]) -> List[float]:
        # Every centre is the same in all dimensions, so
        # ||x - c||^2 = sum x_i^2 - 2 c sum x_i + n c^2: two sums serve all nodes, and
        # (2 c, n c^2) are computed once per input size. The sums run left to right from
        # 0.0 (not with sum(), which Python 3.12 made compensated: the C twin adds plainly).
        s1 = s2 = 0.0
        for xi in x:
            s1 += xi
            s2 += xi * xi
        n = len(x)
        terms = self._terms.get(n)
        if terms is None:
            terms = self._terms[n] = tuple((2.0 * c, n * c * c) for c in self.centres)
        k = self.inv_2b2
        return [exp(-(s2 - tc * s1 + nc2) * k) for tc, nc2 in terms]


@dataclass(frozen=True)
class ReachingGains:
    """Gains of eqs. (16)-(20) and the nominal model; defaults are the master side of
    section IV. The comparison laws NTSM1 and NTSM2 reuse them, so that only the
    surface differs."""

    K1: Vec2 = (11.8, 11.2)
    K2: Vec2 = (8.0, 7.8)
    sigma: float = 0.12
    Gamma: float = 17.8
    mu: float = 0.05
    xi: float = 1.1
    eta: float = 0.5
    #: Boundary layer of eq. (17): ``s / (||s|| + delta)``; 0 is the paper's law.
    delta: float = 0.0
    #: ``||s|| + delta`` at or below which the switching term of eq. (17) is off (typo 8).
    s_eps: float = 1e-9
    z_nom: Z = (2.5, 0.7, 0.8, 3.0, 0.8)
    g: float = 9.8


@dataclass(frozen=True)
class LawOutput:
    """One evaluation of a law: torque (N m), error (rad), surface s, phi (RBF layer)."""

    tau: Vec2
    e: Vec2
    s: Vec2
    phi: List[float]


def received_error(q: Vec2, dq: Vec2, qr: Vec2, dqr: Vec2, ddqr: Vec2, d_rate: float,
                   d_accel: float) -> Tuple[Vec2, Vec2, Vec2]:
    """``e = q - qr`` (rad), ``e' = q' - qr' (1 - d')`` (rad/s), eqs. (10)-(11), and the
    second derivative of the received signal ``q_j(t - d(t))``,
    ``qr'' (1 - d')^2 - qr' d''`` (rad/s^2). A law designed for a constant delay
    passes ``d' = d'' = 0``."""
    one_m = 1.0 - d_rate
    e = (q[0] - qr[0], q[1] - qr[1])
    de = (dq[0] - dqr[0] * one_m, dq[1] - dqr[1] * one_m)
    ref = (ddqr[0] * one_m * one_m - dqr[0] * d_accel, ddqr[1] * one_m * one_m - dqr[1] * d_accel)
    return e, de, ref


def sliding_torque(k: ReachingGains, net: RbfNetwork, q: Vec2, dq: Vec2, a: Vec2, v: Vec2,
                   s: Vec2, W: List[List[float]], omega: float) -> Tuple[Vec2, List[float]]:
    """``tau = M0 a + C0 v + G0 - K1 s - K2 sig(s)^sigma - W^T phi - (omega + eta) s / (||s|| + delta)``
    (N m), with ``phi`` the RBF layer at ``[q; q']``; returns ``(tau, phi)``."""
    # inertia, coriolis and gravity of teleopmodels.arm written out, term by term in
    # their order (the same bits: tests/test_ntsm.py checks it against them)
    z, g = k.z_nom, k.g
    c2 = z[2] * cos(q[1])
    m11, m12, m22 = z[0] + z[1] + 2.0 * c2, z[1] + c2, z[1]
    h = z[2] * sin(q[1])
    g12 = z[4] * g * cos(q[0] + q[1])
    s1, s2 = s
    t1 = m11 * a[0] + m12 * a[1] + -h * dq[1] * v[0] + -h * (dq[0] + dq[1]) * v[1] + (z[3] * g * cos(q[0]) + g12)
    t2 = m12 * a[0] + m22 * a[1] + h * dq[0] * v[0] + 0.0 * v[1] + g12
    t1 -= k.K1[0] * s1 + k.K2[0] * sig(s1, k.sigma)
    t2 -= k.K1[1] * s2 + k.K2[1] * sig(s2, k.sigma)
    phi = net((q[0], q[1], dq[0], dq[1]))
    for pj, wj in zip(phi, W):
        t1 -= wj[0] * pj
        t2 -= wj[1] * pj
    den = norm2(s1, s2) + k.delta
    if den > k.s_eps:
        gain = (omega + k.eta) / den
        t1 -= gain * s1
        t2 -= gain * s2
    return (t1, t2), phi


@dataclass
class Estimates:
    """The adaptive states W_hat (nodes x 2) and omega_hat (N m), both 0 at the start."""

    W: List[List[float]] = field(default_factory=lambda: [[0.0, 0.0] for _ in range(7)])
    omega: float = 0.0

    def advance(self, k: ReachingGains, phi: Sequence[float], s: Vec2, h: float) -> None:
        """Explicit Euler over h seconds with the sample held: ``W' = Gamma phi s^T`` (18),
        ``omega' = xi ||s||`` if ``||s|| >= mu``, else 0 (the dead zone of 20)."""
        s1, s2 = s
        gh = k.Gamma * h
        for pj, wj in zip(phi, self.W):
            wj[0] += gh * pj * s1
            wj[1] += gh * pj * s2
        ns = norm2(s1, s2)
        if ns >= k.mu:
            self.omega += h * k.xi * ns

    def w_norm(self) -> float:
        """Frobenius norm of W_hat (summed left to right, as the C twin does)."""
        total = 0.0
        for a, b in self.W:
            total += a * a + b * b
        return sqrt(total)
