"""DelayChannel: a known input comes out as u(t - d(t)); d, d', d'' are the profile's."""
from __future__ import annotations

import numpy as np
import pytest

from conftest import Single
from orchestrator.slave import SlaveError
from teleopmodels.delay import DelayModel, Retune
from teleopmodels.kinds import DelayKind

H = 1e-3
PROFILE = {"delay_kind": 1, "d0": 0.2, "a[1]": 0.05, "a[2]": 0.06, "a[3]": 0.02, "w[1]": 1.0, "w[2]": 3.0, "w[3]": 8.0}
Y0 = {f"y0[{i}]": -1.0 - i for i in range(1, 7)}
SLOPES = np.array([1.0, -2.0, 0.5, 3.0, -0.25, 1.5])
OMEGA = 5.0


def _drive(fmu, signal, T: float = 3.0, tune: dict[int, float] | None = None):
    """Step a channel with u = signal(t), setting d0 to ``tune[k]`` before step k;
    return output times and (y, delay, rate, accel)."""
    tune = tune or {}
    ch = Single(fmu, {**PROFILE, **Y0})
    names = [f"u[{i}]" for i in range(1, 7)]
    outs = [f"y[{i}]" for i in range(1, 7)] + ["delay", "delay_rate", "delay_accel"]
    ch.set_many(dict(zip(names, signal(0.0))))
    ch.start()
    times, rows = [0.0], [ch.get(*outs)]
    n = int(round(T / H))
    for k in range(n):
        ch.set_many(dict(zip(names, signal(k * H))))  # the input at the start of the step
        if k in tune:
            ch.set_many({"d0": tune[k]})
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


RATE = (1 - (0.05 * 1 + 0.06 * 3 + 0.02 * 8)) / 2  # the retune rate of PROFILE: (1 - sum |a w|) / 2


def _moved(t: np.ndarray) -> np.ndarray:
    """d0 over time when set to 0.6 before the step from 4.5 s and to 0.15 before the one from 8.5 s."""
    up = np.minimum(0.2 + RATE * np.clip(t - 4.5, 0, None), 0.6)
    return np.where(t <= 8.5, up, np.maximum(0.6 - RATE * (t - 8.5), 0.15))


@pytest.mark.parametrize("model", ["DelayChannel", "DelayChannelC"])
def test_a_retuned_d0_moves_at_its_rate_and_the_signal_never_runs_backwards(fmus, model):
    # a ramp through the channel, d0 raised past what its history kept at the start
    # (first forgotten at about 4.1 s, again at about 7.9 s) and lowered again
    t, out = _drive(fmus[model], lambda s: list(SLOPES * s), T=9.0, tune={4500: 0.6, 8500: 0.15})
    sines = 0.05 * np.sin(t) + 0.06 * np.sin(3 * t) + 0.02 * np.sin(8 * t)
    d0 = _moved(t)
    np.testing.assert_allclose(out[:, 6] - sines, d0, atol=1e-12)
    moving = np.gradient(d0, t)
    dd = 0.05 * np.cos(t) + 0.18 * np.cos(3 * t) + 0.16 * np.cos(8 * t)
    inside = (np.abs(moving) == 0) | (np.abs(np.abs(moving) - RATE) < 1e-9)  # off the corners of the move
    np.testing.assert_allclose(out[inside, 7], (dd + moving)[inside], atol=1e-9)
    assert np.abs(out[:, 7]).max() < 1.0
    seen = t - out[:, 6] >= 0
    np.testing.assert_allclose(out[seen, :6], (t[seen] - out[seen, 6])[:, None] * SLOPES, atol=1e-11)
    assert np.all(np.diff(out[seen, 0]) > 0)  # the received ramp slows, never reverses


def test_the_c_twin_retunes_to_the_bit(fmus):
    signal = lambda s: [np.sin(OMEGA * s + i) for i in range(6)]  # noqa: E731
    tune = {700: 0.45, 1200: 0.3, 1500: 0.3, 1900: 0.13}
    _, python = _drive(fmus["DelayChannel"], signal, tune=tune)
    _, c = _drive(fmus["DelayChannelC"], signal, tune=tune)
    assert np.array_equal(python, c)


@pytest.mark.parametrize("model", ["DelayChannel", "DelayChannelC"])
def test_a_retuned_d0_that_would_make_the_delay_negative_fails_the_step(fmus, model, caplog):
    with pytest.raises(SlaveError, match=r"fmi2DoStep.* at t = 0\.05 s"):
        _drive(fmus[model], lambda s: [0.0] * 6, T=0.1, tune={50: 0.1})  # below sum |a| = 0.13
    assert "d0 must be at least sum |a[i]|" in caplog.text and "0.1" in caplog.text


def test_retune_moves_linearly_and_stays():
    move = Retune.move(0.25, 0.75, 1.0, 0.25)  # binary-exact numbers: exact answers
    assert move.end == 3.0
    assert move.at(1.0) == (0.25, 0.25) and move.at(1.5) == (0.375, 0.25)
    assert move.at(3.0) == (0.75, 0.0) and move.at(9.0) == (0.75, 0.0)
    down = Retune.move(0.75, 0.5, 0.0, 0.5)
    assert down.rate == -0.5 and down.end == 0.5 and down.at(0.25) == (0.625, -0.5)
    assert DelayModel(w=(1.0, 3.0, 8.0)).retune_rate() == RATE
    assert DelayModel(kind=DelayKind.CONSTANT).retune_rate() == 0.5
