"""Dynamics of a planar n-link arm in a vertical plane: point masses at the distal end
of each link, the model of :mod:`.arm` for any number of links.

Conventions (those of :mod:`.arm`)
----------------------------------
* ``q[0]`` is measured from the horizontal, ``q[k]`` relative to link ``k - 1`` (rad);
  the absolute angle of link ``k`` is ``theta_k = q[0] + ... + q[k]``.
* Mass ``m_k`` (kg) sits at the far end of link ``k`` (length ``l_k``, m); the links
  themselves are massless. Gravity acts along -y.
* Tip position ``x = sum l_k cos theta_k``, ``y = sum l_k sin theta_k``.
* Equation of motion: ``M(q) q'' + h(q, q') + G(q) + F_fric(q') = tau + J(q)^T F``, ``F``
  the Cartesian force on the tip (N), ``tau`` the joint torques (N m),
  ``F_fric = fv q' + fc sign(q')``.

With mass ``i`` at ``p_i`` and ``J_i = dp_i/dq``: ``M = sum m_i J_i^T J_i``,
``h = sum m_i J_i^T a_i`` with ``a_i = -sum_{k <= i} l_k theta_k'^2 (cos theta_k, sin theta_k)``
(the velocity-product part of ``p_i''``), and ``G = sum m_i g J_i^T e_y``, the gradient
of ``V = sum_k c_k g sin theta_k`` with ``c_k = l_k (m_k + ... + m_n)``. For two links
these are :mod:`.arm`'s ``M``, ``C q'`` and ``G`` with ``z`` from the masses.

Vectors are tuples, joint 1 first; plain Python, since n is small and this runs four
times per RK4 substep.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from math import copysign, cos, sin, sqrt
from typing import Sequence, Tuple

Vec = Tuple[float, ...]


@dataclass(frozen=True)
class ChainParams:
    """One arm: ``masses`` (kg, at each link's far end), ``lengths`` (m), gravity ``g``
    (m/s^2), viscous ``fv`` (N m s/rad) and Coulomb ``fc`` (N m) friction per joint."""

    masses: Vec
    lengths: Vec
    g: float = 9.8
    fv: Vec = ()
    fc: Vec = ()

    @property
    def n(self) -> int:
        return len(self.lengths)

    @cached_property
    def coefficients(self) -> Vec:
        """The gravity coefficients :func:`gravity_coefficients` (kg m), computed once."""
        return gravity_coefficients(self.masses, self.lengths)


def absolute_angles(q: Sequence[float]) -> list[float]:
    """``theta_k = q_1 + ... + q_k`` (rad)."""
    out, total = [], 0.0
    for qk in q:
        total += qk
        out.append(total)
    return out


def gravity_coefficients(masses: Sequence[float], lengths: Sequence[float]) -> Vec:
    """``c_k = l_k (m_k + ... + m_n)`` (kg m): what link ``k``'s angle lifts."""
    out, beyond = [], 0.0
    for m, l in zip(reversed(masses), reversed(lengths)):
        beyond += m
        out.append(l * beyond)
    return tuple(reversed(out))


def gravity(coefficients: Sequence[float], g: float, q: Sequence[float]) -> Vec:
    """``G_j = sum_{k >= j} c_k g cos theta_k`` (N m)."""
    theta = absolute_angles(q)
    out, total = [], 0.0
    for c, th in zip(reversed(coefficients), reversed(theta)):
        total += c * g * cos(th)
        out.append(total)
    return tuple(reversed(out))


def potential_energy(p: ChainParams, q: Sequence[float]) -> float:
    """``V = sum c_k g sin theta_k`` (J): zero with every link horizontal."""
    return sum(ck * p.g * sin(th) for ck, th in zip(p.coefficients, absolute_angles(q)))


def tip(lengths: Sequence[float], q: Sequence[float]) -> Tuple[float, float]:
    """The tip position (m)."""
    theta = absolute_angles(q)
    return (sum(l * cos(th) for l, th in zip(lengths, theta)), sum(l * sin(th) for l, th in zip(lengths, theta)))


def inertia(p: ChainParams, q: Sequence[float]) -> list[list[float]]:
    """``M(q)`` (kg m^2): ``M_jr = sum_i m_i sum_{k=j..i} sum_{s=r..i} l_k l_s cos(theta_k - theta_s)``."""
    n, l, theta = p.n, p.lengths, absolute_angles(q)
    cosd = [[cos(theta[k] - theta[s]) for s in range(n)] for k in range(n)]
    m = [[0.0] * n for _ in range(n)]
    for j in range(n):
        for r in range(j, n):
            total = 0.0
            for i in range(r, n):
                total += p.masses[i] * sum(l[k] * l[s] * cosd[k][s] for k in range(j, i + 1) for s in range(r, i + 1))
            m[j][r] = m[r][j] = total
    return m


def velocity_terms(p: ChainParams, q: Sequence[float], dq: Sequence[float]) -> Vec:
    """``h(q, q')`` (N m): the Coriolis and centripetal torques,
    ``h_j = -sum_i m_i sum_{k=j..i} sum_{s<=i} l_k l_s theta_s'^2 sin(theta_s - theta_k)``."""
    n, l, theta, omega = p.n, p.lengths, absolute_angles(q), absolute_angles(dq)
    out = []
    for j in range(n):
        total = 0.0
        for i in range(j, n):
            total -= p.masses[i] * sum(l[k] * l[s] * omega[s] * omega[s] * sin(theta[s] - theta[k])
                                       for k in range(j, i + 1) for s in range(i + 1))
        out.append(total)
    return tuple(out)


def tip_torques(lengths: Sequence[float], q: Sequence[float], force: Sequence[float]) -> Vec:
    """``J^T F`` (N m) of a force ``F`` (N) on the tip: ``sum_{k>=j} l_k (-sin theta_k F_x + cos theta_k F_y)``."""
    theta = absolute_angles(q)
    out, total = [], 0.0
    for l, th in zip(reversed(lengths), reversed(theta)):
        total += l * (-sin(th) * force[0] + cos(th) * force[1])
        out.append(total)
    return tuple(reversed(out))


def kinetic_energy(p: ChainParams, q: Sequence[float], dq: Sequence[float]) -> float:
    """``q'^T M q' / 2`` (J)."""
    m = inertia(p, q)
    return 0.5 * sum(dq[j] * m[j][r] * dq[r] for j in range(p.n) for r in range(p.n))


def solve_spd(m: list[list[float]], b: Sequence[float]) -> list[float]:
    """``x`` with ``m x = b`` for a symmetric positive definite ``m`` (Cholesky)."""
    n = len(b)
    low = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1):
            s = m[i][j] - sum(low[i][k] * low[j][k] for k in range(j))
            low[i][j] = sqrt(s) if i == j else s / low[j][j]
    y = []
    for i in range(n):
        y.append((b[i] - sum(low[i][k] * y[k] for k in range(i))) / low[i][i])
    x = [0.0] * n
    for i in reversed(range(n)):
        x[i] = (y[i] - sum(low[k][i] * x[k] for k in range(i + 1, n))) / low[i][i]
    return x


