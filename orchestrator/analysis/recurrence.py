"""Is a bilateral loop's oscillation periodic, or does it repeat with the round trip?

Under a time-varying delay each arm follows the other's delayed motion, so a motion
that the loop hands back and forth recurs after one round trip *as it is at that
time*: ``q(t) ~ q(t - RT(t))`` with ``RT(t) = d_sm(t) + d_ms(t - d_sm(t))`` (the
master receives at ``t`` what the slave did at ``t - d_sm(t)``, which followed what
the master did ``d_ms`` before that). A periodic orbit would instead repeat after a
constant period. :func:`recurrence` measures both on a recorded window: the relative
RMS residual of the round-trip recurrence, and the best constant lag with its
residual; and three period estimates, which agree for a periodic signal and not for a
time-warped one (twice the mean time between crossings of the mean, the first peak
of the autocorrelation, the peak of the spectrum).

Run on a result folder: ``python -m orchestrator.analysis.recurrence
results/paper/timeseries.csv [--side master|slave] [--joint 2] [--window 24 30]``;
the signal is the side's plant's ``q[joint]`` and the delays the two channels'
``delay`` outputs, as the scenario's analysis section names them.
"""
from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np


def round_trip(t: np.ndarray, d_in: np.ndarray, d_out: np.ndarray) -> np.ndarray:
    """The round trip ``RT(t) = d_in(t) + d_out(t - d_in(t))`` (s) seen from one side,
    ``d_in`` the delay of what it receives and ``d_out`` of what it sends (the master:
    ``d_sm``, ``d_ms``), sampled on ``t`` and interpolated linearly between samples."""
    return d_in + np.interp(t - d_in, t, d_out)


def _relative_residual(q: np.ndarray, lagged: np.ndarray) -> float:
    spread = np.sqrt(np.mean((q - q.mean()) ** 2))
    return float(np.sqrt(np.mean((q - lagged) ** 2)) / spread)


def recurrence(t: np.ndarray, q: np.ndarray, rt: np.ndarray, window: tuple[float, float],
               lags: np.ndarray | None = None) -> dict:
    """The recurrence of ``q`` over ``window`` (s): ``round_trip_residual``, the RMS of
    ``q(t) - q(t - RT(t))`` over the RMS of ``q`` about its mean; the constant lag (s)
    with the smallest such residual over ``lags`` (default 0.1-1 s by 1 ms) and that
    residual; the mean round trip; the three period estimates (s)."""
    m = (t >= window[0]) & (t <= window[1])
    tw, qw = t[m], q[m]
    residual_rt = _relative_residual(qw, np.interp(tw - rt[m], t, q))
    lags = np.arange(0.1, 1.0 + 1e-9, 0.001) if lags is None else lags
    residuals = np.array([_relative_residual(qw, np.interp(tw - lag, t, q)) for lag in lags])
    best = int(np.argmin(residuals))
    return {"window": list(window), "round_trip_mean": float(rt[m].mean()),
            "round_trip_range": [float(rt[m].min()), float(rt[m].max())],
            "round_trip_residual": residual_rt, "best_constant_lag": float(lags[best]),
            "best_constant_lag_residual": float(residuals[best]), "periods": periods(tw, qw)}


def periods(t: np.ndarray, q: np.ndarray) -> dict:
    """Three period estimates (s) of ``q`` on uniform samples ``t``: ``crossings``
    (twice the mean time between crossings of its mean), ``autocorrelation`` (the lag of
    the first peak after the first zero) and ``spectrum`` (the inverse frequency of the
    largest peak of the periodogram, mean removed)."""
    x = q - q.mean()
    dt = float(t[1] - t[0])
    sign = np.signbit(x)
    crossings = t[1:][sign[1:] != sign[:-1]]
    by_crossings = 2.0 * float(np.mean(np.diff(crossings))) if len(crossings) > 2 else None
    ac = np.correlate(x, x, mode="full")[len(x) - 1:]
    below = np.flatnonzero(ac < 0.0)
    by_ac = None
    if len(below):
        k = below[0] + int(np.argmax(ac[below[0]:len(x) // 2]))
        by_ac = k * dt
    power = np.abs(np.fft.rfft(x)) ** 2
    freqs = np.fft.rfftfreq(len(x), dt)
    k = 1 + int(np.argmax(power[1:]))
    return {"crossings": by_crossings, "autocorrelation": by_ac, "spectrum": float(1.0 / freqs[k])}


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m orchestrator.analysis.recurrence", description=__doc__.split("\n\n")[0])
    parser.add_argument("timeseries", type=Path, help="a run's timeseries.csv (with both channels' delay recorded)")
    parser.add_argument("--side", choices=("master", "slave"), default="master")
    parser.add_argument("--joint", type=int, default=2)
    parser.add_argument("--window", type=float, nargs=2, default=(24.0, 30.0), metavar=("START", "END"))
    args = parser.parse_args(argv)
    run = json.loads((args.timeseries.parent / "run.json").read_text())
    scenario = json.loads(Path(run["scenario"]["file"]).read_text())
    an = scenario["analysis"]
    with open(args.timeseries, newline="") as f:
        names = next(csv.reader(f))  # quoted names (commas, quotes) read back whole
    data = np.loadtxt(args.timeseries, delimiter=",", skiprows=1)
    col = {n: data[:, i] for i, n in enumerate(names)}
    t = col["time"]
    other = "slave" if args.side == "master" else "master"
    rt = round_trip(t, col[f"{an[args.side]['channel']}.delay"], col[f"{an[other]['channel']}.delay"])
    q = col[f"{an[args.side]['plant']}.q[{args.joint}]"]
    print(json.dumps(recurrence(t, q, rt, tuple(args.window)), indent=2))


if __name__ == "__main__":
    main()
