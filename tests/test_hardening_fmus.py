"""Hardening, round two, on the FMU side: FMUs that lie in their model description,
exports that pack two FMUs of one name, a native library without the loop's symbols,
SSP attributes that are no numbers."""
from __future__ import annotations

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import SCENARIOS
from orchestrator import container, ssp
from orchestrator.runner import load_system
from orchestrator.scenario import ScenarioError
from probe import build_probe


@pytest.fixture(scope="module")
def namesakes(tmp_path_factory) -> tuple[Path, Path]:
    """Two different probe FMUs of one file name (the second has one output more)."""
    root = tmp_path_factory.mktemp("namesakes")
    return build_probe(root / "a", "Probe"), build_probe(root / "b", "Probe", aliases=("y_more",))


def test_exports_keep_two_different_fmus_of_one_file_name_apart(tmp_path, namesakes):
    a, b = namesakes
    doc = {"instances": {"one": {"fmu": str(a)}, "two": {"fmu": str(b)}, "again": {"fmu": str(a)}},
           "connections": [], "experiment": {"stop": 0.01, "step": 0.001}}
    (tmp_path / "s.json").write_text(json.dumps(doc))
    system = load_system(tmp_path / "s.json")
    archive = ssp.export(system, tmp_path / "s.ssp")
    with zipfile.ZipFile(archive) as z:
        packed = sorted(n for n in z.namelist() if n.startswith("resources/"))
        assert len(packed) == 2 and all(n.startswith("resources/Probe_") for n in packed)  # one per content
        assert sorted(z.read(n) for n in packed) == sorted([a.read_bytes(), b.read_bytes()])
    back = ssp.load(archive, lambda name: None)
    assert [v.name for v in back.instances["two"].md.modelVariables][-1] == "y_more"
    assert "y_more" not in {v.name for v in back.instances["one"].md.modelVariables}
    assert back.instances["one"].fmu.name == back.instances["again"].fmu.name != back.instances["two"].fmu.name
    paths = container.description(system)["path"]
    assert paths["one.fmu"] == paths["again.fmu"] != paths["two.fmu"]


def test_fmus_of_distinct_names_keep_their_names_in_an_export(tmp_path, fmus):
    with zipfile.ZipFile(ssp.export(load_system(SCENARIOS / "paper_1ms.json"), tmp_path / "p.ssp")) as z:
        assert "resources/TwoLinkArm.fmu" in z.namelist()


def _edited(fmu: Path, out: Path, old: str, new: str) -> Path:
    """A copy of ``fmu`` whose modelDescription.xml has ``old`` replaced by ``new``."""
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                text = data.decode()
                assert old in text
                data = text.replace(old, new, 1).encode()
            dst.writestr(item, data)
    return out


@pytest.mark.parametrize("old, new, said", [
    ('name="tag"', 'name="gain"', 'The variable name "gain" (line'),  # two variables of one name
    ('<Real start="2.0"/>', '<Real start="two"/>', "'two' is not a valid value of the atomic type 'xs:double'"),
    ('<Real start="2.0"/>', '<Real/>', 'Variable "gain" (line'),  # a parameter without its start value
    ('causality="parameter" variability="fixed" initial="exact"><Real start="2.0"/>',
     'causality="parameter" variability="continuous" initial="exact"><Real start="2.0"/>',
     'The combination causality="parameter" and variability="continuous"'),
])
def test_an_fmu_whose_model_description_fails_fmpys_validation_is_refused_naming_it(tmp_path, namesakes, old, new,
                                                                                     said):
    from orchestrator.scenario import ScenarioError
    fmu = _edited(namesakes[0], tmp_path / "Probe.fmu", old, new)
    (tmp_path / "s.json").write_text(json.dumps({"instances": {"odd": {"fmu": str(fmu)}}, "connections": [],
                                                 "experiment": {"stop": 0.01, "step": 0.001}}))
    with pytest.raises(ScenarioError) as err:
        load_system(tmp_path / "s.json")
    assert err.value.path == "$.instances.odd.fmu" and "fails fmpy's validation" in err.value.message
    assert said in err.value.message and "\n" not in err.value.message


