"""WaveControllerC, HandOperatorC and PdPlusDampingControllerC are the pythonfmu
WaveController, HandOperator and PdPlusDampingController to the bit: each side and
treatment of the wave controller, sampled or not; the hand with moves, a step move,
substeps and a dragged reference; PD2 with its own gains and sampled; the same
parameter checks; and every variant of the wave and contact scenarios and studies, on
both loops (PD2 in every study: tests/test_c_twins_studies.py)."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from conftest import Single, variant_documents
from orchestrator import build, loops
from orchestrator.runner import simulate
from orchestrator.scenario import from_document, with_overrides
from orchestrator.slave import SlaveError

#: Steps of 1 ms, and every fifth one a step of 0.7 ms then 1.3 ms (ns).
TICKS = np.cumsum([700_000 if k % 10 == 5 else 1_300_000 if k % 10 == 6 else 1_000_000 for k in range(1200)])


def _outputs(single: Single) -> list[str]:
    return [v.name for v in single.md.modelVariables if v.causality == "output"]


def _drive(fmu, parameters: dict, drag_at: int | None = None) -> np.ndarray:
    """Step one FMU alone through TICKS with every Real input moving; every output after
    every step. ``drag_at``: the step from which the Boolean ``drag`` is true."""
    one = Single(fmu, parameters)
    names = [v.name for v in one.md.modelVariables if v.causality == "input" and v.type == "Real"]
    phase = np.random.default_rng(3).uniform(0, 6, len(names))

    def inputs(t: float) -> dict[str, float]:
        # E_in grows, as a count of energy does; the rest are waves and joint states
        return {n: (0.05 * t + 0.01 * np.sin(7 * t + p) if n == "E_in" else 0.4 * float(np.sin(3 * t + p)))
                for n, p in zip(names, phase)}

    one.set_many(inputs(0.0))
    one.start()
    outputs = _outputs(one)
    rows = [one.get(*outputs)]
    for k, ticks in enumerate(TICKS):
        if k == drag_at:
            drag = one.vars["drag"].valueReference
            one.slave._fmu.setBoolean([drag], [True])
        one.set_many(inputs(one.t))
        one.step_to(ticks / 1e9)
        rows.append(one.get(*outputs))
    one.close()
    return np.array(rows)


def _same(fmus, model: str, parameters: dict, drag_at: int | None = None) -> dict[str, np.ndarray]:
    """The outputs of ``model`` and of its twin, driven alike: the same bits (column by name)."""
    python, c = (_drive(fmus[m], parameters, drag_at) for m in (model, build.C_TWINS[model]))
    finite = python[:, np.isfinite(python).all(axis=0)]  # next_event_time is inf when not sampled
    assert np.ptp(finite, axis=0).max() > 0.0, "outputs must move for the test to mean anything"
    assert np.array_equal(python, c), np.argwhere(python != c)[:5]
    return dict(zip(_outputs(Single(fmus[model])), python.T))


WAVES = {f"{side}-{treatment}": {"side": s, "treatment": t}
         for s, side in enumerate(("master", "slave")) for t, treatment in enumerate(("none", "delay_gain", "tdpa"))}


@pytest.mark.parametrize("case", sorted(WAVES))
def test_the_wave_twin_gives_the_python_bits(fmus, case):
    out = _same(fmus, "WaveController", {**WAVES[case], "b[2]": 9.0, "Kp[1]": 120.0, "Kv[2]": 12.0})
    # the passivity controller acts (E_in grows slower than the waves' energy), and only it
    assert (out["E_pc"][-1] > 0.0) == case.endswith("tdpa")


def test_the_wave_twin_sampled_gives_the_python_bits(fmus):
    _same(fmus, "WaveController", {"side": 1, "treatment": 2, "sample_period": 0.0025})


HANDS = {"at-rest": {},
         "moves": {"moves": 3, "move_start[1]": 0.1, "move_duration[1]": 0.3, "move_x[1]": 1.2, "move_y[1]": 0.4,
                   "move_start[2]": 0.5, "move_duration[2]": 0.0, "move_x[2]": 1.0, "move_y[2]": 0.6,  # a step
                   "move_start[3]": 0.7, "move_duration[3]": 0.2, "move_x[3]": 1.1, "move_y[3]": 0.2,
                   "substeps": 3, "k": 500.0, "bg": 35.0}}


@pytest.mark.parametrize("case", sorted(HANDS))
def test_the_hand_twin_gives_the_python_bits(fmus, case):
    _same(fmus, "HandOperator", HANDS[case])


def test_the_hand_twin_dragged_gives_the_python_bits(fmus):
    out = _same(fmus, "HandOperator", HANDS["moves"], drag_at=400)
    # the moves end at 0.9 s: a reference still moving after them is the pointer's
    assert np.ptp(out["x_ref[1]"][1000:]) > 0.0


PD2 = {"defaults": {}, "gains": {"K[1]": 25.0, "D[2]": 0.0, "B[1]": 3.5, "z_nom[4]": 2.1, "g": 9.81},
       "sampled": {"sample_period": 0.0025, "D[1]": 7.0}}


@pytest.mark.parametrize("case", sorted(PD2))
def test_the_pd2_twin_gives_the_python_bits(fmus, case):
    out = _same(fmus, "PdPlusDampingController", PD2[case])
    assert not any(out[n].any() for n in ("s[1]", "s[2]", "W_norm", "omega_hat"))  # a law without them
    assert np.isfinite(out["next_event_time"]).all() == (case == "sampled")


@pytest.mark.parametrize("model, parameters, words", [
    ("WaveController", {"side": 2}, "side must be one of 0 master; 1 slave; got 2"),
    ("WaveController", {"treatment": 3}, "treatment must be one of 0 none; 1 delay_gain; 2 tdpa; got 3"),
    ("WaveController", {"Kv[2]": -1.0}, "parameter Kv[2] must be 0 or more"),
    ("WaveController", {"b[1]": 0.0}, "parameter b[1] must be positive"),
    ("WaveController", {"sample_period": -1e-3}, "parameter sample_period must be 0 or more"),
    ("HandOperator", {"l2": 0.0}, "parameter l2 must be positive"),
    ("HandOperator", {"bg": -2.0}, "parameter bg must be 0 or more"),
    ("HandOperator", {"substeps": 0}, "parameter substeps must be 1 or more"),
    ("HandOperator", {"moves": 5}, "parameter moves must be 0 to 4"),
    ("HandOperator", {"moves": 1, "move_duration[1]": -0.5}, "parameter move_duration[1] must be 0 or more"),
    ("HandOperator", {"moves": 2, "move_start[1]": 1.0, "move_duration[1]": 1.0, "move_start[2]": 1.5},
     "parameter move_start[2] must be at or after the end of move 1"),
    ("PdPlusDampingController", {"K[2]": -1.0}, "parameter K[2] must be 0 or more, got -1"),
    ("PdPlusDampingController", {"D[1]": -1.0, "B[2]": -0.5}, "parameter B[2] must be 0 or more"),  # B before D
    ("PdPlusDampingController", {"D[2]": float("nan")}, "parameter D[2] must be 0 or more"),
    ("PdPlusDampingController", {"sample_period": -1e-3}, "parameter sample_period must be 0 or more"),
])
def test_the_twins_refuse_what_the_python_fmus_refuse_in_their_words(fmus, caplog, model, parameters, words):
    for m in (model, build.C_TWINS[model]):
        caplog.clear()
        with pytest.raises(SlaveError):
            Single(fmus[m], parameters).start()
        assert words in caplog.text, (m, caplog.text)


#: The runs below swap every model for its C twin but one: the pythonfmu side keeps
#: WaveController and HandOperator, so the two differ by them alone.
KEEP = {"WaveController", "HandOperator"}
STOP = 1.5  # s: the hand's first move starts at 1 s


def _table(base, doc: dict, swapped: set[str], loop: str) -> np.ndarray:
    doc = copy.deepcopy(doc)
    for inst in doc["instances"].values():
        if inst["fmu"] not in KEEP or inst["fmu"] in swapped:
            inst["fmu"] = build.C_TWINS.get(inst["fmu"], inst["fmu"])
    _, table = simulate(with_overrides(from_document(base, doc, build.resolve_model), stop=STOP), loop=loop)
    return np.column_stack(table.table())


CASES = [(f, n) for f in ("paper_wave.json", "wall_contact.json", "wall_contact_wave.json", "passivity_compare.json",
                          "contact_compare.json") for n in variant_documents(f)]
CASES = [(f, n) for f, n in CASES if KEEP & {i["fmu"] for i in variant_documents(f)[n][1]["instances"].values()}]


@pytest.mark.slow
@pytest.mark.parametrize("study, variant", CASES, ids=[f"{f[:-5]}-{n}" for f, n in CASES])
def test_every_wave_and_contact_variant_runs_to_the_bit_on_the_twins(fmus, study, variant):
    base, doc = variant_documents(study)[variant]
    python = _table(base, doc, set(), "python")
    assert python.shape[0] > 100
    for loop in ("python", "native"):
        if loop == "native" and loops.native.unavailable():
            continue
        assert np.array_equal(python, _table(base, doc, KEEP, loop), equal_nan=True), loop
