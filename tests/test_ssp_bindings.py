"""SSP parameter bindings as other tools write them: parameter files (.ssv), mappings
(.ssm) with a linear transformation, prefixes and system-level bindings, all giving
the run of the JSON scenario to the bit; and what cannot be read refused by name."""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

from conftest import SCENARIOS

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SSM = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
for _prefix, _uri in (("ssd", SSD), ("ssv", SSV), ("ssm", SSM), ("ssc", SSC)):
    ET.register_namespace(_prefix, _uri)


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def _run(target: Path, out: Path, *options: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestrator", "run", str(target), "--stop", "0.3", "--no-figures",
                           "--quiet", "--out", str(out), *options], capture_output=True, text=True, timeout=300)


def _parameter_file(path: Path, params: list[ET.Element]) -> None:
    root = ET.Element(_q(SSV, "ParameterSet"), version="1.0", name="from-a-tool")
    holder = ET.SubElement(root, _q(SSV, "Parameters"))
    holder.extend(params)
    ET.ElementTree(root).write(path, xml_declaration=True, encoding="utf-8")


#: The items of the paper's options (docs/fmus.md), by value.
ITEMS = {"uncertainty": {0: "none", 1: "additive", 2: "literal"}, "delay_kind": {0: "constant", 1: "sum_of_sines"}}


@pytest.fixture(scope="module")
def tool_package(tmp_path_factory, fmus):
    """paper_1ms.json exported, then rewritten as another tool writes a package: every
    component's values in a parameter file beside the SSD; master_ctrl's lam[1] given as
    'lambda_1' = 3.3 and mapped by an .ssm with factor 2 (6.6, its value); slave_ctrl's
    eta set again by a system-level binding with the prefix 'slave_ctrl.'; a name no
    variable has, which is ignored (with a warning); the Enumeration options as
    ``ssv:Enumeration`` by their items' names, as SSP 1.0 writes them (the export writes
    their values, for libcosim and ecos)."""
    from orchestrator import ssp
    from orchestrator.runner import load_system

    folder = tmp_path_factory.mktemp("tool") / "pkg"
    ssp.export(load_system(SCENARIOS / "paper_1ms.json"), folder)
    (folder / "parameters").mkdir()
    tree = ET.parse(folder / "SystemStructure.ssd")
    system = tree.getroot().find(_q(SSD, "System"))
    for comp in system.iterfind(f"{_q(SSD, 'Elements')}/{_q(SSD, 'Component')}"):
        bindings = comp.find(_q(SSD, "ParameterBindings"))
        if bindings is None:
            continue
        binding = bindings.find(_q(SSD, "ParameterBinding"))
        values = binding.find(_q(SSD, "ParameterValues"))
        params = list(values.find(_q(SSV, "ParameterSet")).find(_q(SSV, "Parameters")))
        binding.remove(values)
        name = comp.get("name")
        for p in params:
            if p.get("name") in ITEMS:
                value = p.find(_q(SSV, "Integer"))
                p.remove(value)
                ET.SubElement(p, _q(SSV, "Enumeration"), value=ITEMS[p.get("name")][int(value.get("value"))])
        if name == "master_ctrl":
            for p in params:
                if p.get("name") == "lam[1]":
                    p.set("name", "lambda_1")
                    p.find(_q(SSV, "Real")).set("value", "3.3")
            mapping = ET.Element(_q(SSM, "ParameterMapping"), version="1.0")
            entry = ET.SubElement(mapping, _q(SSM, "MappingEntry"), source="lambda_1", target="lam[1]")
            ET.SubElement(entry, _q(SSC, "LinearTransformation"), factor="2", offset="0")
            ET.ElementTree(mapping).write(folder / "parameters" / "master_ctrl.ssm", xml_declaration=True,
                                          encoding="utf-8")
            ET.SubElement(binding, _q(SSD, "ParameterMapping"), source="parameters/master_ctrl.ssm")
        extra = ET.Element(_q(SSV, "Parameter"), name="not_a_variable_of_this_fmu")
        ET.SubElement(extra, _q(SSV, "Real"), value="1.0")
        _parameter_file(folder / "parameters" / f"{name}.ssv", params + [extra])
        binding.set("source", f"parameters/{name}.ssv")
    system_bindings = ET.Element(_q(SSD, "ParameterBindings"))
    ET.SubElement(system_bindings, _q(SSD, "ParameterBinding"), source="parameters/system.ssv", prefix="slave_ctrl.")
    eta = ET.Element(_q(SSV, "Parameter"), name="eta")
    ET.SubElement(eta, _q(SSV, "Real"), value="0.5")
    _parameter_file(folder / "parameters" / "system.ssv", [eta])
    system.insert(list(system).index(system.find(_q(SSD, "Connections"))) + 1, system_bindings)
    tree.write(folder / "SystemStructure.ssd", xml_declaration=True, encoding="utf-8")
    assert "ParameterValues" not in (folder / "SystemStructure.ssd").read_text()  # every value is in a file now
    assert '<ssv:Enumeration value="sum_of_sines"' in (folder / "parameters" / "channel_ms.ssv").read_text()
    return folder


def test_a_package_with_parameter_files_runs_the_json_scenario_to_the_bit(tool_package, tmp_path):
    ours = _run(SCENARIOS / "paper_1ms.json", tmp_path / "json")
    theirs = _run(tool_package, tmp_path / "ssp")
    assert ours.returncode == 0 and theirs.returncode == 0, theirs.stderr
    assert (tmp_path / "json" / "timeseries.csv").read_bytes() == (tmp_path / "ssp" / "timeseries.csv").read_bytes()
    resolved = json.loads((tmp_path / "ssp" / "resolved.json").read_text())["instances"]
    assert resolved["master_ctrl"]["parameters"]["lam[1]"] == 6.6 and "lambda_1" not in resolved["master_ctrl"]["parameters"]
    assert "not_a_variable_of_this_fmu" in theirs.stderr  # ignored, and said so


@pytest.mark.parametrize("case", ["missing file", "on a server", "inside the component", "another transformation",
                                  "another type"])
def test_a_binding_that_cannot_be_read_is_refused_naming_it(tool_package, tmp_path, case):
    folder = tmp_path / "pkg"
    shutil.copytree(tool_package, folder)
    ssd = folder / "SystemStructure.ssd"
    text = ssd.read_text()
    if case == "missing file":
        text = text.replace('source="parameters/master_plant.ssv"', 'source="parameters/nowhere.ssv"')
    elif case == "on a server":
        text = text.replace('source="parameters/master_plant.ssv"', 'source="https://example.invalid/operator.ssv"')
    elif case == "inside the component":
        text = text.replace('source="parameters/master_plant.ssv"', 'source="resources/p.ssv" sourceBase="component"')
    elif case == "another type":
        text = text.replace('source="parameters/master_plant.ssv"', 'source="parameters/master_plant.ssv" type="text/csv"')
    else:
        ssm = folder / "parameters" / "master_ctrl.ssm"
        ssm.write_text(ssm.read_text().replace("LinearTransformation", "IntegerMappingTransformation"))
    ssd.write_text(text)
    proc = _run(folder, tmp_path / "out")
    assert proc.returncode == 2, proc.stderr
    message = " ".join(proc.stderr.split())
    assert "ParameterBinding[1]" in message and "Traceback" not in proc.stderr
