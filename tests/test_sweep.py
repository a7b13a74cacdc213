"""Sweep specifications: what a study's sweep expands into, before anything runs."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from orchestrator.scenario import ScenarioError
from orchestrator.study import load_study, read_study
from orchestrator.sweep import stream_seed

PROJECT = Path(__file__).resolve().parent.parent
SCENARIOS = PROJECT / "scenarios"
BASE = str(SCENARIOS / "jitter.json")


def _study(tmp_path: Path, sweep: list, **extra) -> Path:
    file = tmp_path / "study.json"
    file.write_text(json.dumps({"base": BASE, "sweep": sweep, **extra}))
    return file


def test_the_network_sweep_is_the_24_hand_written_variants(tmp_path):
    written = json.loads((PROJECT / "tests" / "data" / "network_sweep_variants.json").read_text())
    written["base"] = BASE
    (tmp_path / "written.json").write_text(json.dumps(written))
    old, new = read_study(tmp_path / "written.json"), read_study(SCENARIOS / "network_sweep.json")
    assert list(new.variants) == list(old.variants) and len(new.variants) == 24
    for name, v in old.variants.items():
        assert json.dumps(new.variants[name].document) == json.dumps(v.document), name  # key order too
        assert (new.variants[name].label, new.variants[name].changed) == (v.label, v.changed)
    assert new.variants["PD2_j2.5_l1"].swept == {
        "law": "PD2", "jitter": "j2.5", "channel_*.jitter_kind": "gamma", "channel_*.jitter_shape": 2.0,
        "channel_*.jitter_scale": 0.0025, "loss": "l1", "channel_*.loss_kind": "bernoulli", "channel_*.loss_rate": 0.01}


@pytest.mark.slow
def test_a_grid_with_seeds_counts_names_and_seeds(tmp_path):
    file = _study(tmp_path, [
        {"name": "loss", "set": ["channel_*.loss_rate"], "values": [0.0, 0.05]},
        {"zip": [{"name": "j", "set": ["channel_ms.jitter_scale"], "values": [0.001, 0.002, 0.004]},
                 {"set": ["experiment.min_step"], "values": [1e-9, 2e-9, 4e-9], "names": ["a", "b", "c"]}]},
        {"seeds": 4, "base": 100}])
    study = load_study(file)  # every variant validated as a scenario
    assert len(study.variants) == 2 * 3 * 4
    first = next(iter(study.variants))
    assert first == "0.0_0.001_a_seed100"
    v = study.variants["0.05_0.004_c_seed103"]
    ms, sm = v.document["instances"]["channel_ms"]["parameters"], v.document["instances"]["channel_sm"]["parameters"]
    assert ms["loss_rate"] == sm["loss_rate"] == 0.05 and ms["jitter_scale"] == 0.004
    assert v.document["experiment"]["min_step"] == 4e-9
    # the two channels get different streams, both derived from the level's seed
    assert (ms["seed"], sm["seed"]) == (stream_seed(103, 0), stream_seed(103, 1)) and ms["seed"] != sm["seed"]
    assert v.swept["seed"] == 103 and v.swept["loss"] == "0.05" and v.swept["channel_*.loss_rate"] == 0.05
    assert len({(x.document["instances"]["channel_ms"]["parameters"]["seed"]) for x in study.variants.values()}) == 4


def test_samples_are_reproducible_and_follow_their_distributions(tmp_path):
    dists = {"channel_*.jitter_scale": {"loguniform": [1e-4, 1e-2]}, "channel_ms.loss_rate": {"uniform": [0.0, 0.2]},
             "channel_sm.d0": {"normal": [0.2, 0.01]}, "channel_sm.jitter_kind": {"choice": [0, 3]}}
    draws = {}
    for method in ("random", "lhs"):
        file = _study(tmp_path, [{"name": "mc", "samples": 400, "method": method, "seed": 7, "distributions": dists}])
        a, b = read_study(file), read_study(file)
        assert [v.document for v in a.variants.values()] == [v.document for v in b.variants.values()]
        assert list(a.variants)[:2] == ["mc000", "mc001"] and len(a.variants) == 400
        draws[method] = {k: np.array([v.swept[k] for v in a.variants.values()]) for k in dists}
    for d in draws.values():
        assert stats.kstest(np.log(d["channel_*.jitter_scale"]), "uniform", args=(np.log(1e-4), np.log(100))).pvalue > 0.01
        assert stats.kstest(d["channel_ms.loss_rate"], "uniform", args=(0.0, 0.2)).pvalue > 0.01
        assert stats.kstest(d["channel_sm.d0"], "norm", args=(0.2, 0.01)).pvalue > 0.01
        assert set(d["channel_sm.jitter_kind"]) == {0, 3}
    # a Latin hypercube puts exactly one draw in each of the 400 equal strata of every dimension
    strata = np.floor(draws["lhs"]["channel_ms.loss_rate"] / 0.2 * 400).astype(int)
    assert sorted(strata) == list(range(400))


@pytest.mark.parametrize("sweep, path, words", [
    ([{"set": ["nobody.x"], "values": [1]}], "$.sweep[0].set", "no instance matching 'nobody'"),
    ([{"set": ["channel_ms.d0", "channel_sm.d0"], "values": [[0.1, 0.2], [0.3]]}], "$.sweep[0].values[1]",
     "a list of 2 values"),
    ([{"set": ["master_ctrl"], "values": [{"fmu": "PdDampingController"}]}], "$.sweep[0].names", "give the levels' names"),
    ([{"set": ["channel_ms.d0"], "values": [0.1, 0.2], "names": ["a"]}], "$.sweep[0].names", "1 names for 2 values"),
    ([{"zip": [{"set": ["channel_ms.d0"], "values": [0.1, 0.2]}, {"set": ["channel_sm.d0"], "values": [0.1]}]}],
     "$.sweep[0].zip", "different lengths"),
    ([{"samples": 3, "distributions": {"channel_ms.d0": {"loguniform": [0.0, 1.0]}}}],
     "$.sweep[0].distributions.channel_ms.d0", "loguniform needs 0 < low < high"),
    ([{"set": ["channel_ms.d0"], "values": [0.1, 0.1]}], "$.sweep", "a variant '0.1' that already exists"),
])
def test_a_bad_sweep_names_its_json_path(tmp_path, sweep, path, words):
    with pytest.raises(ScenarioError) as err:
        read_study(_study(tmp_path, sweep))
    assert err.value.path == path and words in err.value.message, (err.value.path, err.value.message)


def test_a_swept_value_the_fmu_refuses_names_the_variant(tmp_path):
    with pytest.raises(ScenarioError) as err:
        load_study(_study(tmp_path, [{"name": "d", "set": ["channel_ms.no_such_parameter"], "values": [1.0]}]))
    assert "$.variants.1.0.instances.channel_ms" in err.value.path or "no_such_parameter" in err.value.message


@pytest.mark.slow
def test_the_swept_and_the_hand_written_network_sweep_give_the_same_bytes(tmp_path, fmus):
    from orchestrator.runner import run_scenario
    from orchestrator.scenario import with_overrides
    from orchestrator.study import variant_system
    written = json.loads((PROJECT / "tests" / "data" / "network_sweep_variants.json").read_text())
    written["base"] = BASE
    (tmp_path / "written.json").write_text(json.dumps(written))
    files = {}
    for tag, study in (("written", load_study(tmp_path / "written.json")),
                       ("swept", load_study(SCENARIOS / "network_sweep.json"))):
        for name in ("PD2_j10_l20", "proposed_j2.5_l5"):
            out = tmp_path / tag / name
            run_scenario(with_overrides(variant_system(study, study.variants[name]), stop=0.2), out,
                         figures_on=False, quiet=True)
            files[tag, name] = [(out / f).read_bytes() for f in ("timeseries.csv", "metrics.json")]
    for name in ("PD2_j10_l20", "proposed_j2.5_l5"):
        assert files["written", name] == files["swept", name]
