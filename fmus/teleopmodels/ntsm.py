"""The proposed controller: integral nonsingular terminal sliding mode, eqs. (10)-(20).

With the received error of :func:`teleopmodels.sliding.received_error`
(``e = q - qr``, ``e' = q' - qr' (1 - d')``, eqs. 10-11, and the received
acceleration ``ar = qr'' (1-d')^2 - qr' d''``):

* ``s = e' + lambda e + alpha sig(e)^r1 + beta int_0^t sig(e)^r2``       (12), typo 4
* ``tau1 = M0 [ar - lambda e' - alpha r1 |e|^(r1-1) e' - beta sig(e)^r2] + C0 (q' - s) + G0``  (15)
* ``tau2``, ``tau3`` and the adaptive laws (16)-(20): :mod:`teleopmodels.sliding`.

The controller is sampled: the law is evaluated at a communication point and its
torque held until the next one; the integral term and the adaptive laws are then
advanced over the step by explicit Euler with the values of that sample.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import List

from .arm import Vec2
from .sliding import Estimates, LawOutput, RbfNetwork, ReachingGains, received_error, sig, sliding_torque


@dataclass(frozen=True)
class NtsmGains:
    """Surface gains of eq. (12); defaults are the master side of section IV."""

    lam: Vec2 = (6.6, 6.1)
    alpha: Vec2 = (11.5, 11.8)
    beta: Vec2 = (5.15, 3.15)
    r1: float = 1.2
    r2: float = 0.48
    reach: ReachingGains = ReachingGains()


def ntsm_law(k: NtsmGains, net: RbfNetwork, q: Vec2, dq: Vec2, qr: Vec2, dqr: Vec2,
             ddqr: Vec2, d_rate: float, d_accel: float, integral: Vec2,
             W: List[List[float]], omega: float) -> LawOutput:
    """Evaluate eqs. (10)-(17) with the internal states ``integral``, ``W``, ``omega``."""
    (e1, e2), (de1, de2), ar = received_error(q, dq, qr, dqr, ddqr, d_rate, d_accel)
    s1 = de1 + k.lam[0] * e1 + k.alpha[0] * sig(e1, k.r1) + k.beta[0] * integral[0]
    s2 = de2 + k.lam[1] * e2 + k.alpha[1] * sig(e2, k.r1) + k.beta[1] * integral[1]
    # Bracket of eq. (15): the received acceleration minus the surface's own terms.
    a1 = ar[0] - k.lam[0] * de1 - k.alpha[0] * k.r1 * abs(e1) ** (k.r1 - 1.0) * de1 - k.beta[0] * sig(e1, k.r2)
    a2 = ar[1] - k.lam[1] * de2 - k.alpha[1] * k.r1 * abs(e2) ** (k.r1 - 1.0) * de2 - k.beta[1] * sig(e2, k.r2)
    tau, phi = sliding_torque(k.reach, net, q, dq, (a1, a2), (dq[0] - s1, dq[1] - s2), (s1, s2), W, omega)
    return LawOutput(tau, (e1, e2), (s1, s2), phi)


@dataclass
class NtsmState:
    """Internal states of the law: ``int sig(e)^r2`` (rad^r2 s) and the adaptive estimates."""

    integral: Vec2 = (0.0, 0.0)
    est: Estimates = field(default_factory=Estimates)

    def advance(self, k: NtsmGains, out: LawOutput, h: float) -> None:
        """Explicit Euler over a step of h seconds with the sample ``out`` held."""
        e1, e2 = out.e
        self.integral = (self.integral[0] + h * sig(e1, k.r2), self.integral[1] + h * sig(e2, k.r2))
        self.est.advance(k.reach, out.phi, out.s, h)
