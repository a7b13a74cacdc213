"""Outputs that stay in their folder and runs that do not step on each other: a
planted symlink, a folder in use, an earlier run's results, names that are no folder
names, and the Recorder FMU's file path."""
from __future__ import annotations

import contextlib
import copy
import json
import os
import re
import stat
import subprocess
import sys
import zipfile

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
    for stale in ("metrics.json", "energy.csv", "fig5_master_error.png", "fig_energy.png", "timeseries.mat",
                  "timeseries.parquet"):
        (out / stale).write_text("from an earlier run")
    (out / "timeseries.parquet.parts").mkdir()
    (out / "notes.txt").write_text("the user's own")
    assert main(["run", str(PAPER), "--out", str(out), *SHORT]) == 0
    assert sorted(p.name for p in out.iterdir()) == [".lock", "energy.csv", "metrics.json", "notes.txt", "resolved.json",
                                                     "run.json", "run.log", "summary.txt", "timeseries.csv"]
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


def _scenario(tmp_path, change, name="s.json"):
    doc = json.loads(PAPER.read_text())
    change(doc)
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


BAD_INPUT = {
    "an Integer beyond 32 bits": (lambda d: d["instances"]["master_plant"]["parameters"].update({"substeps": 2**32 + 1}),
                                  "$.instances.master_plant.parameters['substeps']", "is Integer, got 4294967297"),
    "a reversed slice": (lambda d: d["connections"].append(["nobody.q[2:1]", "ghost.u[2:1]"]),
                         "$.connections[28]", "reversed slice"),
    "a slice too long": (lambda d: d["connections"].append(["master_plant.q[1:3000000]", "x.u[1:3000000]"]),
                         "$.connections[28]", "more than 10000 elements"),
    "a self-loop on a feedthrough FMU": (lambda d: d.update({"instances": {"e": {"fmu": "Environment"}},
                                                              "connections": [["e.F[1]", "e.q[1]"]], "recording": {}})
                                         or [d.pop(k) for k in ("analysis", "live")], "$.connections",
                                         "feeds its own input"),
    "a stop that needs too many steps": (lambda d: d["experiment"].update({"stop": 1e300}),
                                         "$.experiment.stop", "more than 1000000000 steps"),
    "a Real parameter that is not finite": (lambda d: d["instances"]["master_plant"]["parameters"].update({"m1": 1e400}),
                                            "$", "Infinity is not a number JSON knows"),
    "an analysis role naming the wrong instance": (lambda d: d["analysis"]["master"].update({"controller": "master_plant"}),
                                                   "$.analysis.master.controller",
                                                   "needs the controller 'master_plant' to have e[1], e[2], tau[1], tau[2]"),
}


@pytest.mark.parametrize("case", sorted(BAD_INPUT))
def test_bad_input_is_refused_before_anything_runs_with_exit_2(tmp_path, fmus, case):
    change, path, message = BAD_INPUT[case]
    file = _scenario(tmp_path, change)
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(file), "--out", str(out), *SHORT],
                          cwd=PROJECT, capture_output=True, text=True, timeout=120)
    err = " ".join(proc.stderr.split())
    assert proc.returncode == 2, err
    assert f"{file}: {path}: " in err and message in err and "Traceback" not in err
    assert not out.exists()  # refused before anything was written


@pytest.mark.parametrize("content, message", [
    (b"\xff\xfe{}", "not UTF-8 text"), (b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
    (b"[1, 2]", "must be a JSON object"), (b'{"instances": NaN}', "NaN is not a number JSON knows")])
def test_a_file_that_is_no_scenario_is_refused_with_its_reason(tmp_path, content, message):
    file = tmp_path / "s.json"
    file.write_bytes(content)
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(file)], cwd=PROJECT,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and message in " ".join(proc.stderr.split()) and "Traceback" not in proc.stderr


@pytest.mark.parametrize("make", ["not a zip", "no model description", "a broken model description"])
def test_an_fmu_file_that_is_no_fmu_is_refused(tmp_path, make):
    fmu = tmp_path / "Bad.fmu"
    if make == "not a zip":
        fmu.write_bytes(b"hello")
    else:
        with zipfile.ZipFile(fmu, "w") as z:
            z.writestr("modelDescription.xml" if make != "no model description" else "other.txt", "<fmiModelDescr")
    file = _scenario(tmp_path, lambda d: d["instances"]["operator"].update({"fmu": "Bad.fmu"}))
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(file)], cwd=PROJECT,
                          capture_output=True, text=True, timeout=60)
    err = " ".join(proc.stderr.split())
    assert proc.returncode == 2 and "$.instances.operator.fmu: Bad.fmu is not a readable FMU" in err, err


