"""The hand-model operator (issue 15): its reference trajectory, and its step response
against the closed form of a damped second-order system, as a function and as an FMU."""
from __future__ import annotations

from math import cos, exp, sin, sqrt

import numpy as np
import pytest

from conftest import Single
from teleopmodels.arm import tip_position
from teleopmodels.hand import HandParams, Move, hand_step, reference

P = HandParams()
Q0 = (0.3, 0.6)


def test_a_minimum_jerk_move_starts_and_ends_at_rest_and_is_half_way_at_half_time():
    moves = [Move(1.0, 2.0, 1.0, -0.5), Move(4.0, 1.0, 0.0, 0.0)]
    x0 = (0.2, 0.4)
    assert reference(moves, x0, 0.5) == ((0.2, 0.4), (0.0, 0.0))
    (x, y), (vx, vy) = reference(moves, x0, 2.0)
    assert x == pytest.approx(0.6) and y == pytest.approx(-0.05)
    assert vx == pytest.approx(15 / 8 * 0.8 / 2.0)  # peak speed 15/8 of the mean
    for t in (1.0, 3.0, 4.0, 5.0):
        assert reference(moves, x0, t)[1] == pytest.approx((0.0, 0.0), abs=1e-12)
    assert reference(moves, x0, 3.5)[0] == (1.0, -0.5)
    assert reference(moves, x0, 6.0)[0] == (0.0, 0.0)
    # the velocity is the derivative of the position
    for t in np.linspace(1.01, 4.99, 37):
        (a, _), _ = reference(moves, x0, t - 1e-6)
        (b, _), _ = reference(moves, x0, t + 1e-6)
        assert reference(moves, x0, t)[1][0] == pytest.approx((b - a) / 2e-6, rel=1e-5, abs=1e-6)


def test_a_step_of_duration_zero_is_a_step():
    assert reference([Move(1.0, 0.0, 2.0, 3.0)], (0.0, 0.0), 1.0) == ((2.0, 3.0), (0.0, 0.0))
    assert reference([Move(1.0, 0.0, 2.0, 3.0)], (0.0, 0.0), 0.999) == ((0.0, 0.0), (0.0, 0.0))


def closed_form(t: float, x0: float, target: float, clamp: float) -> tuple[float, float]:
    """Position and velocity of ``m x'' + (b + bg) x' + (k + kg) x = k target + kg clamp``
    from rest at ``x0`` (underdamped)."""
    k, c = P.k + P.kg, P.b + P.bg
    rest = (P.k * target + P.kg * clamp) / k
    w = sqrt(k / P.m)
    zeta = c / (2 * sqrt(k * P.m))
    wd = w * sqrt(1 - zeta * zeta)
    decay = (x0 - rest) * exp(-zeta * w * t)
    return rest + decay * (cos(wd * t) + zeta * w / wd * sin(wd * t)), -decay * w * w / wd * sin(wd * t)


def _rk4_error(h: float) -> float:
    """Largest error of the hand's position over 1 s against the closed form, handle clamped."""
    x0, target = (1.3, 0.85), (1.3, 0.65)
    xh, vh = x0, (0.0, 0.0)
    moves = [Move(0.0, 0.0, *target)]
    worst = 0.0
    n = round(1.0 / h)
    for k in range(n):
        xh, vh = hand_step(P, moves, x0, k * h, h, xh, vh, x0, (0.0, 0.0))
        worst = max(worst, abs(xh[1] - closed_form((k + 1) * h, x0[1], target[1], x0[1])[0]), abs(xh[0] - x0[0]))
    return worst


def test_the_hand_step_response_is_the_closed_form_to_rk4s_order():
    """RK4's global error is of fourth order in the step: under ``(w h)^4`` of the 0.2 m
    step at 1 ms (``w = sqrt((k + kg) / m)``), and 16 times smaller at half the step."""
    w = sqrt((P.k + P.kg) / P.m)
    coarse, fine = _rk4_error(1e-3), _rk4_error(5e-4)
    assert coarse < (w * 1e-3) ** 4 * 0.2
    assert 12 < coarse / fine < 20


def test_the_hand_operator_fmu_follows_the_closed_form(fmus):
    """The FMU, stepped at 1 ms with the master held at q0: its hand position and its
    force on the master tip, ``kg (x_h - x_m) + bg x_h'``, against the closed form."""
    x0 = tip_position(0.87, 0.76, *Q0)
    target = x0[1] - 0.2
    fmu = Single(fmus["HandOperator"], {"moves": 1, "move_start[1]": 0.0, "move_duration[1]": 0.0,
                                         "move_x[1]": x0[0], "move_y[1]": target})
    fmu.set_many({"q[1]": Q0[0], "q[2]": Q0[1]})
    fmu.start()
    w = sqrt((P.k + P.kg) / P.m)
    try:
        assert fmu.get("x_hand[1]", "x_hand[2]", "F[1]", "F[2]") == pytest.approx([*x0, 0.0, 0.0], abs=1e-15)
        for k in range(1, 1001):
            fmu.step_to(k * 1e-3)
            xh, yh, fx, fy, ry = fmu.get("x_hand[1]", "x_hand[2]", "F[1]", "F[2]", "x_ref[2]")
            y, vy = closed_form(k * 1e-3, x0[1], target, x0[1])
            assert yh == pytest.approx(y, abs=(w * 1e-3) ** 4 * 0.2)
            assert fy == pytest.approx(P.kg * (y - x0[1]) + P.bg * vy, abs=(w * 1e-3) ** 4 * 0.2 * (P.kg + P.bg * w))
            assert xh == pytest.approx(x0[0], abs=1e-15) and fx == pytest.approx(0.0, abs=1e-9)
            assert ry == target
    finally:
        fmu.close()


def test_while_drag_is_true_the_reference_is_the_pointer_held(fmus):
    """No moves; from 0.1 s on ``drag`` is true and ``x_drag`` 0.2 m below the tip: the
    hand's step response is the closed form's, 0.1 s later, and its reference the pointer."""
    x0 = tip_position(0.87, 0.76, *Q0)
    target = x0[1] - 0.2
    fmu = Single(fmus["HandOperator"])
    fmu.set_many({"q[1]": Q0[0], "q[2]": Q0[1]})
    fmu.start()
    w = sqrt((P.k + P.kg) / P.m)
    try:
        for k in range(1, 601):
            if k == 101:  # before the step from 0.1 s
                fmu.set_many({"x_drag[1]": x0[0], "x_drag[2]": target})
                fmu.slave._fmu.setBoolean([fmu.vars["drag"].valueReference], [True])
            fmu.step_to(k * 1e-3)
            yh, rx, ry = fmu.get("x_hand[2]", "x_ref[1]", "x_ref[2]")
            if k <= 100:
                assert yh == x0[1] and ry == x0[1]  # at rest on the initial tip
            else:
                assert yh == pytest.approx(closed_form((k - 100) * 1e-3, x0[1], target, x0[1])[0],
                                           abs=(w * 1e-3) ** 4 * 0.2)
                assert (rx, ry) == (x0[0], target)
    finally:
        fmu.close()
