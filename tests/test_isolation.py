"""FMUs that cannot run each other's Python code: content-named units, a built FMU
modified on disk, FMUs built from different sources in one run, and code that
collides with what the process has already imported."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from conftest import PROJECT
from orchestrator import build, isolation
from orchestrator.packaging import CONTENT_NAME, NAME_DIGITS, _rewrite_imports
from orchestrator.provenance import provenance
from orchestrator.runner import load_system


def _rezip(fmu: Path, out: Path, change) -> Path:
    """A copy of ``fmu`` at ``out`` with ``change(files)`` applied to its file dict."""
    with zipfile.ZipFile(fmu) as z:
        files = {i.filename: z.read(i) for i in z.infolist() if not i.is_dir()}
    change(files)
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in files.items():
            z.writestr(name, data)
    return out


def _unit(files: dict[str, bytes], base: str) -> str:
    return next(p.split("/")[1] for p in files if p.startswith(f"resources/{base}_"))


def _double_gravity(source: str) -> str:
    changed = source.replace("    g = p.g\n", "    g = 2.0 * p.g\n")  # the gravity of the arm's dynamics
    assert changed != source
    return changed


def _scenario(tmp_path: Path, name: str, instances: dict, stop: float = 0.5) -> Path:
    file = tmp_path / f"{name}.json"
    file.write_text(json.dumps({"instances": instances, "connections": [],
                                "experiment": {"stop": stop, "step": 0.001}}))
    return file


def _run(scenario: Path, out: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "orchestrator", "run", str(scenario), "--out", str(out),
                           "--quiet", "--no-figures"], cwd=PROJECT, capture_output=True, text=True)


def _final(out: Path, column: str) -> str:
    lines = (out / "timeseries.csv").read_text().splitlines()
    return lines[-1].split(",")[lines[0].split(",").index(column)]


def test_every_unit_a_project_fmu_bundles_is_named_for_its_content(fmus):
    shared: dict[str, str] = {}
    for model in build.MODELS:
        if build.is_c_model(model):
            continue
        units = isolation.bundled_units(fmus[model])
        assert {CONTENT_NAME.match(n)["base"] for n in units} == {"pythonfmu", "teleopmodels",
                                                                  build.MODELS[model][:-3]}, model
        for name, unit in units.items():
            assert CONTENT_NAME.match(name)["digest"] == unit.digest[:NAME_DIGITS]
            assert shared.setdefault(name, unit.digest) == unit.digest  # one tree: one package for all
        with zipfile.ZipFile(fmus[model]) as z:
            assert z.read("resources/slavemodule.txt").decode() in units


def test_the_import_rewrite_touches_import_statements_only():
    source = ('"""teleopmodels.arm"""\nfrom teleopmodels.arm import x, teleopmodels\n'
              "import teleopmodels.fmi as tm, os, pythonfmu\nfrom . import teleopmodels\nfrom .teleopmodels import a\n"
              'x = "from teleopmodels import y"\ndef f():\n    import teleopmodels; from pythonfmu.v import (a,\n'
              "        b)\nraise A from teleopmodels\n")
    assert _rewrite_imports(source, {"teleopmodels": "T_1", "pythonfmu": "P_2"}) == (
        '"""teleopmodels.arm"""\nfrom T_1.arm import x, teleopmodels\n'
        "import T_1.fmi as tm, os, P_2\nfrom . import teleopmodels\nfrom .teleopmodels import a\n"
        'x = "from teleopmodels import y"\ndef f():\n    import T_1; from P_2.v import (a,\n'
        "        b)\nraise A from teleopmodels\n")


def test_an_fmu_whose_bundled_code_was_modified_is_refused_before_the_run(tmp_path, fmus):
    """The issue's case: an Operator.fmu whose bundled arm.py doubles gravity."""
    def tamper(files):
        arm = f"resources/{_unit(files, 'teleopmodels')}/arm.py"
        files[arm] = _double_gravity(files[arm].decode()).encode()

    _rezip(fmus["Operator"], tmp_path / "Operator.fmu", tamper)
    doc = json.loads((PROJECT / "scenarios" / "paper_1ms.json").read_text())
    doc["instances"]["operator"]["fmu"] = "Operator.fmu"
    (tmp_path / "tampered.json").write_text(json.dumps(doc))
    proc = _run(tmp_path / "tampered.json", tmp_path / "out")
    assert proc.returncode == 2, proc.stderr
    message = " ".join(proc.stderr.split())
    assert "$.instances.operator.fmu" in message and "modified after it was built" in message
    assert "Traceback" not in proc.stderr and not (tmp_path / "out").exists()