@pytest.mark.parametrize("argv", [["make-trace", "x.csv", "--period", "0"], ["bench", str(PAPER), "--runs", "0"],
                                  ["compare", str(SCENARIOS / "paper_compare.json"), "--jobs", "-1"],
                                  ["run", str(PAPER), "--step", "nan"], ["run", str(PAPER), "--stop", "-1"]])
def test_bad_command_line_values_are_refused(tmp_path, argv):
    proc = subprocess.run([sys.executable, "-m", "orchestrator", *argv], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    assert not (tmp_path / "x.csv").exists()


def test_the_readme_recording_example_names_an_output_with_brackets(tmp_path, fmus):
    from orchestrator.runner import load_system
    file = _scenario(tmp_path, lambda d: d.update({"recording": {"variables": ["master_ctrl.*", "master_plant.q[1]"]}}))
    columns = load_system(file).recording.columns
    assert "master_plant.q[1]" in columns and "master_plant.q[2]" not in columns


def test_a_full_disk_is_one_line_naming_the_file_and_keeps_the_rows_so_far(tmp_path, fmus, monkeypatch, capsys):
    """ENOSPC injected into the CSV writer after its second block: a one-line error with
    the path, exit 1, the first blocks on disk, the FMUs freed, no temporary folder."""
    import errno
    import tempfile

    from orchestrator.writers import csv_writer

    real_write, calls = csv_writer.CsvWriter.write, []

    def write(self, ticks, values):
        calls.append(len(ticks))
        if len(calls) > 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(self.path))
        real_write(self, ticks, values)

    monkeypatch.setattr(csv_writer.CsvWriter, "write", write)
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    out = tmp_path / "out"
    assert main(["run", str(PAPER), "--out", str(out), "--quiet", "--no-figures", "--stop", "20"]) == 1
    err = " ".join(capsys.readouterr().err.split())
    assert f"{out / 'timeseries.csv'}:No space left on device" in err.replace(" :", ":").replace(": ", ":")
    assert "Traceback" not in err
    rows = (out / "timeseries.csv").read_text().splitlines()
    assert len(rows) == 1 + calls[0] + calls[1]  # the header and the two blocks written
    assert json.loads((out / "run.json").read_text())["status"] == "failed"
    assert not list((tmp_path / "tmp").iterdir())  # the FMUs' temporary folder is gone


OUT_OF_RANGE = [
    ("DelayChannel", {"d0": -0.1, "delay_kind": 0}, "d0"),
    ("DelayChannel", {"d0": 0.05}, "d0"),                        # 0.05 - (0.05 + 0.06 + 0.02) < 0
    ("DelayChannel", {"w[2]": 20.0}, "a[1]"),                    # |d'| reaches 0.05 + 1.2 + 0.12 > 1
    ("DelayChannel", {"mode": 1, "loss_kind": 1, "loss_rate": 2.0}, "loss_rate"),
    ("DelayChannel", {"mode": 1, "jitter_kind": 1, "jitter_scale": -0.001}, "jitter_scale"),
    ("DelayChannel", {"mode": 1, "send_period": 1e-12}, "send_period"),
    ("Environment", {"k": -100.0}, "k"),
    ("TwoLinkArm", {"m1": 0.0}, "m1"),
    ("TwoLinkArm", {"fv[2]": -0.3}, "fv[2]"),
    ("DelayChannelC", {"d0": 0.05}, "d0"),                       # the C twin checks like the Python one
    ("DelayChannelC", {"w[2]": 20.0}, "a[1]"),
    ("EnvironmentC", {"k": -100.0}, "k"),
    ("TwoLinkArmC", {"l2": float("nan")}, "l2"),
    ("TwoLinkArmC", {"fc[1]": -0.1}, "fc[1]"),
    ("NtsmController", {"sigma": 1.5}, "sigma"),
    ("NtsmController", {"r1": 2.0}, "r1"),
    ("NtsmController", {"r2": 0.0}, "r2"),
    ("NtsmController", {"alpha[2]": -1.0}, "alpha[2]"),
    ("NtsmController", {"K1[1]": -12.5}, "K1[1]"),
    ("NtsmController", {"rbf_nodes": 0}, "rbf_nodes"),
    ("Ntsm1Controller", {"gamma": 1.0}, "gamma"),
    ("Ntsm1Controller", {"eps": 0.0}, "eps"),
    ("Ntsm2Controller", {"mu": -0.05}, "mu"),
    ("Ntsm2Controller", {"rho": 1.0}, "rho"),
    ("PdDampingController", {"K[2]": -40.0}, "K[2]"),
    ("PdPlusDampingController", {"D[1]": -4.0}, "D[1]"),
]


