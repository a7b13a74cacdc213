"""The C twins behind their FMI 3.0 face (:mod:`orchestrator.face3`): each passes
``fmpy validate``, and the paper scenario gives the FMI 2.0 twins' bytes with every
FMU an FMI 3.0 twin, and with one arm an FMI 3.0 twin among FMI 2.0 FMUs, on both
stepping loops."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from fmpy.validation import validate_fmu

from orchestrator.face3 import package_c_fmi3

PROJECT = Path(__file__).resolve().parents[1]
SOURCES = {"TwoLinkArmC": "two_link_arm", "NtsmControllerC": "ntsm_controller", "DelayChannelC": "delay_channel",
           "OperatorC": "operator", "EnvironmentC": "environment", "WaveControllerC": "wave_controller",
           "HandOperatorC": "hand_operator", "PdPlusDampingControllerC": "pd_plus_damping_controller"}
STOP = "1.0"


@pytest.fixture(scope="module")
def twins(tmp_path_factory):
    folder = tmp_path_factory.mktemp("twins3")
    out = {}
    for model, stem in SOURCES.items():
        out[model] = folder / f"{model}3.fmu"
        package_c_fmi3(PROJECT / "fmus" / "c" / f"{stem}.c", out[model])
    return out


def _run(file: Path, out: Path, loop: str) -> None:
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(file), "--stop", STOP, "--loop", loop,
                           "--out", str(out), "--quiet"], cwd=PROJECT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr


def _with(tmp_path: Path, twins, which) -> Path:
    doc = json.loads((PROJECT / "scenarios" / "paper_native.json").read_text())
    for name, inst in doc["instances"].items():
        if which(name):
            inst["fmu"] = str(twins[inst["fmu"]])
    file = tmp_path / f"paper3_{len(list(tmp_path.iterdir()))}.json"
    file.write_text(json.dumps(doc))
    return file


def test_every_fmi3_twin_passes_fmpy_validate(twins):
    for model, fmu in twins.items():
        assert validate_fmu(str(fmu)) == [], model


@pytest.mark.slow
@pytest.mark.parametrize("loop", ["native", "python"])
def test_the_paper_with_fmi3_twins_gives_the_fmi2_bytes(tmp_path, twins, loop):
    _run(PROJECT / "scenarios" / "paper_native.json", tmp_path / "fmi2", loop)
    _run(_with(tmp_path, twins, lambda name: True), tmp_path / "fmi3", loop)
    _run(_with(tmp_path, twins, lambda name: name == "master_plant"), tmp_path / "mixed", loop)
    for file in ("timeseries.csv", "metrics.json", "energy.csv"):
        reference = (tmp_path / "fmi2" / file).read_bytes()
        assert (tmp_path / "fmi3" / file).read_bytes() == reference, file
        assert (tmp_path / "mixed" / file).read_bytes() == reference, file