def test_fmus_built_from_different_sources_each_run_their_own_code(tmp_path, fmus):
    """A TwoLinkArm built with doubled gravity, loaded first, beside the project's
    one: the project's arm falls exactly as it does alone, the modified one faster.
    With one shared ``teleopmodels`` both would have fallen alike."""
    sources = tmp_path / "src"
    shutil.copytree(build.SOURCES / "teleopmodels", sources / "teleopmodels",
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(build.SOURCES / "fmu_two_link_arm.py", sources)
    arm = sources / "teleopmodels" / "arm.py"
    arm.write_text(_double_gravity(arm.read_text()))
    subprocess.run([sys.executable, "-m", "orchestrator.packaging", str(sources / "fmu_two_link_arm.py"),
                    str(tmp_path / "Heavy.fmu")], cwd=PROJECT, check=True, capture_output=True)

    both = _scenario(tmp_path, "both", {"heavy": {"fmu": "Heavy.fmu"}, "arm": {"fmu": "TwoLinkArm"}})
    alone = _scenario(tmp_path, "alone", {"arm": {"fmu": "TwoLinkArm"}})
    assert _run(both, tmp_path / "both").returncode == 0
    assert _run(alone, tmp_path / "alone").returncode == 0
    assert _final(tmp_path / "both", "arm.q[1]") == _final(tmp_path / "alone", "arm.q[1]")
    assert float(_final(tmp_path / "both", "heavy.q[1]")) < float(_final(tmp_path / "alone", "arm.q[1]")) - 0.01

    recorded = {f["instances"][0]: f["code"] for f in json.loads((tmp_path / "both" / "run.json").read_text())["fmus"]}
    expected = {f["instances"][0]: f["code"] for f in provenance(load_system(both), [])["fmus"]}
    assert recorded == expected
    heavy, own = (next(d for n, d in recorded[i].items() if n.startswith("teleopmodels_")) for i in ("heavy", "arm"))
    assert heavy != own


def test_two_fmus_with_different_code_under_one_name_are_refused(tmp_path, fmus):
    def helper(text):
        return lambda files: files.update({"resources/helper.py": text.encode()})

    a = _rezip(fmus["Operator"], tmp_path / "A.fmu", helper("X = 1\n"))
    b = _rezip(fmus["Operator"], tmp_path / "B.fmu", helper("X = 2\n"))
    same = _rezip(fmus["Operator"], tmp_path / "Same.fmu", helper("X = 1\n"))
    isolation.check({"a": a, "same": same})
    with pytest.raises(isolation.CodeConflict, match="different code named 'helper'") as err:
        isolation.check({"a": a, "b": b})
    assert err.value.instance == "b"


def test_code_under_a_name_the_process_has_imported_must_be_the_same(tmp_path, fmus):
    """An FMU built before content names bundles a plain ``teleopmodels``; the host has
    imported its own. The same bytes pass, other bytes are refused."""
    import teleopmodels

    here = Path(teleopmodels.__file__).parent
    own = {f"resources/teleopmodels/{p.relative_to(here).as_posix()}": p.read_bytes()
           for p in here.rglob("*") if p.is_file() and "__pycache__" not in p.parts}
    same = _rezip(fmus["Operator"], tmp_path / "Same.fmu", lambda files: files.update(own))
    isolation.check({"same": same})
    other = _rezip(fmus["Operator"], tmp_path / "Other.fmu", lambda files: files.update(
        {**own, "resources/teleopmodels/arm.py": _double_gravity(own["resources/teleopmodels/arm.py"].decode()).encode()}))
    with pytest.raises(isolation.CodeConflict, match="already imported 'teleopmodels' from .* arm.py there differs"):
        isolation.check({"other": other})


def test_code_changed_between_the_check_and_the_start_is_refused(tmp_path, fmus):
    fmu = fmus["Operator"]
    isolation.check({"operator": fmu})
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path)
    script = next((tmp_path / "resources").glob("fmu_operator_*.py"))
    script.write_text(script.read_text() + "\nimport os  # planted\n")
    with pytest.raises(isolation.CodeConflict, match="changed on disk"):
        isolation.claim("operator", fmu, tmp_path)


def test_a_shared_package_outlives_the_folder_it_was_imported_from(tmp_path, fmus):
    """FMUs of one content share their package in ``sys.modules``; the first run's
    unzipped folder is gone when the second starts. The second run's channels replay
    a trace bundled in their own folder, and their modules were all imported with the
    package."""
    script = ("from orchestrator.runner import load_system, simulate\n"
              "simulate(load_system('scenarios/paper_1ms.json', stop=0.01))\n"
              "stats, table = simulate(load_system('scenarios/trace.json', stop=0.01))\n"
              "print(len(table.ticks()))\n")
    proc = subprocess.run([sys.executable, "-c", script], cwd=PROJECT, capture_output=True, text=True,
                          env={**os.environ, "TMPDIR": str(tmp_path)})
    assert proc.returncode == 0, proc.stderr
    assert int(proc.stdout) > 10 and not list(tmp_path.iterdir())


def test_a_study_whose_variants_bundle_different_code_under_one_name_is_refused_at_once(tmp_path, fmus):
    """Whether both could run would depend on which variants shared a worker process:
    refused before anything runs, in every layout."""
    from orchestrator.scenario import ScenarioError
    from orchestrator.study import load_study

    def helper(text):
        return lambda files: files.update({"resources/helper.py": text.encode()})

    fmu = {k: _rezip(fmus["Operator"], tmp_path / f"{k}.fmu", helper(text)) for k, text in
           (("A", "X = 1\n"), ("B", "X = 2\n"), ("Same", "X = 1\n"))}
    base = str(PROJECT / "scenarios" / "paper_1ms.json")
    variants = {"a": {"instances": {"operator": {"fmu": "A.fmu"}}},
                "same": {"instances": {"operator": {"fmu": "Same.fmu"}}}}
    (tmp_path / "ok.json").write_text(json.dumps({"base": base, "variants": variants}))
    assert list(load_study(tmp_path / "ok.json").variants) == ["a", "same"]
    variants["b"] = {"instances": {"operator": {"fmu": "B.fmu"}}}
    (tmp_path / "mixed.json").write_text(json.dumps({"base": base, "variants": variants}))
    with pytest.raises(ScenarioError) as err:
        load_study(tmp_path / "mixed.json")
    assert err.value.path == "$.variants.b" and "bundles Python code named 'helper'" in err.value.message
    assert "in variant 'a' (instance 'operator')" in err.value.message and fmu["B"].is_file()
