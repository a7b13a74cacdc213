"""The registries (coupling schemes, result formats) and the contracts around them:
what the schema, the command line and the README offer comes from the registry;
times that are not whole ticks and unknown names are scenario errors with a path;
overrides make a new system; files are written atomically, 0644, through no symlink."""
from __future__ import annotations

import copy
import json
import os
import stat

import pytest

from conftest import PROJECT, SCENARIOS
from orchestrator import coupling, writers
from orchestrator.cli import _parser
from orchestrator.files import GrowingFile, write_atomically
from orchestrator.layout import ValueLayout
from orchestrator.runner import load_system
from orchestrator.scenario import ScenarioError, with_overrides
from teleopmodels.kinds import DelayKind, JitterKind, checked, described

PAPER = json.loads((SCENARIOS / "paper_1ms.json").read_text())
README = (PROJECT / "README.md").read_text()


def _write(tmp_path, change):
    doc = copy.deepcopy(PAPER)
    change(doc)
    path = tmp_path / "s.json"
    path.write_text(json.dumps(doc))
    return path


def test_registries_hold_the_schemes_and_formats_and_the_readme_shows_them():
    assert list(coupling.SCHEMES) == ["gauss-seidel", "jacobi"]
    assert list(writers.FORMATS) == ["csv", "mat", "parquet"]
    assert coupling.markdown_table() in README
    assert writers.markdown_table() in README


def test_the_command_line_offers_what_the_registries_hold():
    actions = {a.dest: a for a in _parser()._subparsers._group_actions[0].choices["run"]._actions}
    assert list(actions["coupling"].choices) == list(coupling.SCHEMES)
    assert actions["format"].type("parquet,csv") == ["parquet", "csv"]
    with pytest.raises(Exception, match="unknown format 'xlsx'"):
        actions["format"].type("csv,xlsx")


@pytest.mark.parametrize("change, path, message", [
    (lambda d: d["experiment"].update({"coupling": "newton"}), "$.experiment.coupling", "'newton' is not one of"),
    (lambda d: d.update({"recording": {"formats": ["hdf5"]}}), "$.recording.formats[0]", "'hdf5' is not one of"),
    (lambda d: d["experiment"].update({"step": 1.5e-10}), "$.experiment.step", "not a whole number of 1 ns ticks"),
    (lambda d: d.update({"recording": {"interval": 0.0100000001}}), "$.recording.interval", "not a whole number"),
], ids=["coupling", "format", "step", "interval"])
def test_unknown_names_and_fractional_ticks_are_scenario_errors(tmp_path, fmus, change, path, message):
    file = _write(tmp_path, change)
    with pytest.raises(ScenarioError) as err:
        load_system(file)
    assert err.value.path == path and message in err.value.message


def test_command_line_overrides_are_checked_and_make_a_new_system(fmus):
    system = load_system(SCENARIOS / "paper_1ms.json")
    for kwargs, option in (({"step": 1e-10 / 3}, "--step"), ({"stop": -1.0}, "--stop"),
                           ({"coupling": "newton"}, "--coupling"), ({"record_interval": 0.0}, "--record-interval")):
        with pytest.raises(ScenarioError) as err:
            with_overrides(system, **kwargs)
        assert err.value.path == option
    changed = with_overrides(system, stop=1.0, step=0.002, coupling="jacobi", record_interval=0.01, formats=["mat"])
    assert (changed.experiment.stop, changed.experiment.step, changed.experiment.coupling) == (10**9, 2 * 10**6, "jacobi")
    assert (changed.recording.interval, changed.recording.formats) == (10**7, ("mat",))
    ex = system.experiment  # the original is untouched
    assert (ex.stop, ex.step, ex.coupling, system.recording.interval) == (30 * 10**9, 10**6, "gauss-seidel", None)


def test_jacobi_puts_every_instance_in_one_stage(fmus):
    system = load_system(SCENARIOS / "paper_1ms.json", coupling="jacobi")
    assert coupling.stages(system) == [list(PAPER["instances"])]


def test_an_observer_need_that_is_no_real_output_is_a_scenario_error(fmus):
    system = load_system(SCENARIOS / "paper_1ms.json")
    with pytest.raises(ScenarioError, match="'master_ctrl.K1\\[1\\]' is needed"):
        ValueLayout.of(system, ["master_ctrl.K1[1]"])
    layout = ValueLayout.of(system, ["master_plant.q[1]", "master_plant.q[1]"])
    start, reads = layout.offsets["master_plant"], layout.reads["master_plant"]
    assert layout.columns[start:start + len(reads)] == [f"master_plant.{v}" for v in reads]  # one contiguous slice
    assert reads.count("q[1]") == 1


def test_files_are_replaced_atomically_with_mode_0644_and_never_through_a_symlink(tmp_path):
    os.umask(0o022)
    target = tmp_path / "victim.txt"
    target.write_text("keep me")
    for name, write in (("a.json", lambda p: write_atomically(p, "new\n")),
                        ("b.csv", lambda p: GrowingFile(p).close())):
        link = tmp_path / name
        link.symlink_to(target)
        write(link)
        assert not link.is_symlink() and stat.S_IMODE(link.stat().st_mode) == 0o644
    assert target.read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.csv", "victim.txt"]  # no temporary left


def test_a_failed_write_leaves_the_old_file(tmp_path):
    path = tmp_path / "metrics.json"
    path.write_text("old")
    with pytest.raises(TypeError):
        write_atomically(path, None)
    assert path.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["metrics.json"]


def test_channel_kinds_are_checked_by_name():
    assert checked(DelayKind, 2, "delay_kind") is DelayKind.TRACE
    assert described(JitterKind) == "0 none; 1 uniform; 2 normal; 3 gamma; 4 pareto"
    with pytest.raises(ValueError, match=r"jitter_kind must be one of 0 none; .*; 4 pareto; got 7"):
        checked(JitterKind, 7, "jitter_kind")