def test_a_native_library_without_the_loops_symbols_is_not_used(tmp_path):
    # in a process and a cache of their own: this session's library stays as it is
    code = ("import os, sys; from pathlib import Path; from orchestrator import cache, loops; "
            "from orchestrator.loops import native; from orchestrator.packaging import compile_shared; "
            "src = Path('other.c'); src.write_text('int other(void) { return 1; }\\n'); "
            "path = native.library_path(); cache.private(path.parent); compile_shared(src, path, []); "
            "cache.record(path); why = native.unavailable(); print(why); "
            "sys.exit(0 if loops.choose('auto') == 'python' else 'the library was used')")
    env = {**os.environ, "TELEOP_COSIM_CACHE": str(tmp_path / "cache")}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, env=env,
                          timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip().endswith("has no symbol teleop_steps: it is not the stepping loop of this native.c")


@pytest.mark.parametrize("attribute, text", [("stopTime", "soon"), ("stopTime", "inf"), ("startTime", "nan")])
def test_an_ssp_time_that_is_no_finite_number_is_refused_naming_it(tmp_path, namesakes, attribute, text):
    import re
    (tmp_path / "s.json").write_text(json.dumps({"instances": {"a": {"fmu": str(namesakes[0])}}, "connections": [],
                                                 "experiment": {"stop": 0.01, "step": 0.001}}))
    folder = ssp.export(load_system(tmp_path / "s.json"), tmp_path / "package")
    ssd = (folder / ssp.SSD_NAME).read_text()
    ssd = re.sub(r"<ssd:Annotations>\s*<ssc:Annotation type=\"[^\"]*teleop[^\"]*\">.*?</ssd:Annotations>\s*", "",
                 ssd, flags=re.S)  # no scenario carried: the times come from DefaultExperiment
    assert "Scenario" not in ssd
    ssd = re.sub(rf'{attribute}="[^"]*"', f'{attribute}="{text}"', ssd)
    (folder / ssp.SSD_NAME).write_text(ssd)
    with pytest.raises(ScenarioError) as err:
        ssp.document(folder, step=0.001)
    assert err.value.path == f"DefaultExperiment/@{attribute}" and f"'{text}' is not a finite number" in err.value.message


def test_a_start_value_the_analysis_reads_but_the_fmu_does_not_give_is_one_line(tmp_path, fmus):
    import re

    with zipfile.ZipFile(fmus["TwoLinkArm"]) as z:
        xml = z.read("modelDescription.xml").decode()
    # l1 as a calculated parameter: legal FMI without a start value, which the analysis needs for the arm's tip
    changed = re.sub(r'(name="l1" valueReference="\d+" description="[^"]*") causality="parameter" '
                     r'variability="fixed" initial="exact">\s*<Real start="[^"]*"', r'\1 causality="calculatedParameter" '
                     r'variability="fixed" initial="calculated">\n      <Real', xml)
    assert changed != xml
    index = xml[:xml.index('name="l1"')].count("<ScalarVariable")  # 1-based: the one opened just before
    changed = re.sub(r"(<InitialUnknowns>\s*)", rf'\1<Unknown index="{index}"/>\n    ', changed, count=1)
    fmu = _edited(fmus["TwoLinkArm"], tmp_path / "TwoLinkArm.fmu", xml, changed)
    doc = json.loads((SCENARIOS / "paper_1ms.json").read_text())
    doc["instances"]["master_plant"]["fmu"] = str(fmu)
    (tmp_path / "s.json").write_text(json.dumps(doc))
    with pytest.raises(ScenarioError) as err:  # refused as the scenario is read, before anything runs
        load_system(tmp_path / "s.json", stop=0.01)
    assert err.value.path == "$.analysis" and "instance 'master_plant' has no start value for 'l1'" in err.value.message
