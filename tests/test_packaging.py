"""The wheel carries everything a run needs, and runs outside the checkout."""
from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from orchestrator import build, cache

PROJECT = Path(__file__).resolve().parent.parent


def test_every_subpackage_and_source_is_in_the_package_list():
    tomllib = pytest.importorskip("tomllib")  # Python 3.11 on
    config = tomllib.loads((PROJECT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(config["packages"])
    found = {".".join(p.parent.relative_to(PROJECT).parts) for p in (PROJECT / "orchestrator").rglob("__init__.py")
             if "__pycache__" not in p.parts}
    assert found <= listed, f"not in pyproject's packages: {sorted(found - listed)}"
    assert {"teleopmodels", "teleop_fmus", "teleop_scenarios"} <= listed
    data = config["package-data"]
    assert "loops/*.c" in data["orchestrator"] and {"c/*.c", "c/*.h", "c/*.xml"} <= set(data["teleop_fmus"])


def test_the_wheel_holds_every_fmu_source_and_the_native_loop(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w",
                           str(tmp_path), str(PROJECT)], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    wheel, = tmp_path.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    for model, source in build.MODELS.items():
        assert f"teleop_fmus/{source}" in names, model
        if source.endswith(".c"):
            assert f"teleop_fmus/{source[:-2]}.xml" in names
    assert {f"teleop_scenarios/{f.name}" for f in (PROJECT / "scenarios").glob("*.json")} <= names
    for needed in ("orchestrator/loops/native.c", "orchestrator/scenario.schema.json", "orchestrator/writers/csv_writer.py",
                   "orchestrator/analysis/metrics.py", "teleopmodels/traces/wan_30s.csv", "teleop_fmus/c/fmu_common.h"):
        assert needed in names
    entry = next(n for n in names if n.endswith("entry_points.txt"))
    assert "teleop-cosim = orchestrator.cli:command" in zipfile.ZipFile(wheel).read(entry).decode()  # supervised


def test_builds_go_to_the_cache_keyed_by_their_sources(tmp_path, monkeypatch):
    monkeypatch.setenv(cache.VARIABLE, str(tmp_path / "c"))
    path = build.fmu_path("OperatorC")
    assert path.parent.parent == tmp_path / "c" / "fmus" and path.parent.name == build.source_hash("OperatorC")[:16]
    assert build.ensure_built(["OperatorC"]) == ["OperatorC"] and path.is_file()
    assert build.ensure_built(["OperatorC"]) == []  # the same sources: built once


def test_the_command_line_says_its_version_and_writes_results_under_the_working_folder(tmp_path):
    env = {**os.environ, "COLUMNS": "200"}
    version = subprocess.run([sys.executable, "-m", "orchestrator", "--version"], capture_output=True, text=True, env=env)
    assert version.returncode == 0 and version.stdout.startswith("teleop-cosim 0.1.0")
    run = subprocess.run([sys.executable, "-m", "orchestrator", "-q", "run", str(PROJECT / "scenarios" / "paper_1ms.json"),
                          "--stop", "0.05", "--quiet", "--no-figures"], cwd=tmp_path, capture_output=True, text=True,
                         env=env, timeout=300)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "results" / "paper_1ms" / "metrics.json").is_file()


def test_bundled_scenarios_are_listed_copied_and_run_by_name_a_file_winning(tmp_path, monkeypatch):
    from orchestrator import bundled

    catalogue = bundled.catalogue()
    on_disk = {f.name for f in (PROJECT / "scenarios").glob("*.json")}
    assert set(catalogue) == on_disk and catalogue["paper.json"][0] == "scenario"
    assert catalogue["network_montecarlo.json"][0] == "study"
    written = bundled.copy(tmp_path / "mine", ["paper", "jitter.json"])
    assert sorted(p.name for p in written) == ["jitter.json", "paper.json"]
    assert (tmp_path / "mine" / "paper.json").read_bytes() == (PROJECT / "scenarios" / "paper.json").read_bytes()
    assert bundled.copy(tmp_path / "mine", ["paper"]) == []  # an existing file is kept
    monkeypatch.chdir(tmp_path)
    assert bundled.resolve(Path("paper")) == bundled.folder() / "paper.json"
    (tmp_path / "paper.json").write_text("{}")
    assert bundled.resolve(Path("paper.json")) == Path("paper.json")  # the file of that name wins
    assert bundled.resolve(Path("elsewhere/paper.json")) == Path("elsewhere/paper.json")  # a path is a path
    try:
        bundled.copy(tmp_path, ["nope"])
        raise AssertionError("an unknown name was copied")
    except KeyError as exc:
        assert "nope.json" in str(exc) and "paper.json" in str(exc)


def test_the_cache_option_names_the_folder(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "--cache", str(tmp_path / "c"), "build", "OperatorC"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert [p.name for p in (tmp_path / "c" / "fmus").glob("*/*.fmu")] == ["OperatorC.fmu"]


def test_windows_is_refused_with_one_clear_line(monkeypatch):
    import orchestrator
    from orchestrator import build

    assert build.unsupported_platform("posix") is None
    why = build.unsupported_platform("nt")
    assert "Windows is not supported" in why
    monkeypatch.setattr(build, "unsupported_platform", lambda: why)  # the command and the API ask the same rule
    from orchestrator.cli import main
    assert main(["--version"]) == 2
    for call in (lambda: orchestrator.run("paper"), lambda: orchestrator.compare("loss.json"),
                 lambda: orchestrator.Simulation("paper")):
        with pytest.raises(RuntimeError, match="Windows is not supported"):
            call()
