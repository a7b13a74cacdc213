"""Outputs that stay in their folder and runs that do not step on each other: a
planted symlink, a folder in use, an earlier run's results, names that are no folder
names, and the Recorder FMU's file path."""
from __future__ import annotations

import copy
import json
import os
import stat
import subprocess
import sys

import pytest

from conftest import PROJECT, SCENARIOS, Single
from orchestrator.cli import main
from orchestrator.files import locked
from orchestrator.scenario import ScenarioError
from orchestrator.study import read_study

PAPER = SCENARIOS / "paper_1ms.json"
SHORT = ["--stop", "0.05", "--quiet", "--no-figures"]


def test_a_symlink_planted_at_run_log_is_replaced_not_followed(tmp_path, fmus):
    out, victim = tmp_path / "out", tmp_path / "victim.txt"
    out.mkdir()
    victim.write_text("keep me")
    (out / "run.log").symlink_to(victim)
    assert main(["run", str(PAPER), "--out", str(out), *SHORT]) == 0
    assert victim.read_text() == "keep me"
    assert not (out / "run.log").is_symlink() and "steps in" in (out / "run.log").read_text()


def test_a_folder_in_use_by_another_run_is_refused(tmp_path, fmus, capsys):
    out = tmp_path / "out"
    with locked(out):
        assert main(["run", str(PAPER), "--out", str(out), *SHORT]) == 1
    err = " ".join(capsys.readouterr().err.split())  # the console wraps long lines
    assert "is in use by another run" in err and "computed so far" not in err
    assert not (out / "run.json").exists()
    assert main(["run", str(PAPER), "--out", str(out), *SHORT]) == 0  # free again


def test_nothing_of_an_earlier_run_survives_beside_a_new_one(tmp_path, fmus):
    out = tmp_path / "out"
    out.mkdir()
    for stale in ("metrics.json", "fig5_master_error.png", "timeseries.mat", "timeseries.parquet"):
        (out / stale).write_text("from an earlier run")
    (out / "timeseries.parquet.parts").mkdir()
    (out / "notes.txt").write_text("the user's own")
    assert main(["run", str(PAPER), "--out", str(out), *SHORT]) == 0
    assert sorted(p.name for p in out.iterdir()) == [".lock", "metrics.json", "notes.txt", "run.json", "run.log",
                                                     "timeseries.csv"]
    assert json.loads((out / "metrics.json").read_text())["time_span"] == [0.0, 0.05]


def test_names_that_are_no_folder_names_are_refused(tmp_path, fmus):
    doc = json.loads((SCENARIOS / "paper_compare.json").read_text())
    doc["base"] = str(PAPER)
    doc["variants"][".."] = copy.deepcopy(doc["variants"]["PD1"])
    study = tmp_path / "study.json"
    study.write_text(json.dumps(doc))
    with pytest.raises(ScenarioError) as err:
        read_study(study)
    assert err.value.path == "$.variants" and "'..' does not match" in err.value.message
    dots = tmp_path / "...json"  # its stem is '..'
    dots.write_text(PAPER.read_text())
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(dots), *SHORT], cwd=PROJECT,
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "gives no results folder name ('..'): give --out" in " ".join(proc.stderr.split())
    assert not (PROJECT / "run.json").exists()


@pytest.mark.parametrize("path", ["/tmp/escaped.csv", "../escaped.csv", "sub/../../escaped.csv", ""])
def test_the_recorder_writes_only_below_the_working_directory(fmus, tmp_path, monkeypatch, path):
    monkeypatch.chdir(tmp_path)
    c = Single(fmus["Recorder"], {"file": path})
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        c.start()
    assert not (tmp_path.parent / "escaped.csv").exists() and not os.path.exists("/tmp/escaped.csv")


def test_the_recorder_writes_an_ordinary_file(fmus, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    os.umask(0o022)
    c = Single(fmus["Recorder"], {"file": "rec.csv"})
    c.start()
    c.step_to(0.001)
    c.close()
    assert stat.S_IMODE((tmp_path / "rec.csv").stat().st_mode) == 0o644
    assert (tmp_path / "rec.csv").read_text().splitlines()[1].startswith("0.0,")
