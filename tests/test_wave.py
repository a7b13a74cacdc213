"""Wave-variable teleoperation (issue 15): the scattering relations against their
definitions, the varying-delay gain and the passivity controller against what they
promise, the WaveController FMU against a numpy evaluation of its law, and the
channel's passivity in runs of paper_wave.json."""
from __future__ import annotations

import json
import numpy as np
import pytest
from scipy.integrate import quad

from conftest import SCENARIOS, Single
from orchestrator.runner import run_scenario
from orchestrator.scenario import from_document
from orchestrator import build
from teleopmodels.wave import EnergyLimiter, delay_gain, master_port, slave_port, wave_power

RNG = np.random.default_rng(15)


def _waves(b: float, flow: float, effort: float) -> tuple[float, float]:
    """The definition: ``u = (b x' + F) / sqrt(2b)``, ``v = (b x' - F) / sqrt(2b)``."""
    return (b * flow + effort) / np.sqrt(2 * b), (b * flow - effort) / np.sqrt(2 * b)


@pytest.mark.parametrize("trial", range(20))
def test_the_master_port_is_the_scattering_transform(trial):
    b, dq, v = RNG.uniform(0.5, 50), RNG.normal(0, 2), RNG.normal(0, 5)
    f, u = master_port(b, dq, v)
    u_def, v_def = _waves(b, dq, f)
    assert u == pytest.approx(u_def, rel=1e-12, abs=1e-12) and v == pytest.approx(v_def, rel=1e-12, abs=1e-12)
    assert f * dq == pytest.approx(wave_power((u, 0.0), (v, 0.0)), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("trial", range(20))
def test_the_slave_port_solves_the_transform_and_its_local_controller_together(trial):
    b, kp, kv = RNG.uniform(0.5, 50), RNG.uniform(0, 500), RNG.uniform(0, 50)
    e_d, dq, u = RNG.normal(0, 0.1), RNG.normal(0, 2), RNG.normal(0, 5)
    f, dqd, v = slave_port(b, kp, kv, e_d, dq, u)
    u_def, v_def = _waves(b, dqd, f)
    assert u_def == pytest.approx(u, rel=1e-12, abs=1e-12) and v == pytest.approx(v_def, rel=1e-12, abs=1e-12)
    assert f == pytest.approx(kp * e_d + kv * (dqd - dq), rel=1e-12, abs=1e-12)
    # power out of the channel at the slave port
    assert f * dqd == pytest.approx(0.5 * (u * u - v * v), rel=1e-9, abs=1e-12)


def test_the_delay_gain_makes_the_energy_out_equal_the_energy_in():
    """A wave through the paper's varying delay: ``int (g w(t - d))^2 dt`` over the
    receive times equals ``int w^2 ds`` over the send times they cover; without the
    gain it does not."""
    def d(t):
        return 0.2 + 0.05 * np.sin(t) + 0.06 * np.sin(3 * t) + 0.02 * np.sin(6 * t)

    def dd(t):
        return 0.05 * np.cos(t) + 0.18 * np.cos(3 * t) + 0.12 * np.cos(6 * t)

    def w(s):
        return np.sin(2.3 * s) + 0.5 * np.cos(7.1 * s)

    t0, t1 = 1.0, 9.0
    out_gain = quad(lambda t: (delay_gain(dd(t)) * w(t - d(t))) ** 2, t0, t1, limit=400)[0]
    out_plain = quad(lambda t: w(t - d(t)) ** 2, t0, t1, limit=400)[0]
    sent = quad(lambda s: w(s) ** 2, t0 - d(t0), t1 - d(t1), limit=400)[0]
    assert out_gain == pytest.approx(sent, rel=1e-7)
    assert abs(out_plain - sent) > 1e-3 * sent


def test_the_delay_gain_is_zero_once_the_delay_grows_as_fast_as_time():
    assert delay_gain(1.0) == 0.0 and delay_gain(2.0) == 0.0
    assert delay_gain(-0.44) == pytest.approx(1.2)


def test_the_energy_limiter_never_lets_out_more_than_came_in():
    limiter, booked_in, wanted_total = EnergyLimiter(), 0.0, 0.0
    h = 2e-4
    for _ in range(5000):
        booked_in += 0.5 * h * RNG.exponential(2.0) * (RNG.random() < 0.7)  # energy arriving, irregularly
        w = tuple(RNG.normal(0, 3, 2))
        wanted = 0.5 * h * (w[0] ** 2 + w[1] ** 2)
        used = limiter.limit(w, booked_in, h)
        wanted_total += wanted
        assert limiter.out <= booked_in + 1e-15
        # the limiter only scales the wave, never turns it
        assert used[0] * w[1] == pytest.approx(used[1] * w[0], abs=1e-12)
        assert abs(used[0]) <= abs(w[0]) and abs(used[1]) <= abs(w[1])
    assert limiter.out + limiter.dissipated == pytest.approx(wanted_total, rel=1e-12)
    assert limiter.dissipated > 0.0


def test_the_energy_limiter_leaves_a_wave_alone_when_energy_is_ample():
    limiter = EnergyLimiter()
    assert limiter.limit((1.5, -2.0), 100.0, 1e-3) == (1.5, -2.0)
    assert limiter.dissipated == 0.0


def _law(side: int, treatment: int, b, kp, kv, z, g, q, dq, qd, w_in, d_rate):
    """The WaveController's torque, sent wave and commanded velocity (slave) by numpy,
    from the module doc's equations."""
    w = np.asarray(w_in, float)
    if treatment == 1:
        w = w * np.sqrt(max(0.0, 1.0 - d_rate))
    g12 = z[4] * g * np.cos(q[0] + q[1])
    g0 = np.array([z[3] * g * np.cos(q[0]) + g12, g12])
    b, kp, kv, q, dq = (np.asarray(x, float) for x in (b, kp, kv, q, dq))
    if side == 0:
        f = b * dq - np.sqrt(2 * b) * w
        return g0 - f, (b * dq + f) / np.sqrt(2 * b), np.zeros(2)
    # F = Kp (qd - q) + Kv (qd' - q'), qd' = (sqrt(2b) u - F) / b: two linear equations
    f = (kp * (qd - q) + kv * (np.sqrt(2 * b) * w / b - dq)) / (1 + kv / b)
    dqd = (np.sqrt(2 * b) * w - f) / b
    return g0 + f, (b * dqd - f) / np.sqrt(2 * b), dqd


@pytest.mark.parametrize("side,treatment", [(0, 0), (0, 1), (0, 2), (1, 0), (1, 1), (1, 2)])
def test_the_wave_controller_fmu_evaluates_its_law(fmus, side, treatment):
    """Random inputs at a 1 ms step against numpy; with the passivity controller, the
    wave limited by a re-implementation of its rule from the energy that has arrived
    (``E_in``, growing at random) and its observer and dissipation outputs."""
    b, kp, kv = (12.0, 30.0), (150.0, 250.0), (10.0, 40.0)
    z, g = (2.5, 0.7, 0.8, 3.0, 0.8), 9.8
    params = {"side": side, "treatment": treatment, "b[1]": b[0], "b[2]": b[1], "Kp[1]": kp[0], "Kp[2]": kp[1],
              "Kv[1]": kv[0], "Kv[2]": kv[1]}
    fmu = Single(fmus["WaveController"], params)
    q0 = (0.3, -0.2)
    fmu.set_many({"q[1]": q0[0], "q[2]": q0[1]})
    fmu.start()
    qd = np.array(q0)  # the commanded position starts at the slave's
    dqd = np.zeros(2)
    h = 1e-3
    energy_in = booked = dissipated = 0.0
    try:
        for k in range(1, 60):
            q, dq, w_in = RNG.normal(0, 0.5, 2), RNG.normal(0, 1, 2), RNG.normal(0, 2, 2)
            d_rate = RNG.uniform(-0.4, 0.4)
            energy_in += RNG.exponential(2e-3)
            fmu.set_many({"q[1]": q[0], "q[2]": q[1], "dq[1]": dq[0], "dq[2]": dq[1], "w_in[1]": w_in[0],
                          "w_in[2]": w_in[1], "delay_rate": d_rate, "qr[1]": 0.1, "qr[2]": 0.2, "E_in": energy_in})
            fmu.step_to(k * h)
            qd = qd + h * dqd
            if treatment == 2:  # let out over the next h only what has arrived and is not let out yet
                wanted = 0.5 * h * float(w_in @ w_in)
                left = energy_in - booked
                scale = 0.0 if left <= 0 else min(1.0, np.sqrt(left / wanted))
                w_in, booked, dissipated = w_in * scale, booked + wanted * scale ** 2, dissipated + wanted * (1 - scale ** 2)
                assert fmu.get("E_obs", "E_pc") == pytest.approx([energy_in - booked, dissipated], rel=1e-12, abs=1e-15)
            tau, w_out, dqd = _law(side, treatment if treatment < 2 else 0, b, kp, kv, z, g, q, dq, qd, w_in, d_rate)
            got = fmu.get("tau[1]", "tau[2]", "w_out[1]", "w_out[2]", "e[1]", "e[2]")
            np.testing.assert_allclose(got[:4], [*tau, *w_out], rtol=1e-12, atol=1e-12)
            np.testing.assert_allclose(got[4:], [q[0] - 0.1, q[1] - 0.2], rtol=0, atol=1e-15)
        assert treatment != 2 or 0.0 < dissipated  # the controller did limit
    finally:
        fmu.close()


def _wave_run(tmp_path, treatment: int, stop: float, constant_delay: bool = False) -> dict[str, np.ndarray]:
    """paper_wave.json run to ``stop`` with ``treatment`` on both sides, recorded at every step."""
    doc = json.loads((SCENARIOS / "paper_wave.json").read_text())
    for side in ("master_ctrl", "slave_ctrl"):
        doc["instances"][side]["parameters"]["treatment"] = treatment
    if constant_delay:
        for ch in ("channel_ms", "channel_sm"):
            doc["instances"][ch]["parameters"]["delay_kind"] = 0
    doc["experiment"]["stop"] = stop
    doc["recording"] = {"variables": ["master_ctrl.*", "slave_ctrl.*"]}
    out = tmp_path / f"wave{treatment}{'c' if constant_delay else ''}"
    run_scenario(from_document(SCENARIOS / "paper_wave.json", doc, build.resolve_model), out,
                 figures_on=False, quiet=True)
    with open(out / "timeseries.csv") as f:
        names = f.readline().strip().split(",")
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    return {n: data[:, i] for i, n in enumerate(names)}


def test_the_wave_channel_is_passive_under_a_constant_delay(tmp_path, fmus):
    """With a constant delay the energy that has flowed into the channel at its two
    ports never goes below zero: it holds what is in flight and nothing else. The
    receivers' observers stay at zero too (what arrives is what was sent)."""
    s = _wave_run(tmp_path, 0, 4.0, constant_delay=True)
    channel = s["master_ctrl.E_port"] + s["slave_ctrl.E_port"]
    assert channel.max() > 0.1  # energy does flow
    assert channel.min() >= -1e-12
    for side in ("master_ctrl", "slave_ctrl"):
        assert s[f"{side}.E_obs"].min() >= -1e-9 * s[f"{side}.E_sent"].max()


@pytest.mark.slow
def test_the_passivity_controller_keeps_the_observer_non_negative_where_the_plain_channel_does_not(tmp_path, fmus):
    """Under the paper's varying delay the plain wave channel lets out more energy than
    has arrived (the receivers' observers go negative, from 0.7 s on at the master);
    with the time-domain passivity controller they never do, and the controller
    dissipates the difference."""
    plain = _wave_run(tmp_path, 0, 3.0)
    tdpa = _wave_run(tmp_path, 2, 3.0)
    assert plain["master_ctrl.E_obs"].min() < -1e-3
    for side in ("master_ctrl", "slave_ctrl"):
        assert tdpa[f"{side}.E_obs"].min() >= -1e-12
        assert tdpa[f"{side}.E_pc"][-1] >= 0.0
    assert tdpa["master_ctrl.E_pc"][-1] > 0.0
    assert (tdpa["master_ctrl.E_port"] + tdpa["slave_ctrl.E_port"]).min() >= -1e-12