def acceleration(p: ChainParams, q: Sequence[float], dq: Sequence[float], tau: Sequence[float],
                 force: Sequence[float]) -> Vec:
    """``q'' = M^-1 (tau + J^T F - h - G - F_fric)`` (rad/s^2)."""
    h = velocity_terms(p, q, dq)
    g = gravity(p.coefficients, p.g, q)
    f = tip_torques(p.lengths, q, force)
    rhs = [tau[j] + f[j] - h[j] - g[j] - p.fv[j] * dq[j] - p.fc[j] * (copysign(1.0, dq[j]) if dq[j] != 0.0 else 0.0)
           for j in range(p.n)]
    return tuple(solve_spd(inertia(p, q), rhs))


def rk4_step(p: ChainParams, h: float, q: Vec, dq: Vec, tau: Vec, force: Vec,
             substeps: int = 1) -> Tuple[Vec, Vec]:
    """Advance the arm by ``h`` (s) with ``tau`` and ``force`` held: classical RK4 in
    ``substeps`` equal substeps. Returns ``(q, dq)``."""
    dt = h / substeps
    half = 0.5 * dt
    for _ in range(substeps):
        a = acceleration(p, q, dq, tau, force)
        q2 = tuple(x + half * v for x, v in zip(q, dq))
        v2 = tuple(v + half * acc for v, acc in zip(dq, a))
        b = acceleration(p, q2, v2, tau, force)
        q3 = tuple(x + half * v for x, v in zip(q, v2))
        v3 = tuple(v + half * acc for v, acc in zip(dq, b))
        c = acceleration(p, q3, v3, tau, force)
        q4 = tuple(x + dt * v for x, v in zip(q, v3))
        v4 = tuple(v + dt * acc for v, acc in zip(dq, c))
        d = acceleration(p, q4, v4, tau, force)
        s6 = dt / 6.0
        q = tuple(x + s6 * (v1 + 2.0 * w2 + 2.0 * w3 + w4) for x, v1, w2, w3, w4 in zip(q, dq, v2, v3, v4))
        dq = tuple(v + s6 * (k1 + 2.0 * k2 + 2.0 * k3 + k4) for v, k1, k2, k3, k4 in zip(dq, a, b, c, d))
    return q, dq

