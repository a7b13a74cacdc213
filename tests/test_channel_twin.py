"""DelayChannelC in packet mode is the pythonfmu DelayChannel to the bit: every jitter
and loss kind, a bundled and a user trace, the delay estimate, next_event_time, tuning
between steps, the same parameter checks; and every variant of the packet studies
(packet_vs_continuous.json, network_sweep.json) and trace.json, on both loops."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from conftest import Single, variant_documents
from orchestrator import build, loops
from orchestrator.runner import simulate
from orchestrator.scenario import from_document, with_overrides
from orchestrator.slave import SlaveError

#: Steps of 1 ms, and every fifth one a step of 0.7 ms then 1.3 ms: sends and deliveries
#: inside a step, and at its ends (ns).
TICKS = np.cumsum([700_000 if k % 10 == 5 else 1_300_000 if k % 10 == 6 else 1_000_000 for k in range(1500)])
OUTPUTS = [f"y[{i}]" for i in range(1, 7)] + ["delay", "delay_rate", "delay_accel", "next_event_time",
                                              "packets_sent", "packets_delivered", "packets_lost", "packets_stale"]
PACKETS = {"mode": 1, "delay_kind": 1, "d0": 0.15, "seed": 11, "rate_filter": 0.02}
JITTERS = {"none": {"jitter_kind": 0},
           "uniform": {"jitter_kind": 1, "jitter_scale": 0.004},
           "normal": {"jitter_kind": 2, "jitter_mean": 0.001, "jitter_scale": 0.003},  # redrawn below 0
           "normal-no-spread": {"jitter_kind": 2, "jitter_mean": 0.002, "jitter_scale": 0.0},
           "gamma": {"jitter_kind": 3, "jitter_shape": 2.0, "jitter_scale": 0.003},
           "gamma-exponential": {"jitter_kind": 3, "jitter_shape": 1.0, "jitter_scale": 0.003},
           "gamma-below-one": {"jitter_kind": 3, "jitter_shape": 0.6, "jitter_scale": 0.003},
           "pareto": {"jitter_kind": 4, "jitter_shape": 2.5, "jitter_scale": 0.004}}
LOSSES = {"none": {"loss_kind": 0},
          "bernoulli": {"loss_kind": 1, "loss_rate": 0.15},
          "gilbert-elliott": {"loss_kind": 2, "ge_p": 0.05, "ge_r": 0.3, "ge_loss_good": 0.02, "ge_loss_bad": 0.8}}


def _drive(fmu, parameters: dict, tune: dict[int, dict] | None = None) -> np.ndarray:
    """Step a channel alone through TICKS with a moving input, setting ``tune[k]`` before
    step k; every output after every step."""
    tune = tune or {}
    ch = Single(fmu, parameters)
    names = [f"u[{i}]" for i in range(1, 7)]
    ch.set_many({n: 0.1 * i for i, n in enumerate(names)})
    ch.start()
    rows = [ch.get(*OUTPUTS)]
    for k, ticks in enumerate(TICKS):
        ch.set_many({n: float(np.sin(3.0 * ch.t + i)) for i, n in enumerate(names)})
        ch.set_many(tune.get(k, {}))
        ch.step_to(ticks / 1e9)
        rows.append(ch.get(*OUTPUTS))
    ch.close()
    return np.array(rows)


def _same(fmus, parameters: dict, tune: dict[int, dict] | None = None) -> np.ndarray:
    python, c = (_drive(fmus[m], parameters, tune) for m in ("DelayChannel", "DelayChannelC"))
    assert np.array_equal(python, c), np.argwhere(python != c)[:5]
    return python


@pytest.mark.parametrize("jitter", sorted(JITTERS))
def test_every_jitter_kind_gives_the_python_packets(fmus, jitter):
    rows = _same(fmus, {**PACKETS, **JITTERS[jitter], **LOSSES["bernoulli"]})
    sent, delivered, lost, stale = (rows[-1, OUTPUTS.index(f"packets_{n}")] for n in ("sent", "delivered", "lost",
                                                                                       "stale"))
    assert delivered > 300 and lost > 100 and delivered + lost + stale <= sent  # the rest still in flight


@pytest.mark.parametrize("loss", sorted(LOSSES))
def test_every_loss_kind_gives_the_python_packets(fmus, loss):
    rows = _same(fmus, {**PACKETS, **JITTERS["gamma"], **LOSSES[loss]})
    stale = rows[-1, OUTPUTS.index("packets_stale")]
    assert stale > 10  # jitter of 3 ms on packets 1 ms apart: some overtaken


def test_a_constant_profile_and_tuning_between_steps_give_the_python_packets(fmus):
    tune = {300: {"d0": 0.25}, 600: {"jitter_scale": 0.0005, "loss_rate": 0.4}, 900: {"jitter_mean": 0.004},
            1200: {"d0": 0.05, "jitter_scale": 0.006}}
    rows = _same(fmus, {**PACKETS, "delay_kind": 0, **JITTERS["normal"], **LOSSES["bernoulli"]}, tune)
    assert len(set(rows[:, OUTPUTS.index("delay_rate")])) > 100  # the estimate moved


def test_the_bundled_trace_and_a_user_trace_give_the_python_packets(fmus, tmp_path):
    _same(fmus, {**PACKETS, "delay_kind": 2, "trace": "wan_30s.csv", **JITTERS["uniform"]})
    trace = tmp_path / "mine.csv"  # a header, comments, blank lines, CRLF, lost rows, extra fields
    rows = ["send_time,delay,note", "# a comment", ""] + [
        f"{0.01 * k:.3f},{'lost' if k % 7 == 3 else '' if k % 11 == 5 else f' {0.05 + 0.02 * np.sin(k):.6f} '},x"
        for k in range(150)]
    trace.write_bytes("\r\n".join(rows).encode() + b"\r\n")
    out = _same(fmus, {**PACKETS, "delay_kind": 2, "trace": str(trace)})
    assert out[-1, OUTPUTS.index("packets_lost")] > 100  # the lost rows (and every packet sent in their 10 ms)


@pytest.mark.parametrize("parameters, words", [
    ({"jitter_kind": 9}, "jitter_kind must be one of 0 none; 1 uniform; 2 normal; 3 gamma; 4 pareto; got 9"),
    ({"loss_kind": 5}, "loss_kind must be one of 0 none; 1 bernoulli; 2 gilbert_elliott; got 5"),
    ({"send_period": 1e-7}, "parameter send_period must be at least 1e-6 s"),
    ({"jitter_scale": -1.0}, "parameter jitter_scale must be 0 or more"),
    ({"loss_rate": 1.5}, "parameter loss_rate must be a probability, in [0, 1]"),
    ({"jitter_shape": 0.0}, "parameter jitter_shape must be positive"),
    ({"rate_filter": 0.0}, "parameter rate_filter must be positive"),
    ({"ge_r": -0.1}, "parameter ge_r must be a probability, in [0, 1]"),
    ({"delay_kind": 2}, "delay_kind trace replays a trace: set the parameter 'trace'"),
    ({"delay_kind": 2, "trace": "nowhere.csv"}, "trace 'nowhere.csv' is neither a bundled trace (wan_30s.csv) nor a file"),
])
def test_the_twin_refuses_what_the_python_channel_refuses_in_its_words(fmus, caplog, parameters, words):
    for model in ("DelayChannel", "DelayChannelC"):
        caplog.clear()
        with pytest.raises(SlaveError):
            Single(fmus[model], {**PACKETS, **parameters}).start()
        assert words in caplog.text, (model, caplog.text)


@pytest.mark.parametrize("text, words", [
    ("send_time,delay\n0.0,0.1\n0.1,abc\n", "line 3: expected 'send_time,delay', got '0.1,abc'"),
    ("send_time,delay\n0.0,-0.1\n", "line 2: negative delay"),
    ("send_time,delay\n0.2,0.1\n0.1,0.1\n", "line 3: send times must increase"),
    ("send_time,delay\n# nothing\n", "no rows"),
])
def test_the_twin_refuses_a_bad_trace_file_in_the_python_words(fmus, caplog, tmp_path, text, words):
    trace = tmp_path / "bad.csv"
    trace.write_text(text)
    for model in ("DelayChannel", "DelayChannelC"):
        caplog.clear()
        with pytest.raises(SlaveError):
            Single(fmus[model], {**PACKETS, "delay_kind": 2, "trace": str(trace)}).start()
        assert f"{trace}, {words}" in caplog.text or f"{trace}: {words}" in caplog.text, (model, caplog.text)


def test_a_gamma_jitter_of_scale_zero_fails_the_first_step_of_both(fmus, caplog):
    for model in ("DelayChannel", "DelayChannelC"):
        caplog.clear()
        ch = Single(fmus[model], {**PACKETS, "jitter_kind": 3, "jitter_scale": 0.0})
        ch.start()
        with pytest.raises(SlaveError):
            ch.step_to(0.001)
        assert "gammavariate: alpha and beta must be > 0.0" in caplog.text, (model, caplog.text)


#: The C twins of the other FMUs: the runs below differ by their channels alone, and fast.
OTHERS = {model: twin for model, twin in build.C_TWINS.items() if model != "DelayChannel"}
STOP = 0.6  # s: packets arrive from about 0.2 s on


def _table(base, doc: dict, channel: str, loop: str) -> np.ndarray:
    doc = copy.deepcopy(doc)
    for inst in doc["instances"].values():
        inst["fmu"] = channel if inst["fmu"] == "DelayChannel" else OTHERS.get(inst["fmu"], inst["fmu"])
    _, table = simulate(with_overrides(from_document(base, doc, build.resolve_model), stop=STOP), loop=loop)
    return np.column_stack(table.table())


CASES = [(f, n) for f in ("packet_vs_continuous.json", "network_sweep.json", "trace.json") for n in variant_documents(f)]


@pytest.mark.slow
@pytest.mark.parametrize("study, variant", CASES, ids=[f"{f[:-5]}-{n}" for f, n in CASES])
def test_every_variant_of_the_packet_studies_runs_to_the_bit_on_the_c_channel(fmus, study, variant):
    base, doc = variant_documents(study)[variant]
    python = _table(base, doc, "DelayChannel", "python")
    assert python.shape[0] > 100
    for loop in ("python", "native"):
        if loop == "native" and loops.native.unavailable():
            continue
        assert np.array_equal(python, _table(base, doc, "DelayChannelC", loop), equal_nan=True), loop
