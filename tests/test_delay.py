"""DelayChannel: a known input comes out as u(t - d(t)); d, d', d'' are the profile's."""
from __future__ import annotations

import numpy as np

from conftest import Single
from teleopmodels.delay import DelayModel
from teleopmodels.kinds import DelayKind

H = 1e-3
PROFILE = {"delay_kind": 1, "d0": 0.2, "a[1]": 0.05, "a[2]": 0.06, "a[3]": 0.02, "w[1]": 1.0, "w[2]": 3.0, "w[3]": 8.0}
Y0 = {f"y0[{i}]": -1.0 - i for i in range(1, 7)}
SLOPES = np.array([1.0, -2.0, 0.5, 3.0, -0.25, 1.5])
OMEGA = 5.0


def _drive(fmu, signal, T: float = 3.0):
    """Step a channel with u = signal(t); return output times and (y, delay, rate, accel)."""
    ch = Single(fmu, {**PROFILE, **Y0})
    names = [f"u[{i}]" for i in range(1, 7)]
    outs = [f"y[{i}]" for i in range(1, 7)] + ["delay", "delay_rate", "delay_accel"]
    ch.set_many(dict(zip(names, signal(0.0))))
    ch.start()
    times, rows = [0.0], [ch.get(*outs)]
    n = int(round(T / H))
    for k in range(n):
        ch.set_many(dict(zip(names, signal(k * H))))  # the input at the start of the step
        ch.step_to((k + 1) * H)
        times.append((k + 1) * H)
        rows.append(ch.get(*outs))
    ch.close()
    return np.array(times), np.array(rows)


def test_ramp_comes_out_delayed_exactly(fmus):
    t, out = _drive(fmus["DelayChannel"], lambda s: list(SLOPES * s))
    d = out[:, 6]
    seen = t - d >= 0
    # linear interpolation reproduces a ramp up to rounding
    np.testing.assert_allclose(out[seen, :6], (t[seen] - d[seen])[:, None] * SLOPES, atol=1e-12)


def test_sine_comes_out_delayed_within_the_interpolation_bound(fmus):
    t, out = _drive(fmus["DelayChannel"], lambda s: [np.sin(OMEGA * s + i) for i in range(6)])
    d = out[:, 6]
    seen = t - d >= 0
    expected = np.sin(OMEGA * (t[seen] - d[seen])[:, None] + np.arange(6))
    bound = H**2 * OMEGA**2 / 8  # linear interpolation error of a sine sampled every H
    assert np.abs(out[seen, :6] - expected).max() <= bound * 1.01


def test_delay_outputs_match_the_analytic_profile(fmus):
    t, out = _drive(fmus["DelayChannel"], lambda s: [0.0] * 6)
    d = 0.2 + 0.05 * np.sin(t) + 0.06 * np.sin(3 * t) + 0.02 * np.sin(8 * t)
    dd = 0.05 * np.cos(t) + 0.18 * np.cos(3 * t) + 0.16 * np.cos(8 * t)
    ddd = -0.05 * np.sin(t) - 0.54 * np.sin(3 * t) - 1.28 * np.sin(8 * t)
    np.testing.assert_allclose(out[:, 6], d, atol=1e-14)
    np.testing.assert_allclose(out[:, 7], dd, atol=1e-13)
    np.testing.assert_allclose(out[:, 8], ddd, atol=1e-12)


def test_y0_is_output_until_the_first_sample_arrives(fmus):
    t, out = _drive(fmus["DelayChannel"], lambda s: list(SLOPES * (s + 10.0)), T=0.5)
    before = t - out[:, 6] < 0
    assert before.sum() > 100  # about the first 0.2 s
    np.testing.assert_array_equal(out[before, :6], np.tile([-1.0 - i for i in range(1, 7)], (before.sum(), 1)))
    assert np.all(out[~before, 0] >= 10.0)  # from then on, real samples


def test_constant_delay_model():
    m = DelayModel(kind=DelayKind.CONSTANT, d0=0.15)
    assert m.derivatives(3.7) == (0.15, 0.0, 0.0)
    assert m.upper_bound() == 0.15
