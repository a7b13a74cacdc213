"""A study's folder holds this study's results and nothing else: what a rerun replaces
goes, removed variants leave it, results are read back only when intact, no link is
followed, one study per folder."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from conftest import PROJECT, SCENARIOS
from orchestrator.files import FolderInUse, locked
from orchestrator.scenario import ScenarioError
from orchestrator.study import load_study, run_study
from orchestrator.study_folder import DIGESTS, part


def _study(file: Path, variants: dict) -> Path:
    file.write_text(json.dumps({"base": str(SCENARIOS / "jitter.json"), "experiment": {"stop": 0.05},
                                "variants": variants}))
    return file


def _loss(rate: float) -> dict:
    return {"instances": {"channel_ms": {"parameters": {"loss_rate": rate}}}}


def _trace(name: str) -> dict:
    return {"instances": {"channel_ms": {"parameters": {"delay_kind": "trace", "trace": name}}}}


def _stamps(out: Path) -> dict[str, int]:
    return {p.parent.name: p.stat().st_mtime_ns for p in out.glob(f"*/{DIGESTS}")}


def _dataset(out: Path) -> list[str]:
    return sorted(pq.read_table(out / "timeseries").column("variant").unique().to_pylist())


def test_a_rerun_replaces_what_it_reruns_and_removed_variants_leave(tmp_path, fmus):
    file, out = tmp_path / "study.json", tmp_path / "out"
    run_study(load_study(_study(file, {"a": _loss(0.0), "b": _trace("wan_30s.csv"), "c": _loss(0.1)})), out, 1)
    assert _dataset(out) == ["a", "b", "c"]
    before = _stamps(out)
    # c removed; b now fails in its run (a trace that is not there: only its FMU can tell)
    results = run_study(load_study(_study(file, {"a": _loss(0.0), "b": _trace("no_such_trace.csv")})), out, 1)
    assert results["a"].error is None and "channel_ms" in results["b"].error
    assert not (out / "c").exists() and not part(out, "c").parent.exists()
    assert not (out / "b" / "metrics.json").exists()  # the failed rerun left no old metrics
    assert json.loads((out / "b" / "run.json").read_text())["status"] == "failed"
    assert _dataset(out) == ["a"] and _stamps(out)["a"] == before["a"]  # a was read back, not run


def test_results_changed_on_disk_or_behind_a_link_are_run_again(tmp_path, fmus):
    file, out = _study(tmp_path / "study.json", {"a": _loss(0.0), "b": _loss(0.1)}), tmp_path / "out"
    run_study(load_study(file), out, 1)
    genuine = (out / "a" / "metrics.json").read_text()
    metrics = json.loads(genuine)
    metrics["sync"] = "edited"  # still valid JSON, not what the run wrote
    (out / "a" / "metrics.json").write_text(json.dumps(metrics))
    elsewhere = tmp_path / "elsewhere"  # b's folder moved away and linked back: not followed
    (out / "b").rename(elsewhere)
    (out / "b").symlink_to(elsewhere, target_is_directory=True)
    kept = {p.name: p.read_bytes() for p in elsewhere.iterdir()}
    before = _stamps(out)
    run_study(load_study(file), out, 1)
    assert (out / "a" / "metrics.json").read_text() == genuine and _stamps(out)["a"] != before["a"]
    assert not (out / "b").is_symlink() and (out / "b" / "metrics.json").is_file()
    assert {p.name: p.read_bytes() for p in elsewhere.iterdir()} == kept  # nothing written through the link
    lines = (out / "a" / DIGESTS).read_text().splitlines()
    assert sorted(line.split("  ")[1] for line in lines) == sorted(
        [f"a/{p.name}" for p in (out / "a").iterdir() if p.name != DIGESTS] + ["timeseries/variant=a/timeseries.parquet"])
    check = subprocess.run(["sha256sum", "-c", "--quiet", f"a/{DIGESTS}"], cwd=out, capture_output=True, text=True)
    assert check.returncode == 0, check.stdout + check.stderr


def test_a_link_where_the_dataset_goes_is_not_written_through(tmp_path, fmus):
    file, out = _study(tmp_path / "study.json", {"a": _loss(0.0)}), tmp_path / "out"
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    out.mkdir()
    (out / "timeseries").symlink_to(elsewhere, target_is_directory=True)
    run_study(load_study(file), out, 1)
    assert not (out / "timeseries").is_symlink() and part(out, "a").is_file()
    assert not list(elsewhere.iterdir())


def test_one_study_per_folder(tmp_path, fmus):
    out = tmp_path / "out"
    first = _study(tmp_path / "first.json", {"a": _loss(0.0)})
    run_study(load_study(first), out, 1)
    (tmp_path / "other").mkdir()
    second = _study(tmp_path / "other" / "first.json", {"a": _loss(0.0)})  # same name, another study
    with pytest.raises(ScenarioError) as err:
        run_study(load_study(second), out, 1)
    assert err.value.path == "--out" and f"holds the results of another study ({first})" in err.value.message
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "compare", str(second), "--out", str(out)],
                          cwd=PROJECT, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "holds the results of another study" in proc.stderr, proc.stderr
    with locked(out), pytest.raises(FolderInUse):  # the same study twice at once
        run_study(load_study(first), out, 1)
