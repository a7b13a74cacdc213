"""Comparison law NTSM2: the classic nonsingular terminal sliding mode (section IV-B).

After Feng, Yu and Man, "Non-singular terminal sliding mode control of rigid
manipulators" (Automatica, 2002), with the RBF compensation and the reaching law
(16)-(20) of the proposed law, so that only the surface differs:

* ``s = e + sig(e')^rho / beta`` with ``rho = p/q``, ``1 < rho < 2`` (rad);
* ``tau = M0 [ar - (beta / rho) sig(e')^(2 - rho)] + C0 q' + G0 + tau2 + tau3``.

On ``s = 0`` the error obeys ``e' = -sig(beta e)^(1/rho)`` and reaches zero in finite
time; the exponent ``2 - rho > 0`` keeps the law free of the singularity of the
plain terminal surface. Unlike the surfaces of the form ``e' + f(e)``, ``s`` is not
a velocity, so the ``C0`` term takes ``q'`` (no ``-C0 s``). It uses the received error
and acceleration of the proposed law (``d'``, ``d''`` included).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import List

from .arm import Vec2
from .sliding import LawOutput, RbfNetwork, ReachingGains, received_error, sig, sliding_torque


@dataclass(frozen=True)
class Ntsm2Gains:
    """Surface gains (our choice, see the README) and the shared reaching gains."""

    beta: Vec2 = (10.0, 10.0)
    rho: float = 5.0 / 3.0
    reach: ReachingGains = ReachingGains()


def ntsm2_law(k: Ntsm2Gains, net: RbfNetwork, q: Vec2, dq: Vec2, qr: Vec2, dqr: Vec2, ddqr: Vec2,
              d_rate: float, d_accel: float, W: List[List[float]], omega: float) -> LawOutput:
    """Evaluate NTSM2 with the adaptive states ``W``, ``omega``."""
    (e1, e2), (de1, de2), ar = received_error(q, dq, qr, dqr, ddqr, d_rate, d_accel)
    s1 = e1 + sig(de1, k.rho) / k.beta[0]
    s2 = e2 + sig(de2, k.rho) / k.beta[1]
    a1 = ar[0] - k.beta[0] / k.rho * sig(de1, 2.0 - k.rho)
    a2 = ar[1] - k.beta[1] / k.rho * sig(de2, 2.0 - k.rho)
    tau, phi = sliding_torque(k.reach, net, q, dq, (a1, a2), dq, (s1, s2), W, omega)
    return LawOutput(tau, (e1, e2), (s1, s2), phi)