@pytest.mark.parametrize("model, params, name", OUT_OF_RANGE, ids=[f"{m}-{n}" for m, _, n in OUT_OF_RANGE])
def test_an_fmu_refuses_a_parameter_out_of_range_naming_it(fmus, caplog, model, params, name):
    c = Single(fmus[model], params)
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        c.start()
    assert f"parameter {name} must be" in caplog.text


@pytest.mark.slow
def test_the_project_scenarios_parameters_are_all_in_range(fmus):
    """Every scenario and every variant of every study initializes every FMU, refusing nothing."""
    from orchestrator.runner import load_system, simulate
    from orchestrator.scenario import with_overrides
    from orchestrator.study import load_study, variant_system
    for name in ("paper_1ms.json", "jitter.json", "trace.json"):
        simulate(load_system(SCENARIOS / name, stop=0.002))
    for file in sorted(SCENARIOS.glob("*.json")):
        if "variants" in json.loads(file.read_text()):
            study = load_study(file)
            for variant in study.variants.values():
                simulate(with_overrides(variant_system(study, variant), stop=0.002))


@pytest.fixture(scope="module")
def exported_ssp(tmp_path_factory, fmus):
    from orchestrator import ssp
    from orchestrator.runner import load_system
    folder = tmp_path_factory.mktemp("ssp") / "paper_ssp"
    ssp.export(load_system(PAPER), folder)
    return folder


SSP_DEFECTS = {
    "a Component without source": (lambda x: x.replace(' source="resources/TwoLinkArm.fmu"', "", 1),
                                   "Elements/Component[", "needs a source attribute"),
    "a Real without a value": (lambda x: re.sub(r'(<ssv:Real) value="[^"]*"', r"\1", x, count=1),
                               "Component[@name=", "its Real has no value attribute"),
    "a Real that is no number": (lambda x: re.sub(r'(<ssv:Real) value="[^"]*"', r'\1 value="heavy"', x, count=1),
                                 "Component[@name=", "'heavy' is no Real"),
    "an annotation that is no JSON": (lambda x: x.replace('"experiment"', '"experiment" oops', 1),
                                      "Annotation[@type='org.teleop-cosim.scenario']", "not valid JSON"),
    "an annotation that replaces the instances": (lambda x: x.replace('"experiment"', '"instances": {}, "experiment"', 1),
                                                  "Annotation[@type='org.teleop-cosim.scenario']", "unknown entries ['instances']"),
}


@pytest.mark.parametrize("case", sorted(SSP_DEFECTS))
def test_a_defective_ssp_is_refused_with_exit_2(tmp_path, exported_ssp, case):
    change, where, message = SSP_DEFECTS[case]
    folder = tmp_path / "defective"
    folder.mkdir()
    (folder / "resources").symlink_to(exported_ssp / "resources")
    ssd = (exported_ssp / "SystemStructure.ssd").read_text()
    assert change(ssd) != ssd
    (folder / "SystemStructure.ssd").write_text(change(ssd))
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(folder), "--out", str(tmp_path / "out")],
                          cwd=PROJECT, capture_output=True, text=True, timeout=60)
    err = " ".join(proc.stderr.split())
    assert proc.returncode == 2 and where in err and message in err and "Traceback" not in err, err
    assert not (tmp_path / "out").exists()


def _bomb(path, entries, megabytes=32):
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries.items():
            z.writestr(name, data)
        z.writestr("resources/zeros.bin", bytes(megabytes << 20))
    return path


def test_archives_that_expand_beyond_the_limits_are_refused_unread(tmp_path, fmus, exported_ssp):
    from orchestrator import archives
    from orchestrator.runner import load_system
    with zipfile.ZipFile(fmus["Operator"]) as z:
        operator = {i.filename: z.read(i) for i in z.infolist()}
    fmu = _bomb(tmp_path / "Bomb.fmu", operator)
    with zipfile.ZipFile(fmu) as z, pytest.raises(archives.ArchiveTooLarge, match="member resources/zeros.bin expands .* times"):
        archives.check(z)
    file = _scenario(tmp_path, lambda d: d["instances"]["operator"].update({"fmu": "Bomb.fmu"}))
    with pytest.raises(ScenarioError, match=r"\$\.instances\.operator\.fmu: Bomb\.fmu: this archive member resources/zeros.bin expands"):
        load_system(file)
    ssd = {"SystemStructure.ssd": (exported_ssp / "SystemStructure.ssd").read_bytes()}
    with pytest.raises(ScenarioError, match="this archive member"):
        load_system(_bomb(tmp_path / "bomb.ssp", ssd))
    with zipfile.ZipFile(_bomb(tmp_path / "fine.ssp", ssd, megabytes=8)) as z:  # small: any ratio is fine
        archives.check(z)


