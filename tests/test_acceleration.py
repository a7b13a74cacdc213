"""The acceleration fed forward by eq. (15): what the arm publishes (end of step or
step average), and what the controller does with it (as received, low-passed,
estimated from the received velocity, or left out); the filter they use."""
from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import Single
from teleopmodels.filters import FirstOrder

H = 0.001


def test_the_filter_gives_the_exact_step_response_and_a_ramps_slope():
    T, dt = 0.01, 0.0007
    step = FirstOrder(T)
    step.update(0.0, 0.0)
    for n in range(1, 200):
        step.update(dt, 1.0)
        assert step.y == pytest.approx(-math.expm1(-n * dt / T), rel=1e-12, abs=1e-15)
    ramp = FirstOrder(T)
    for n in range(400):  # u = 3 t: y settles 3 T behind and its slope on 3
        ramp.update(dt if n else 0.0, 3.0 * n * dt)
    assert ramp.rate == pytest.approx(3.0, rel=1e-9)
    assert 3.0 * 399 * dt - ramp.y == pytest.approx(3.0 * dt / -math.expm1(-dt / T) - 3.0 * dt, rel=1e-9)


def test_the_arm_publishes_the_step_average_acceleration_when_asked(fmus):
    arms = {mode: Single(fmus["TwoLinkArm"], {"q0[1]": 0.3, "ddq_mode": mode}) for mode in (0, 1)}
    arms["C"] = Single(fmus["TwoLinkArmC"], {"q0[1]": 0.3, "ddq_mode": 1})  # the C twin, same option
    for arm in arms.values():
        arm.set_many({"tau[1]": 5.0, "tau[2]": -2.0})
        arm.start()
    for k in range(1, 50):
        before = {m: a.get("dq[1]", "dq[2]") for m, a in arms.items()}
        for a in arms.values():
            a.step_to(k * H)
        end, avg = (arms[m].get("dq[1]", "dq[2]", "ddq[1]", "ddq[2]") for m in (0, 1))
        assert end[:2] == avg[:2]  # the same motion: only the published ddq differs
        h = k * H - (k - 1) * H  # the step size the FMU was given
        assert avg[2:] == [(end[j] - before[1][j]) / h for j in (0, 1)]
        assert all(abs(x - y) > 0 for x, y in zip(end[2:], avg[2:]))  # the end-of-step value is another number
        assert arms["C"].get("dq[1]", "dq[2]", "ddq[1]", "ddq[2]") == avg  # bit for bit
    for a in arms.values():
        a.close()


def _controller(fmu, params: dict, dqr, ddqr, steps: int) -> list[list[float]]:
    """The torque after each of ``steps`` 1 ms steps, with the received velocity and
    acceleration given as functions of time."""
    c = Single(fmu, {"K2[1]": 0.0, "K2[2]": 0.0, **params})  # no near-sign term: smooth torques
    inputs = lambda t: {"q[1]": 0.1, "q[2]": 0.2, "qr[1]": 0.1 + 0.01 * t, "qr[2]": 0.2,  # noqa: E731
                        "dqr[1]": dqr(t), "dqr[2]": 0.0, "ddqr[1]": ddqr(t), "ddqr[2]": 0.0}
    c.set_many(inputs(0.0))
    c.start()
    out = []
    for k in range(1, steps + 1):
        c.set_many(inputs(k * H))
        c.step_to(k * H)
        out.append(c.get("tau[1]", "tau[2]"))
    c.close()
    return out


@pytest.mark.parametrize("model", ["NtsmController", "Ntsm1Controller", "Ntsm2Controller"])
def test_the_received_acceleration_sources(fmus, model):
    fmu, a = fmus[model], 2.0  # the remote arm accelerates at 2 rad/s2
    as_input = _controller(fmu, {}, lambda t: a * t, lambda t: a, 100)
    # a zero source is the law fed a zero acceleration
    assert _controller(fmu, {"ddqr_source": 3}, lambda t: a * t, lambda t: a, 100) == \
        _controller(fmu, {}, lambda t: a * t, lambda t: 0.0, 100)
    # a constant input through the low-pass is the input from the first sample on
    assert _controller(fmu, {"ddqr_source": 1, "ddqr_filter": 0.01}, lambda t: a * t, lambda t: a, 100) == as_input
    # from the received velocity: the ramp's slope once the differentiator has settled
    from_velocity = _controller(fmu, {"ddqr_source": 2, "ddqr_filter": 0.005}, lambda t: a * t, lambda t: 0.0, 100)
    np.testing.assert_allclose(from_velocity[-1], as_input[-1], rtol=1e-6)
    assert abs(from_velocity[0][0] - as_input[0][0]) > 1e-3  # and not before


def test_a_bad_acceleration_source_fails_initialization(fmus):
    for params in ({"ddqr_source": 7}, {"ddqr_source": 1, "ddqr_filter": 0.0}):
        c = Single(fmus["NtsmController"], params)
        with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
            c.start()
