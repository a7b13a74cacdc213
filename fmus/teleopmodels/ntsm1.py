"""Comparison law NTSM1: nonsingular fast terminal sliding mode (section IV-B).

After Yang, Hua and Guan, "Adaptive fuzzy finite-time coordination control for
networked nonlinear bilateral teleoperation" (IEEE Trans. Fuzzy Systems, 2014),
with the fuzzy approximator replaced by the RBF network of the proposed law and
the reaching law (16)-(20) of the proposed law, so that only the surface differs:

* ``s = e' + l1 e + l2 b(e)``, with ``b(e) = sig(e)^gamma`` where ``|e| >= eps``
  and the smooth patch ``r1 e + r2 sign(e) e^2`` inside (``r1 = (2 - gamma)
  eps^(gamma-1)``, ``r2 = (gamma - 1) eps^(gamma-2)``), which keeps ``b'`` finite;
* ``tau = M0 [qr'' - l1 e' - l2 b'(e) e'] + C0 (q' - s) + G0 + tau2 + tau3``.

The law was designed for a constant delay: it takes ``e' = q' - qr'`` and the
received acceleration ``qr''`` as they are, and uses neither ``d'`` nor ``d''``.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import copysign
from typing import List, Tuple

from .arm import Vec2
from .sliding import LawOutput, RbfNetwork, ReachingGains, received_error, sliding_torque


@dataclass(frozen=True)
class Ntsm1Gains:
    """Surface gains (MODEL-NOTES starting values) and the shared reaching gains."""

    l1: Vec2 = (5.0, 5.0)
    l2: Vec2 = (3.0, 3.0)
    gamma: float = 0.6
    eps: float = 0.02
    reach: ReachingGains = ReachingGains()


def patched_power(x: float, gamma: float, eps: float) -> Tuple[float, float]:
    """``(b(x), b'(x))``: ``sig(x)^gamma`` for ``|x| >= eps``, else the quadratic patch
    that meets it with equal value and slope at ``|x| = eps`` (0 < gamma < 1)."""
    ax = abs(x)
    if ax >= eps:
        return copysign(ax ** gamma, x), gamma * ax ** (gamma - 1.0)
    r1 = (2.0 - gamma) * eps ** (gamma - 1.0)
    r2 = (gamma - 1.0) * eps ** (gamma - 2.0)
    return r1 * x + r2 * x * ax, r1 + 2.0 * r2 * ax


def ntsm1_law(k: Ntsm1Gains, net: RbfNetwork, q: Vec2, dq: Vec2, qr: Vec2, dqr: Vec2, ddqr: Vec2,
              W: List[List[float]], omega: float) -> LawOutput:
    """Evaluate NTSM1 with the adaptive states ``W``, ``omega``."""
    (e1, e2), (de1, de2), ar = received_error(q, dq, qr, dqr, ddqr, 0.0, 0.0)
    b1, db1 = patched_power(e1, k.gamma, k.eps)
    b2, db2 = patched_power(e2, k.gamma, k.eps)
    s1 = de1 + k.l1[0] * e1 + k.l2[0] * b1
    s2 = de2 + k.l1[1] * e2 + k.l2[1] * b2
    a1 = ar[0] - (k.l1[0] + k.l2[0] * db1) * de1
    a2 = ar[1] - (k.l1[1] + k.l2[1] * db2) * de2
    tau, phi = sliding_torque(k.reach, net, q, dq, (a1, a2), (dq[0] - s1, dq[1] - s2), (s1, s2), W, omega)
    return LawOutput(tau, (e1, e2), (s1, s2), phi)
