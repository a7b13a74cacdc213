"""Shared parameters: declared once in a scenario and bound to several instances (an
arm's link lengths, given to its plant, its environment and its hand); a copy that
contradicts one is refused naming both, in a scenario and in a study's variant."""
from __future__ import annotations

import copy
import json

import pytest

import orchestrator
from conftest import SCENARIOS
from orchestrator import resolved
from orchestrator.scenario import ScenarioError, from_document
from orchestrator.study import load_study, variant_system

FILE = SCENARIOS / "wall_contact.json"


def _system(doc):
    return from_document(FILE, doc, orchestrator.build.resolve_model)


def _doc() -> dict:
    return json.loads(FILE.read_text())


def test_a_shared_parameter_gives_its_value_to_every_instance_it_binds(fmus):
    system = _system(_doc())
    for inst in ("slave_plant", "environment"):
        assert system.instances[inst].value("l1") == 0.87
    doc = _doc()
    doc["shared"]["slave_l1"]["value"] = 0.9
    changed = _system(doc)
    assert [changed.instances[i].value("l1") for i in ("slave_plant", "environment")] == [0.9, 0.9]
    assert [changed.instances[i].value("l1") for i in ("master_plant", "operator")] == [0.87, 0.87]
    # what a run writes as its scenario reads back to the same start values
    again = _system(json.loads(json.dumps(resolved.document(changed))))
    assert {n: i.parameters for n, i in again.instances.items()} == {n: i.parameters for n, i in changed.instances.items()}


def test_a_copy_that_contradicts_a_shared_parameter_is_refused_naming_both(fmus):
    doc = _doc()
    doc["instances"]["environment"].setdefault("parameters", {})["l1"] = 0.87
    _system(doc)  # an equal copy agrees
    doc["instances"]["environment"]["parameters"]["l1"] = 0.9
    with pytest.raises(ScenarioError) as err:
        _system(doc)
    assert err.value.path == "$.instances.environment.parameters['l1']"
    assert "0.9 contradicts the shared parameter 'slave_l1' (0.87, $.shared.slave_l1)" in err.value.message


@pytest.mark.parametrize("ref, said", [("nobody.l1", "unknown instance 'nobody'"),
                                       ("environment.l9", "has no variable 'l9'"),
                                       ("environment.F[1]", "'F[1]' of Environment")])
def test_a_binding_to_no_parameter_is_refused_at_its_json_path(fmus, ref, said):
    doc = _doc()
    doc["shared"]["slave_l1"]["binds"][1] = ref
    with pytest.raises(ScenarioError) as err:
        _system(doc)
    assert err.value.path == "$.shared.slave_l1.binds[1]" and said in err.value.message, err.value


def test_a_variant_changes_a_shared_parameter_everywhere_and_not_one_copy_alone(tmp_path, fmus):
    study = {"base": str(FILE), "variants": {"longer": {"shared": {"slave_l1": 0.95}},
                                              "one_copy": {"instances": {"slave_plant": {"parameters": {"l1": 0.95}}}}}}
    file = tmp_path / "study.json"
    file.write_text(json.dumps(study))
    with pytest.raises(ScenarioError) as err:  # the wall would be where the plant is not
        load_study(file)
    assert "contradicts the shared parameter 'slave_l1'" in err.value.message
    del study["variants"]["one_copy"]
    file.write_text(json.dumps(study))
    loaded = load_study(file)
    system = variant_system(loaded, loaded.variants["longer"])
    assert [system.instances[i].value("l1") for i in ("slave_plant", "environment")] == [0.95, 0.95]
    unknown = copy.deepcopy(study)
    unknown["variants"]["longer"]["shared"] = {"nope": 1.0}
    file.write_text(json.dumps(unknown))
    with pytest.raises(ScenarioError) as err:
        load_study(file)
    assert err.value.path == "$.variants.longer.shared.nope"


def test_wall_contact_with_its_link_lengths_shared_runs_as_with_the_defaults_they_equal(fmus):
    shared, unshared = _doc(), _doc()
    del unshared["shared"]  # each copy then keeps its FMU's default: 0.87 and 0.76 m
    for doc in (shared, unshared):
        doc["experiment"]["stop"] = 0.5
    a, b = orchestrator.run(shared), orchestrator.run(unshared)
    assert a.columns == b.columns and (a.values == b.values).all()


def test_an_ssp_package_carries_the_shared_parameters(tmp_path, fmus):
    from orchestrator import ssp

    system = _system(_doc())
    back = ssp.load(ssp.export(system, tmp_path / "wall.ssp"), orchestrator.build.resolve_model)
    assert back.shared == system.shared
    assert [back.instances[i].value("l1") for i in ("slave_plant", "environment")] == [0.87, 0.87]
