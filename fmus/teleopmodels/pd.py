"""Comparison laws PD1 and PD2: PD-like teleoperation controllers (section IV-B).

* PD1, P+damping (Nuno, Basanez, Ortega, Spong, "Position tracking for nonlinear
  teleoperators with variable time delay", IJRR 2009):
  ``tau = G0(q) - K e - B q'`` with ``e = q - qr``. With D the upper bound of the
  delays, the closed loop is stable when ``4 B_m B_s > (D_m^2 + D_s^2) K_m K_s``
  (:func:`p_damping_stable`).
* PD2, PD+damping (Hua and Liu, IEEE T-RO 2010; Nuno's PD-like form):
  ``tau = G0(q) - K e - D (q' - qr') - B q'``; PD1 is PD2 with ``D = 0``.

``G0`` is the gravity of the nominal model; ``qr``, ``qr'`` are the remote signals as
received. Neither law uses the received acceleration nor the delay's derivatives.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from .arm import Vec2, Z, gravity


@dataclass(frozen=True)
class PdGains:
    """Gains per joint: K (N m/rad), D and B (N m s/rad); defaults are PD2's starting values."""

    K: Vec2 = (40.0, 40.0)
    D: Vec2 = (4.0, 4.0)
    B: Vec2 = (10.0, 10.0)
    z_nom: Z = (2.5, 0.7, 0.8, 3.0, 0.8)
    g: float = 9.8


def joint_pd(k: Sequence[float], d: Sequence[float], b: Sequence[float], g0: Sequence[float],
             q: Sequence[float], dq: Sequence[float], qr: Sequence[float],
             dqr: Sequence[float]) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """PD+damping for any number of joints, ``(tau, e)``: ``tau = G0 - K e - D (q' - qr') - B q'``
    (N m; ``G0`` the gravity compensation at ``q``), ``e = q - qr`` (rad)."""
    e = tuple(x - xr for x, xr in zip(q, qr))
    tau = tuple(g - kj * ej - dj * (v - vr) - bj * v for g, kj, ej, dj, v, vr, bj in zip(g0, k, e, d, dq, dqr, b))
    return tau, e


def pd_law(k: PdGains, q: Vec2, dq: Vec2, qr: Vec2, dqr: Vec2) -> tuple[Vec2, Vec2]:
    """``(tau, e)``: ``tau = G0(q) - K (q - qr) - D (q' - qr') - B q'`` (N m), ``e = q - qr`` (rad)."""
    return joint_pd(k.K, k.D, k.B, gravity(k.z_nom, k.g, q[0], q[1]), q, dq, qr, dqr)


def p_damping_stable(K_m: float, B_m: float, D_m: float, K_s: float, B_s: float, D_s: float) -> bool:
    """Nuno et al.'s delay-dependent condition for P+damping: ``4 B_m B_s > (D_m^2 + D_s^2) K_m K_s``,
    with ``D_m``, ``D_s`` the upper bounds (s) of the delays."""
    return 4.0 * B_m * B_s > (D_m * D_m + D_s * D_s) * K_m * K_s