def test_a_megabyte_line_of_a_trace_is_not_echoed_whole(tmp_path, fmus):
    bad = tmp_path / "bad_trace.csv"
    bad.write_text("send_time,delay\n" + "x" * 1_000_000 + "\n")
    doc = json.loads((SCENARIOS / "trace.json").read_text())
    doc["instances"]["channel_ms"]["parameters"]["trace"] = str(bad)
    file = tmp_path / "t.json"
    file.write_text(json.dumps(doc))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(file), "--out", str(out), *SHORT],
                          cwd=PROJECT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and re.search(r"channel_ms: fmi2\w+ returned fmi2", proc.stderr)
    log = (out / "run.log").read_text()
    assert "bad_trace.csv, line 2: expected 'send_time,delay', got 'xxxxx" in log and len(log) < 20_000
    assert len(proc.stderr) < 5_000


def test_long_fmu_messages_are_clipped_saying_how_much_was_left_out():
    from orchestrator.slave import clipped
    assert clipped("abc", 5) == "abc"
    assert clipped("a" * 12, 5) == "aaaaa... (7 more characters)"


def _killer_operator(fmu, out, after):
    """A copy of Operator.fmu whose script SIGKILLs its own process at t >= ``after``:
    a new, plainly named module over the content-named original."""
    with zipfile.ZipFile(fmu) as z:
        files = {i.filename: z.read(i) for i in z.infolist()}
    script = files["resources/slavemodule.txt"].decode()
    files["resources/killer.py"] = (
        f"import os\nimport signal\nimport {script} as original\n\n\n"
        "class Operator(original.Operator):\n"
        "    def __init__(self, **kwargs):\n        super().__init__(**kwargs)\n\n"
        "    def do_step(self, t, h):\n"
        f"        if t >= {after}:\n            os.kill(os.getpid(), signal.SIGKILL)\n"
        "        return super().do_step(t, h)\n").encode()
    files["resources/slavemodule.txt"] = b"killer"
    with zipfile.ZipFile(out, "w") as z:
        for name, data in files.items():
            z.writestr(name, data)
    return out


@pytest.mark.slow
def test_a_study_whose_worker_dies_reports_that_variant_and_finishes_the_others(tmp_path, fmus):
    _killer_operator(fmus["Operator"], tmp_path / "Killer.fmu", after=0.02)
    doc = json.loads((SCENARIOS / "paper_compare.json").read_text())
    doc.update(base=str(PAPER), figures=[], variants={
        "first": {}, "dies": {"instances": {"operator": {"fmu": "Killer.fmu"}}}, "third": {}, "fourth": {}})
    study = tmp_path / "study.json"
    study.write_text(json.dumps(doc))
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "compare", str(study), "--stop", "0.1", "--jobs", "2",
                           "--out", str(out)], cwd=PROJECT, capture_output=True, text=True, timeout=300)
    err = " ".join(proc.stderr.split())
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "dies: its worker process died" in err
    for name in ("first", "third", "fourth"):
        assert json.loads((out / name / "run.json").read_text())["status"] == "complete"
    assert not (out / "dies" / "run.json").exists()  # it ran in the worker's folder, which died with it


@contextlib.contextmanager
def _tmpfs(where, options):
    """A tmpfs mounted at ``where`` (``options``: ``size=...``, ``ro``); the test is
    skipped where the machine does not let this process mount one."""
    where.mkdir()
    proc = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)], capture_output=True, text=True)
    if proc.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({proc.stderr.strip() or proc.returncode}); "
                    "the injected-ENOSPC test covers the writer")
    try:
        yield where
    finally:
        subprocess.run(["umount", str(where)], check=True)


def _run_into(out, tmp, *extra):
    return subprocess.run([sys.executable, "-m", "orchestrator", "run", str(PAPER), "--out", str(out), "--quiet",
                           "--no-figures", *extra], cwd=PROJECT, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "TMPDIR": str(tmp)})


