"""The FMUs' options by name: every landed scenario and study writes item names, and
sets exactly the integers it set when it wrote the values; a bad name is refused
naming the JSON path and every item; what a run writes says the names."""
from __future__ import annotations

import copy
import json
from pathlib import Path

import pytest
from fmpy import read_model_description

from conftest import SCENARIOS
from orchestrator import build
from orchestrator.runner import load_system, run_scenario
from orchestrator.scenario import ScenarioError, from_document, read_json
from orchestrator.study import load_study, read_study

LANDED = sorted(SCENARIOS.glob("*.json"))
STUDIES = [f for f in LANDED if "base" in read_json(f)]
SINGLE = [f for f in LANDED if f not in STUDIES]


def _items(model: str) -> dict[str, dict[str, int]]:
    """Each Enumeration parameter of a project model: item name -> value (from its FMU)."""
    md = read_model_description(str(build.resolve_model(model)))
    return {v.name: {i.name: int(i.value) for i in v.declaredType.items}
            for v in md.modelVariables if v.type == "Enumeration"}


def _as_values(doc: dict) -> tuple[dict, int]:
    """``doc`` with every option given by name rewritten as its integer, and how many."""
    doc, count = copy.deepcopy(doc), 0
    for spec in doc["instances"].values():
        items = _items(spec["fmu"]) if spec["fmu"] in build.MODELS else {}
        for name, value in spec.get("parameters", {}).items():
            if name in items and isinstance(value, str):
                spec["parameters"][name] = items[name][value]
                count += 1
    return doc, count


def _settings(system) -> dict:
    """What the master sets: every instance's FMU and (type, value reference, value)."""
    return {name: (inst.fmu, inst.parameters) for name, inst in system.instances.items()}


def _no_value_left(doc) -> None:
    """No option of a project model is written as an integer anywhere in ``doc``."""
    for spec in doc["instances"].values():
        items = _items(spec["fmu"]) if spec["fmu"] in build.MODELS else {}
        coded = {n: v for n, v in spec.get("parameters", {}).items() if n in items and not isinstance(v, str)}
        assert not coded, coded


@pytest.mark.parametrize("file", SINGLE, ids=lambda f: f.name)
def test_a_landed_scenario_names_its_options_and_sets_what_the_values_set(fmus, file):
    doc = read_json(file)
    _no_value_left(doc)
    coded, count = _as_values(doc)
    named, valued = from_document(file, doc, build.resolve_model), from_document(file, coded, build.resolve_model)
    assert _settings(named) == _settings(valued)
    if any(spec["fmu"] in ("TwoLinkArm", "TwoLinkArmC", "DelayChannel", "DelayChannelC")
           and spec.get("parameters") for spec in doc["instances"].values()):
        assert count > 0  # the plants or channels name an option: the comparison has something to compare


@pytest.mark.slow
@pytest.mark.parametrize("file", STUDIES, ids=lambda f: f.name)
def test_every_variant_of_a_landed_study_sets_what_the_values_set(fmus, file):
    study, seen, counted = read_study(file), set(), 0
    for variant in study.variants.values():
        instances = {n: {**spec, "parameters": {k: v for k, v in spec.get("parameters", {}).items() if k != "seed"}}
                     for n, spec in variant.document["instances"].items()}
        key = json.dumps(instances, sort_keys=True)
        if key in seen:  # variants that differ only in their seeds or experiment set the same options
            continue
        seen.add(key)
        _no_value_left(variant.document)
        base = variant.base or study.base
        coded, count = _as_values(variant.document)
        counted += count
        assert _settings(from_document(base, variant.document, build.resolve_model)) == \
               _settings(from_document(base, coded, build.resolve_model)), variant.name
    assert counted > 0


@pytest.mark.parametrize("scenario", ["paper.json", "jitter.json"])
def test_names_and_values_give_the_same_bytes(fmus, tmp_path, scenario):
    doc = read_json(SCENARIOS / scenario)
    coded, count = _as_values(doc)
    assert count >= 4  # paper: uncertainty and delay_kind twice; jitter: also mode, jitter and loss kinds
    (tmp_path / "coded.json").write_text(json.dumps(coded))
    out = {}
    for tag, file in (("named", SCENARIOS / scenario), ("coded", tmp_path / "coded.json")):
        run_scenario(load_system(file, stop=0.3), tmp_path / tag, figures_on=False, quiet=True)
        out[tag] = [(tmp_path / tag / f).read_bytes() for f in ("timeseries.csv", "metrics.json")]
    assert out["named"] == out["coded"]
    resolved = json.loads((tmp_path / "coded" / "resolved.json").read_text())["instances"]
    assert resolved["master_plant"]["parameters"]["uncertainty"] == "additive"  # what ran, by name
    if scenario == "jitter.json":
        assert resolved["channel_ms"]["parameters"]["jitter_kind"] == "gamma"


def test_a_bad_name_in_a_scenario_is_refused_naming_the_path_and_the_items(fmus, tmp_path):
    doc = read_json(SCENARIOS / "jitter.json")
    doc["instances"]["channel_sm"]["parameters"]["jitter_kind"] = "gama"
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    with pytest.raises(ScenarioError) as err:
        load_system(tmp_path / "bad.json")
    assert err.value.path == "$.instances.channel_sm.parameters['jitter_kind']"
    assert err.value.message == ("'jitter_kind' of DelayChannel has no item 'gama' "
                                 "(items: 0 none, 1 uniform, 2 normal, 3 gamma, 4 pareto)")


def test_a_bad_name_in_a_sweep_is_refused_naming_the_study_and_the_variant(fmus, tmp_path):
    study = tmp_path / "study.json"
    study.write_text(json.dumps({"base": str(SCENARIOS / "paper_wave.json"), "sweep": [
        {"name": "treatment", "set": ["*_ctrl.treatment"], "values": ["none", "tpda"]}]}))
    with pytest.raises(ScenarioError) as err:
        load_study(study)
    assert Path(err.value.file) == study and err.value.path.startswith("$.variants.tpda.instances.")
    assert "'treatment' of WaveController has no item 'tpda' (items: 0 none, 1 delay_gain, 2 tdpa)" in err.value.message
