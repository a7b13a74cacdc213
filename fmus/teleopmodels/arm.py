"""Dynamics of the planar 2-link arm of the paper (section IV, with MODEL-NOTES fixes).

Conventions
-----------
* ``q1`` is measured from the horizontal, ``q2`` relative to link 1 (rad).
* Tip position ``x = l1 cos q1 + l2 cos(q1+q2)``, ``y = l1 sin q1 + l2 sin(q1+q2)``;
  gravity acts along -y.
* Equation of motion: ``M(q) q'' + C(q, q') q' + G(q) + F_fric(q') = tau + J(q)^T F``
  where ``F`` is the Cartesian force on the tip (N) and ``tau`` the joint torque (N m).
* ``z = (z1..z5)`` with ``z1 = (m1+m2) l1^2``, ``z2 = m2 l2^2``, ``z3 = m2 l1 l2``
  (typo 1 of MODEL-NOTES: the paper prints ``2 m2 l1 l2``), ``z4 = (m1+m2) l1``,
  ``z5 = m2 l2``.
* Gravity (typo 2): ``G1 = z4 g cos q1 + z5 g cos(q1+q2)``, ``G2 = z5 g cos(q1+q2)``.
* Friction (typo 3): viscous plus Coulomb, ``F_fric = fv q' + fc sign(q')``.

Matrices are returned as flat tuples in row order: ``(a11, a12, a21, a22)``; the
symmetric inertia matrix as ``(M11, M12, M22)``.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import copysign, cos, sin
from typing import Tuple

from .kinds import Uncertainty

Vec2 = Tuple[float, float]
Z = Tuple[float, float, float, float, float]


def z_from_masses(m1: float, m2: float, l1: float, l2: float) -> Z:
    """Lumped parameters (z1..z5) of the arm from link masses (kg) and lengths (m)."""
    return ((m1 + m2) * l1 * l1, m2 * l2 * l2, m2 * l1 * l2, (m1 + m2) * l1, m2 * l2)


def inertia(z: Z, q2: float) -> Tuple[float, float, float]:
    """Inertia matrix ``(M11, M12, M22)`` in kg m^2; it depends on q2 only."""
    c2 = z[2] * cos(q2)
    return (z[0] + z[1] + 2.0 * c2, z[1] + c2, z[1])


def coriolis(z: Z, q2: float, dq1: float, dq2: float) -> Tuple[float, float, float, float]:
    """Coriolis/centripetal matrix ``C(q, q')`` (row order), with ``M' - 2C`` skew."""
    h = z[2] * sin(q2)
    return (-h * dq2, -h * (dq1 + dq2), h * dq1, 0.0)


def gravity(z: Z, g: float, q1: float, q2: float) -> Vec2:
    """Gravity torque ``G(q)`` in N m (q1 from the horizontal)."""
    g12 = z[4] * g * cos(q1 + q2)
    return (z[3] * g * cos(q1) + g12, g12)


def potential_energy(z: Z, g: float, q1: float, q2: float) -> float:
    """Potential energy (J) whose gradient is :func:`gravity`; zero with both links horizontal."""
    return z[3] * g * sin(q1) + z[4] * g * sin(q1 + q2)


def kinetic_energy(z: Z, q2: float, dq1: float, dq2: float) -> float:
    """Kinetic energy ``q'^T M q' / 2`` (J)."""
    m11, m12, m22 = inertia(z, q2)
    return 0.5 * (m11 * dq1 * dq1 + 2.0 * m12 * dq1 * dq2 + m22 * dq2 * dq2)


def jacobian(l1: float, l2: float, q1: float, q2: float) -> Tuple[float, float, float, float]:
    """Tip Jacobian ``d(x, y)/dq`` (m/rad), row order."""
    s1, c1 = sin(q1), cos(q1)
    s12, c12 = sin(q1 + q2), cos(q1 + q2)
    return (-l1 * s1 - l2 * s12, -l2 * s12, l1 * c1 + l2 * c12, l2 * c12)


def tip_position(l1: float, l2: float, q1: float, q2: float) -> Vec2:
    """Cartesian tip position (m) in the base frame."""
    return (l1 * cos(q1) + l2 * cos(q1 + q2), l1 * sin(q1) + l2 * sin(q1 + q2))


def sign(x: float) -> float:
    """Sign with ``sign(0) = 0`` (the Coulomb term vanishes at rest)."""
    return copysign(1.0, x) if x != 0.0 else 0.0


@dataclass(frozen=True)
class ArmParams:
    """Physical parameters of one arm and of its time-varying uncertainty.

    ``fv``/``fc``: viscous (N m s/rad) and Coulomb (N m) friction per joint.
    ``aM, wM, aC, wC, aG, wG``: amplitude (1) and angular frequency (rad/s) of the
    uncertainty terms of M, C and G, built on the nominal model ``z_nom``.
    """

    m1: float = 2.51
    m2: float = 1.32
    l1: float = 0.87
    l2: float = 0.76
    g: float = 9.8
    fv: Vec2 = (0.3, 0.3)
    fc: Vec2 = (0.2, 0.2)
    uncertainty: Uncertainty = Uncertainty.ADDITIVE
    aM: float = 0.1
    wM: float = 2.0
    aC: float = 0.08
    wC: float = 3.0
    aG: float = 0.05
    wG: float = 3.0
    z_nom: Z = (2.5, 0.7, 0.8, 3.0, 0.8)

    @property
    def z_true(self) -> Z:
        return z_from_masses(self.m1, self.m2, self.l1, self.l2)


def effective_z(p: ArmParams, z_true: Z, t: float) -> Tuple[Z, Z, Z]:
    """The z of M, of C and of G at time t, uncertainty included.

    M, C and G are linear in z, so ``M(z_true) + aM sin(wM t) M(z_nom)`` is exactly
    ``M(z_true + aM sin(wM t) z_nom)``; likewise C and G. The literal mode uses
    ``(1 + a sin(w t)) z_nom``.
    """
    mode = p.uncertainty
    if mode == Uncertainty.NONE:
        return z_true, z_true, z_true
    zn = p.z_nom
    km, kc, kg = p.aM * sin(p.wM * t), p.aC * sin(p.wC * t), p.aG * sin(p.wG * t)
    if mode == Uncertainty.LITERAL:
        return _combine(zn, km, zn), _combine(zn, kc, zn), _combine(zn, kg, zn)
    return _combine(z_true, km, zn), _combine(z_true, kc, zn), _combine(z_true, kg, zn)


def _combine(base: Z, k: float, zn: Z) -> Z:
    """``base + k zn`` (written out: a generator here costs more than the arm)."""
    return (base[0] + k * zn[0], base[1] + k * zn[1], base[2] + k * zn[2], base[3] + k * zn[3], base[4] + k * zn[4])


def _accel(p: ArmParams, zs: Tuple[Z, Z, Z], q1: float, q2: float, dq1: float, dq2: float,
           tau: Vec2, force: Vec2) -> Vec2:
    # inertia, coriolis, gravity, jacobian and sign written out, term by term in their
    # order (the same bits: tests/test_arm.py checks it against them), since this runs
    # five times per step and a Python call costs more than its arithmetic here
    zm, zc, zg = zs
    c2 = zm[2] * cos(q2)
    m11, m12, m22 = zm[0] + zm[1] + 2.0 * c2, zm[1] + c2, zm[1]
    h = zc[2] * sin(q2)
    g = p.g
    s1, c1, q12 = sin(q1), cos(q1), q1 + q2
    s12, c12 = sin(q12), cos(q12)
    g12 = zg[4] * g * c12
    l1, l2 = p.l1, p.l2
    fv, fc = p.fv, p.fc
    r1 = (tau[0] + (-l1 * s1 - l2 * s12) * force[0] + (l1 * c1 + l2 * c12) * force[1] - -h * dq2 * dq1
          - -h * (dq1 + dq2) * dq2 - (zg[3] * g * c1 + g12)
          - fv[0] * dq1 - fc[0] * (copysign(1.0, dq1) if dq1 != 0.0 else 0.0))
    r2 = (tau[1] + -l2 * s12 * force[0] + l2 * c12 * force[1] - h * dq1 * dq1 - g12
          - fv[1] * dq2 - fc[1] * (copysign(1.0, dq2) if dq2 != 0.0 else 0.0))
    det = m11 * m22 - m12 * m12
    return ((m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det)


def acceleration(p: ArmParams, z_true: Z, t: float, q: Vec2, dq: Vec2,
                 tau: Vec2, force: Vec2) -> Vec2:
    """Joint acceleration ``M^-1 (tau + J^T F - C q' - G - F_fric)`` at time t (s).

    ``z_true`` is passed in (``p.z_true``) so the stepping loop does not recompute it.
    """
    return _accel(p, effective_z(p, z_true, t), q[0], q[1], dq[0], dq[1], tau, force)


def rk4_step(p: ArmParams, z_true: Z, t: float, h: float, q: Vec2, dq: Vec2,
             tau: Vec2, force: Vec2, substeps: int = 1) -> Tuple[Vec2, Vec2, Vec2]:
    """Advance the arm from t to t+h with ``tau`` and ``force`` held (zero-order hold).

    Fixed-step classical RK4 with ``substeps`` equal substeps. Returns
    ``(q, dq, ddq)`` at t+h, ``ddq`` evaluated at the new state with the held inputs.
    """
    dt = h / substeps
    q1, q2 = q
    v1, v2 = dq
    z_end = effective_z(p, z_true, t)
    for i in range(substeps):
        ts = t + i * dt
        hd = 0.5 * dt
        z0, z_mid, z_end = z_end, effective_z(p, z_true, ts + hd), effective_z(p, z_true, ts + dt)
        a1, a2 = _accel(p, z0, q1, q2, v1, v2, tau, force)
        w1, w2 = v1 + hd * a1, v2 + hd * a2
        b1, b2 = _accel(p, z_mid, q1 + hd * v1, q2 + hd * v2, w1, w2, tau, force)
        x1, x2 = v1 + hd * b1, v2 + hd * b2
        c1, c2 = _accel(p, z_mid, q1 + hd * w1, q2 + hd * w2, x1, x2, tau, force)
        u1, u2 = v1 + dt * c1, v2 + dt * c2
        d1, d2 = _accel(p, z_end, q1 + dt * x1, q2 + dt * x2, u1, u2, tau, force)
        s6 = dt / 6.0
        q1 += s6 * (v1 + 2.0 * w1 + 2.0 * x1 + u1)
        q2 += s6 * (v2 + 2.0 * w2 + 2.0 * x2 + u2)
        v1 += s6 * (a1 + 2.0 * b1 + 2.0 * c1 + d1)
        v2 += s6 * (a2 + 2.0 * b2 + 2.0 * c2 + d2)
    ddq = _accel(p, z_end, q1, q2, v1, v2, tau, force)
    return (q1, q2), (v1, v2), ddq
