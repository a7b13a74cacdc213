"""The round-trip recurrence against signals built to have it, or to be periodic."""
from __future__ import annotations

import numpy as np
import pytest

from orchestrator.analysis.recurrence import recurrence, round_trip

T0 = 0.4


def test_a_periodic_signal_recurs_with_a_constant_round_trip_and_its_periods_agree():
    t = np.arange(0.0, 30.0, 0.001)
    q = np.sin(2 * np.pi * t / T0)
    rt = round_trip(t, np.full_like(t, 0.2), np.full_like(t, 0.2))
    assert np.allclose(rt[t > 1.0], 0.4, rtol=0, atol=1e-15)
    r = recurrence(t, q, rt, (24.0, 30.0))
    assert r["round_trip_residual"] < 1e-3 and r["best_constant_lag"] == pytest.approx(T0, abs=1e-9)
    for estimate in r["periods"].values():
        assert estimate == pytest.approx(T0, rel=5e-3)


def test_a_time_warped_recurrence_is_no_periodic_orbit():
    # q = sin(2 pi w(t) / T0) with w(t) = t + A sin(W t): q(t) = q(t - RT(t)) with
    # RT(t) = t - w^-1(w(t) - T0), exactly; no constant lag makes it repeat
    t = np.arange(0.0, 30.0, 0.0005)
    w = t + 0.05 * np.sin(3.0 * t)  # monotone: w' = 1 + 0.15 cos(3t) > 0
    q = np.sin(2 * np.pi * w / T0)
    rt = t - np.interp(w - T0, w, t)
    r = recurrence(t, q, rt, (24.0, 30.0))
    assert r["round_trip_residual"] < 1e-3
    assert r["best_constant_lag_residual"] > 0.3
    assert 0.3 < r["round_trip_range"][0] < T0 < r["round_trip_range"][1] < 0.5


def test_the_round_trip_composes_the_two_delays_at_their_own_times():
    t = np.arange(0.0, 10.0, 0.001)
    d_in, d_out = 0.2 + 0.01 * t, 0.1 + 0.0 * t + 0.02 * t
    rt = round_trip(t, d_in, d_out)
    k = 5000
    assert rt[k] == pytest.approx(d_in[k] + (0.1 + 0.02 * (t[k] - d_in[k])), rel=1e-12)

