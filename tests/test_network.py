"""Packet mode of the DelayChannel: exact delivery, stale packets, loss rates,
reproducible random streams, communication points on every delivery, the d' and
d'' estimates, trace replay, and agreement with the continuous mode."""
from __future__ import annotations

import json
import random
from math import sqrt

import numpy as np
import pytest

from conftest import SCENARIOS, Single
from orchestrator.runner import load_system, simulate
from teleopmodels.delay import DelayModel
from teleopmodels.kinds import JitterKind, LossKind
from teleopmodels.network import TRACES, DelayEstimator, Jitter, Loss, PacketLink, synthetic_trace
from teleopmodels.timebase import TICKS_PER_SECOND as NS

PACKET = {"mode": 1, "send_period": 0.001}
MS = 1_000_000


class Host:
    """Steps one DelayChannel like the master algorithm: to the next 1 ms grid point,
    or earlier to the channel's next_event_time (extra grid points on request)."""

    def __init__(self, fmus, params, grid_ns=MS):
        self.c = Single(fmus["DelayChannel"], params)
        self.grid, self.ticks = grid_ns, 0
        self.events: list[int] = []

    def run(self, stop_ns, u=lambda t: 0.0, tune=None):
        """Rows of the outputs at every point; ``tune[tick]``: parameters set before
        the step from that tick (a point of the grid)."""
        c, tune = self.c, tune or {}
        c.set_many({"u[1]": u(0.0)})
        c.start()
        rows = []
        while self.ticks < stop_ns:
            ne = c.get("next_event_time")[0]
            event = round(ne * NS) if ne != float("inf") else stop_ns
            self.events.append(event)
            nxt = min((self.ticks // self.grid + 1) * self.grid, event, stop_ns)
            c.set_many({"u[1]": u(self.ticks / NS), **tune.get(self.ticks, {})})
            c.step_to(nxt / NS)
            self.ticks = nxt
            rows.append((nxt, *c.get("y[1]", "delay", "delay_rate", "packets_sent", "packets_delivered",
                                     "packets_lost", "packets_stale")))
        c.close()
        return rows


def test_a_packet_sent_at_t_is_delivered_at_exactly_t_plus_delay_with_its_value(fmus):
    host = Host(fmus, {**PACKET, "delay_kind": 0, "d0": 0.2003})
    rows = host.run(300 * MS, u=lambda t: 1000.0 * t)  # u = the send time in ms
    by_tick = {r[0]: r for r in rows}
    for k in range(0, 90):  # packet k sent at k ms, due at k ms + 200.3 ms
        due = k * MS + 200_300_000
        assert due in by_tick, f"no communication point at the delivery of packet {k}"
        assert by_tick[due][1] == float(k)  # the value sent at k ms
        assert by_tick[due][2] == pytest.approx(0.2003, abs=1e-12)  # age of the packet output
        before = max(t for t in by_tick if t < due)  # the point before: still the previous packet
        assert by_tick[before][1] == (float(k - 1) if k else 0.0)


def test_a_packet_that_arrives_after_a_newer_one_is_dropped(fmus, tmp_path):
    trace = tmp_path / "reorder.csv"
    trace.write_text("send_time,delay\n0.000,0.050\n0.001,0.010\n0.002,0.060\n")  # 2nd arrives first
    rows = Host(fmus, {**PACKET, "delay_kind": 2, "trace": str(trace)}).run(100 * MS, u=lambda t: 1000.0 * t)
    y = {r[0]: r[1] for r in rows}
    assert y[11 * MS] == 1.0  # packet 1 (sent at 1 ms) arrives at 11 ms
    assert y[50 * MS] == 1.0  # packet 0 arrives at 50 ms: older than the one held, dropped
    stale = {r[0]: r[7] for r in rows}
    assert stale[50 * MS] == 1.0 and stale[max(t for t in stale if t < 50 * MS)] == 0.0


def test_retuned_delay_and_loss_take_effect_for_the_packets_sent_from_then_on(fmus):
    params = {**PACKET, "delay_kind": 0, "d0": 0.1, "loss_kind": int(LossKind.BERNOULLI), "loss_rate": 0.0}
    tune = {100 * MS: {"d0": 0.3}, 500 * MS: {"d0": 0.05}, 800 * MS: {"loss_rate": 1.0}}
    rows = Host(fmus, params).run(1000 * MS, u=lambda t: 1000.0 * t, tune=tune)
    y, delay = {r[0]: r[1] for r in rows}, {r[0]: r[2] for r in rows}
    # 0.1 s up to the packet sent at 99 ms; the one sent at 100 ms arrives at 400 ms:
    # the receiver holds packet 99 meanwhile, its age growing to 0.3 s
    assert y[199 * MS] == 99.0 and y[399 * MS] == 99.0 and y[400 * MS] == 100.0
    assert delay[399 * MS] == pytest.approx(0.3, abs=1e-12)
    # back to 0.05 s at 500 ms: packet 500 arrives at 550 ms with packet 250; the
    # packets sent 251..499 ms, still in flight, arrive after it and are dropped
    assert y[550 * MS] == 500.0 and y[551 * MS] == 501.0
    last = rows[-1]
    assert last[7] == 249  # packets_stale
    assert all(b[1] >= a[1] for a, b in zip(rows, rows[1:]))  # never an older packet after a newer one
    # everything sent from 800 ms on is lost
    assert last[6] == 200 and y[1000 * MS] == 799.0


def _binomial_bound(n, p, sigmas=4.0):
    return sigmas * sqrt(n * p * (1 - p))


def test_bernoulli_loss_count_matches_its_rate():
    n, p = 20000, 0.05
    link = PacketLink(DelayModel(0, 0.1), Jitter(), Loss(LossKind.BERNOULLI, rate=p), None, 3, DelayEstimator())
    for k in range(n):
        link.send(k * MS, (0.0,))
    assert abs(link.lost - n * p) < _binomial_bound(n, p)
    assert link.sent == n and link.lost + len(link.in_flight) == n


def test_gilbert_elliott_loss_rate_and_bursts():
    n, pg, rg = 50000, 0.01, 0.2
    loss = Loss(LossKind.GILBERT_ELLIOTT, p=pg, r=rg, loss_good=0.0, loss_bad=1.0)
    rate = loss.stationary_loss_rate()  # p / (p + r)
    link = PacketLink(DelayModel(0, 0.1), Jitter(), loss, None, 5, DelayEstimator())
    lost = []
    for k in range(n):
        before = link.lost
        link.send(k * MS, (0.0,))
        lost.append(link.lost > before)
    # a two-state chain: the variance of the count grows by (1 + lam) / (1 - lam), lam = 1 - p - r
    lam = 1 - pg - rg
    assert abs(link.lost - n * rate) < 4 * sqrt(n * rate * (1 - rate) * (1 + lam) / (1 - lam))
    runs, current = [], 0
    for x in lost:
        if x:
            current += 1
        elif current:
            runs.append(current)
            current = 0
    assert np.mean(runs) == pytest.approx(1 / rg, rel=0.15)  # mean burst 1 / r packets


JITTERY = {**PACKET, "delay_kind": 0, "d0": 0.2, "jitter_kind": JitterKind.GAMMA, "jitter_scale": 0.004,
           "jitter_shape": 2.0, "loss_kind": LossKind.BERNOULLI, "loss_rate": 0.05}


def test_the_same_seed_gives_the_same_bits_whatever_the_host_step(fmus):
    runs = {}
    for name, params, grid in (("a", {**JITTERY, "seed": 11}, MS), ("b", {**JITTERY, "seed": 11}, MS // 4),
                               ("c", {**JITTERY, "seed": 12}, MS)):
        host = Host(fmus, params, grid)
        rows = host.run(400 * MS, u=lambda t: 1000.0 * round(t * 1000) / 1000)
        runs[name] = ({r[0]: r[1:] for r in rows}, set(host.events))
    (a, ev_a), (b, ev_b), (c, _) = runs["a"], runs["b"], runs["c"]
    deliveries = {t for t in ev_a if t <= 400 * MS}
    assert deliveries == {t for t in ev_b if t <= 400 * MS}
    assert all(a[t] == b[t] for t in a if t in b)  # the same values at every shared point
    assert a[400 * MS] == b[400 * MS] and a[400 * MS] != c[400 * MS]
    sent, delivered, lost, stale = a[400 * MS][3:]
    assert sent == 400 and lost > 0 and stale > 0 and delivered + lost + stale <= sent


def test_every_delivery_is_a_communication_point_of_a_run(fmus, tmp_path):
    doc = json.loads((SCENARIOS / "jitter.json").read_text())
    doc["experiment"]["stop"] = 0.6
    doc["recording"].pop("interval")  # every communication point
    file = tmp_path / "j.json"
    file.write_text(json.dumps(doc))
    system = load_system(file)
    _, rec = simulate(system)
    ticks = {round(t * NS) for t in rec.table()[0]}
    for name in ("channel_ms", "channel_sm"):
        p = {k: v[2] for k, v in system.instances[name].parameters.items()}
        link = PacketLink(DelayModel(int(p["delay_kind"]), p["d0"]),
                          Jitter(int(p["jitter_kind"]), 0.0, p["jitter_scale"], p["jitter_shape"]),
                          Loss(int(p["loss_kind"]), p["loss_rate"]), None, int(p["seed"]), DelayEstimator())
        for k in range(600):
            link.send(k * MS, (0.0,))
        due = sorted(t for t, _, _ in link.in_flight if t <= 600 * MS)
        assert due and set(due) <= ticks, f"{name}: deliveries missed"


def test_zero_jitter_packets_agree_with_the_continuous_channel_within_w_times_the_period(fmus):
    # With the paper's profile, the packet output is u(s_k) with 0 <= (t - d(t)) - s_k < P:
    # |y_packet - u(t - d(t))| <= max|u'| P; the continuous output interpolates u(t - d(t))
    # within max|u''| h^2 / 8. For u = sin(w t): w P + w^2 h^2 / 8.
    w, period = 3.0, 0.001
    profile = {"delay_kind": 1}
    u = lambda t: float(np.sin(w * t))  # noqa: E731
    packet = {r[0]: r[1] for r in Host(fmus, {**PACKET, **profile}).run(3000 * MS, u)}
    continuous = {r[0]: r[1] for r in Host(fmus, {"mode": 0, **profile}).run(3000 * MS, u)}
    grid = [t for t in continuous if t >= 400 * MS]
    diff = max(abs(packet[t] - continuous[t]) for t in grid)
    bound = w * period + w * w * period**2 / 8
    assert 0.1 * bound < diff <= bound * (1 + 1e-6)


def test_the_delay_rate_estimate_follows_the_profile(fmus):
    # filtered difference quotient: lags d' by about filter_time * |d''|
    host = Host(fmus, {**PACKET, "delay_kind": 1, "rate_filter": 0.01})
    rows = host.run(4000 * MS)
    model = DelayModel()
    d2_max = sum(a * w * w for a, w in zip(model.a, model.w))
    worst = max(abs(r[3] - model.derivatives(r[0] / NS)[1]) for r in rows if r[0] > 500 * MS)
    assert worst < 0.01 * d2_max + 1e-3


def test_the_bundled_trace_is_what_the_generator_makes_and_replays_exactly(fmus):
    bundled = (TRACES / "wan_30s.csv").read_text()
    assert bundled == synthetic_trace()  # documented generator, default arguments
    first = float(bundled.splitlines()[1].split(",")[1])
    rows = Host(fmus, {**PACKET, "delay_kind": 2, "trace": "wan_30s.csv"}).run(300 * MS)
    arrived = [r for r in rows if r[5] >= 1]
    assert arrived[0][0] <= round(first * NS)  # packet 0 (or an earlier-arriving newer one)
    lost_rows = sum(1 for line in bundled.splitlines()[1:301] if line.endswith("lost"))
    assert rows[-1][6] == lost_rows  # the trace's losses in its first 300 packets


@pytest.mark.parametrize("kind,mean,scale,shape,expected", [
    (1, 0.0, 0.004, 1.0, 0.002),                                      # uniform on [0, scale]: scale / 2
    (2, 0.001, 0.002, 1.0, None),                                     # normal truncated at 0: see below
    (JitterKind.GAMMA, 0.0, 0.002, 2.0, 0.004),                           # gamma: shape * scale
    (4, 0.0, 0.002, 3.0, 0.001),                                      # Lomax: scale / (shape - 1)
])
def test_jitter_distributions_have_their_means(kind, mean, scale, shape, expected):
    from math import erf, exp, pi
    n = 40000
    rng = random.Random(9)
    jitter = Jitter(kind, mean, scale, shape)
    draws = np.array([jitter.draw(rng) for _ in range(n)])
    assert draws.min() >= 0.0
    if expected is None:  # E[X | X >= 0] for X ~ N(mu, s): mu + s phi(a) / (1 - Phi(a)), a = -mu / s
        a = -mean / scale
        phi, tail = exp(-a * a / 2) / sqrt(2 * pi), 0.5 * (1 - erf(a / sqrt(2)))
        expected = mean + scale * phi / tail
    sem = draws.std() / sqrt(n)
    assert abs(draws.mean() - expected) < 5 * sem