def test_a_really_full_disk_keeps_whole_rows_and_says_how_the_run_ended(tmp_path, fmus):
    """A 300 KiB tmpfs: the CSV fills it at its first block; the file is cut back to
    its last whole row, and the room the run held back takes run.json and metrics.json."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    with _tmpfs(tmp_path / "disk", "size=300k") as disk:
        proc = _run_into(disk / "out", tmp)
        err = " ".join(proc.stderr.split())
        assert proc.returncode == 1 and f"{disk / 'out' / 'timeseries.csv'}: No space left on device" in err, err
        assert "Traceback" not in proc.stderr
        text = (disk / "out" / "timeseries.csv").read_text()
        rows = text.splitlines()[1:]
        assert text.endswith("\n") and len(rows) > 100
        complete = _run_into(tmp_path / "complete", tmp, "--stop", "1")
        assert complete.returncode == 0
        assert (tmp_path / "complete" / "timeseries.csv").read_text().startswith(text)  # the same rows, whole
        run = json.loads((disk / "out" / "run.json").read_text())
        assert run["status"] == "failed" and "No space left on device" in run["error"]
        end = json.loads((disk / "out" / "metrics.json").read_text())["time_span"][1]
        assert run["time_reached"] - 0.001 - 1e-9 <= end <= run["time_reached"]  # the step the CSV failed in, or the one before
        assert not (disk / "out" / ".reserve").exists()
    assert not list(tmp.iterdir())


def test_a_read_only_results_folder_is_one_line_naming_it(tmp_path, fmus):
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    with _tmpfs(tmp_path / "ro", "ro,size=64k") as ro:
        proc = _run_into(ro / "out", tmp)
    err = " ".join(proc.stderr.split())
    assert proc.returncode == 1 and f"{ro / 'out'}: Read-only file system" in err and "Traceback" not in err, err
    assert not list(tmp.iterdir())


@pytest.mark.parametrize("model", ["DelayChannel", "DelayChannelC"])
def test_a_channel_refuses_a_trace_in_continuous_mode(fmus, caplog, model):
    c = Single(fmus[model], {"delay_kind": 2})
    with pytest.raises(Exception, match="fmi2ExitInitializationMode"):
        c.start()
    assert "delay_kind trace needs mode packet" in caplog.text


def test_an_fmus_digest_is_computed_once_and_again_when_the_file_changes(tmp_path, monkeypatch):
    import os
    import zipfile

    from orchestrator import archives

    fmu = tmp_path / "m.fmu"

    def write(text: str, mtime_ns: int) -> None:
        with zipfile.ZipFile(fmu, "w") as z:
            z.writestr("modelDescription.xml", "<x/>")
            z.writestr("binaries/code", text)
        os.utime(fmu, ns=(mtime_ns, mtime_ns))

    write("first", 10**18)
    first = archives.content_digest(fmu)
    reads = []
    monkeypatch.setattr(zipfile.ZipFile, "read", lambda self, name: reads.append(name) or b"")
    assert archives.content_digest(fmu) == first and reads == []  # the same file: not read again
    monkeypatch.undo()
    write("other", 10**18 + 1)  # same size, same inode, another time: read again
    assert archives.content_digest(fmu) != first
    write("first", 10**18 + 2)
    assert archives.content_digest(fmu) == first


def test_a_model_description_is_parsed_once_and_again_when_the_file_is_replaced(tmp_path, fmus, monkeypatch):
    import os
    import zipfile

    import fmpy

    from orchestrator import model_description
    from orchestrator.files import write_atomically

    parsed = []
    parse = fmpy.read_model_description
    monkeypatch.setattr(fmpy, "read_model_description", lambda *a, **k: parsed.append(a[0]) or parse(*a, **k))
    fmu = tmp_path / "arm.fmu"
    data = fmus["TwoLinkArm"].read_bytes()
    fmu.write_bytes(data)
    os.utime(fmu, ns=(10**18, 10**18))
    first = model_description.read(fmu)
    assert model_description.read(fmu) is first and len(parsed) == 1  # the same file: not parsed again
    write_atomically(fmu, data)  # replaced by the same bytes: a new inode, the same size and time
    os.utime(fmu, ns=(10**18, 10**18))
    assert model_description.read(fmu).modelName == first.modelName and len(parsed) == 2
    with zipfile.ZipFile(fmu) as z:
        entries = {name: z.read(name) for name in z.namelist()}
    entries["modelDescription.xml"] = entries["modelDescription.xml"].replace(
        f'modelName="{first.modelName}"'.encode(), f'modelName="{first.modelName[::-1]}"'.encode(), 1)
    with zipfile.ZipFile(fmu, "w") as z:  # changed in place
        for name, member in entries.items():
            z.writestr(name, member)
    assert model_description.read(fmu).modelName == first.modelName[::-1] and len(parsed) == 3
