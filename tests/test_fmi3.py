"""FMI 3.0 co-simulation FMUs from another tool, alone and beside FMI 2.0 ones.

The FMU is ``tests/fmus/fmi3_probe.c`` (built by :mod:`fmi3_probe` with the model
descriptions of each case): every FMI 3.0 type as parameter, input and output, arrays,
an event, self-termination, a fixed step, a clock. Each case runs on both stepping
loops and agrees with ``fmpy.simulate_fmu`` to the bit, but for the output that
reports the step size (fmpy's steps carry its floating-point time's rounding).
"""
from __future__ import annotations

import csv
import json
import subprocess
import sys
from pathlib import Path

import fmpy
import numpy as np
import pyarrow.parquet as pq
import pytest
from fmpy.validation import validate_fmu
from scipy.io import loadmat

from fmi3_probe import INT_STARTS, build_probe

PROJECT = Path(__file__).resolve().parents[1]
LOOPS = ("python", "native")
_INTS = ("int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64")


@pytest.fixture(scope="module")
def probes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fmi3")
    return {"probe": build_probe(folder), "fixed": build_probe(folder, "Fixed3", variable_step=False, fixed_step=0.05),
            "plain": build_probe(folder, "Plain3", event_mode=False),
            "clock": build_probe(folder, "Clock3", clock=True),
            "once": build_probe(folder, "Once3", once_per_process=True),
            "tool": build_probe(folder, "Tool3", needs_tool=True)}


def _scenario(folder: Path, instances: dict, connections=(), **experiment) -> Path:
    doc = {"instances": instances, "connections": list(connections),
           "experiment": {"stop": 1.0, "step": 0.1, **experiment}, "recording": {"formats": ["csv", "parquet", "mat"]}}
    file = folder / "s.json"
    file.write_text(json.dumps(doc))
    return file


def _run(file: Path, out: Path, *extra: str) -> tuple[int, str]:
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(file), "--out", str(out), "--quiet", *extra],
                          cwd=PROJECT, capture_output=True, text=True, timeout=120)
    return proc.returncode, " ".join(proc.stderr.split())


def _csv(path: Path) -> dict[str, list[str]]:
    with path.open() as f:
        rows = list(csv.reader(f))
    return {name: [row[j] for row in rows[1:]] for j, name in enumerate(rows[0])}


def _flat(result, name: str) -> dict[str, np.ndarray]:
    """fmpy's result column ``name`` by our element names (``w[2]``, ``m[1,3]``)."""
    col = result[name]
    if col.ndim == 1:
        return {name: col}
    out = {}
    for index in np.ndindex(col.shape[1:]):
        out[f"{name}[{','.join(str(i + 1) for i in index)}]"] = col[(slice(None), *index)]
    return out


def test_the_probes_pass_fmpy_validate(probes):
    for name in ("probe", "fixed", "plain", "once"):
        assert validate_fmu(str(probes[name])) == [], name


@pytest.mark.parametrize("loop", LOOPS)
def test_every_type_and_array_is_set_connected_recorded_and_agrees_with_fmpy(tmp_path, probes, loop):
    fmu = str(probes["probe"])
    given = {"p_int64": 9007199254740993, "k[2]": 5.0, "label": "hello", "blob": "0a0b0c", "mode": "stop",
             "ua[1]": 1.0, "u64": 0.25, "u_uint64": 3, "event_time": 0.45}
    types = [f"y_{t}" for t in _INTS]
    file = _scenario(tmp_path, {"a": {"fmu": fmu, "parameters": given}, "b": {"fmu": fmu, "parameters": {"n": 2}}},
                     [["a.y64", "b.u64"], ["a.y32", "b.u32"], ["a.yb", "b.ub"], ["a.ymode", "b.umode"],
                      ["a.m[1,1:3]", "b.ua[1:3]"], *[[f"a.{y}", f"b.u_{y[2:]}"] for y in types]])
    code, err = _run(file, tmp_path / "out", "--loop", loop)
    assert code == 0, err
    rows = _csv(tmp_path / "out" / "timeseries.csv")
    # 2^53 + 1 and 2^64 - 6 + 3 + steps survive exactly: a float64 could hold neither
    assert rows["a.y_int64"][0] == "9007199254740993"
    assert rows["a.y_uint64"][2] == str(2**64 - 1) and rows["a.y_uint64"][3] == "0"  # UInt64 wraps
    assert rows["b.y_int64"][0] == str(2 * 9007199254740993)  # connected Int64 -> Int64, exactly
    assert rows["a.label_len"][0] == "5" and rows["a.blob_sum"][0] == str(0x0a + 0x0b + 0x0c)
    # b (feedthrough, after a) reads a's m[1, j] = 10 + j + t of the same instant
    assert [rows[f"b.ya[{j}]"][-1] for j in (1, 2, 3)] == [repr(k * (10.0 + k + 1.0)) for k in (1, 2, 3)]
    assert "b.w[2]" in rows and "b.w[3]" not in rows  # sized by the structural parameter n = 2
    assert rows["a.events"][4] == "0" and rows["a.events"][5] == "1"  # handled in event mode at 0.45 s, in (0.4, 0.5]
    assert set(rows["a.event_mode_used"]) == {"1"}

    alone = fmpy.simulate_fmu(fmu, stop_time=1.0, output_interval=0.1, use_event_mode=True,
                              start_values={**{k: v for k, v in given.items() if "[" not in k},
                                            "mode": 3, "k": [1.0, 5.0, 3.0], "ua": [1.0, 0.0, 0.0],
                                            "blob": "0a0b0c"})
    # fmpy samples the event's time twice, before and after Event Mode; ours is the one after
    alone = alone[np.append(alone["time"][1:] != alone["time"][:-1], True)]
    compared = 0
    for name in alone.dtype.names[1:]:
        for element, values in _flat(alone, name).items():
            ours = rows[f"a.{element}"]
            if element == "h_out":  # fmpy's steps carry its floating time's rounding, ours are whole ticks
                assert set(ours[1:]) == {"0.1"} and np.abs(values[1:] - 0.1).max() < 1e-15
                continue
            if element.split("[")[0] in ("y64", "m", "w"):  # + t: fmpy's time is n * 0.1, ours n ticks / 1e9
                np.testing.assert_allclose(np.array(ours, dtype=float), values, rtol=1e-15, atol=0, err_msg=element)
                compared += 1
                continue
            expected = [str(int(v)) if values.dtype.kind in "iub" else repr(float(v)) for v in values]
            assert ours == expected, element
            compared += 1
    assert compared == 29

    table = pq.read_table(tmp_path / "out" / "timeseries.parquet")
    kinds = {f.name: str(f.type) for f in table.schema}
    assert kinds["a.y_int64"] == "int64" and kinds["a.y_uint64"] == "uint64" and kinds["a.y32"] == "float"
    assert kinds["a.y_int8"] == "int8" and kinds["a.yb"] == "bool" and kinds["a.ymode"] == "int32"
    assert table.column("a.y_int64").to_pylist()[0] == 9007199254740993
    assert table.schema.field("a.y64").metadata[b"unit"] == b"m"
    signals = loadmat(str(tmp_path / "out" / "timeseries.mat"))["signals"][0, 0]
    assert signals["a_y_uint64"].dtype == np.uint64 and int(signals["a_y_int64"][0, 0]) == 9007199254740993


@pytest.mark.parametrize("loop", LOOPS)
def test_an_fmi3_fmu_that_ends_its_simulation_ends_the_run_normally(tmp_path, probes, loop):
    fmu = str(probes["probe"])
    file = _scenario(tmp_path, {"a": {"fmu": fmu, "parameters": {"stop_time": 0.55}}, "b": {"fmu": fmu}},
                     [["a.y64", "b.u64"]])
    code, err = _run(file, tmp_path / "out", "--loop", loop)
    assert code == 0, err
    run = json.loads((tmp_path / "out" / "run.json").read_text())
    assert "a ended its simulation (terminateSimulation)" in err, err
    assert run["status"] == "terminated" and run["terminated_by"] == {"instance": "a", "last_successful_time": 0.6}
    rows = _csv(tmp_path / "out" / "timeseries.csv")
    assert rows["time"][-1] == "0.5"  # the communication point before the step that ended it
    alone = fmpy.simulate_fmu(fmu, stop_time=1.0, output_interval=0.1, start_values={"stop_time": 0.55})
    # fmpy records the terminating step's end as well; up to the point before, the same values
    assert len(alone) == len(rows["time"]) + 1
    assert rows["a.y64"] == [repr(float(v)) for v in alone["y64"][:-1]]


@pytest.mark.parametrize("loop", LOOPS)
def test_without_event_mode_the_fmu_handles_its_event_itself(tmp_path, probes, loop):
    file = _scenario(tmp_path, {"a": {"fmu": str(probes["plain"]), "parameters": {"event_time": 0.45}}})
    code, err = _run(file, tmp_path / "out", "--loop", loop)
    assert code == 0, err
    rows = _csv(tmp_path / "out" / "timeseries.csv")
    assert set(rows["a.event_mode_used"]) == {"0"} and rows["a.events"][5] == "1"


def test_a_fixed_step_fmu_runs_on_a_multiple_of_its_internal_step_only(tmp_path, probes):
    fmu = str(probes["fixed"])
    assert _run(_scenario(tmp_path, {"a": {"fmu": fmu}}, step=0.1), tmp_path / "ok")[0] == 0
    code, err = _run(_scenario(tmp_path, {"a": {"fmu": fmu}}, step=0.125, stop=1.0), tmp_path / "no")
    assert code == 2 and "$.instances.a.fmu" in err and "fixedInternalStepSize" in err, err


@pytest.mark.parametrize("case, message", [
    ("clock", "its variable 'tick' is a Clock: clocks are not supported"),
    ("tool", "needs its execution tool"),
])
def test_what_this_master_cannot_give_is_refused_at_load(tmp_path, probes, case, message):
    code, err = _run(_scenario(tmp_path, {"a": {"fmu": str(probes[case])}}), tmp_path / "out")
    assert code == 2 and "$.instances.a.fmu" in err and message in err, err


def test_only_once_per_process_is_kept(tmp_path, probes):
    fmu = str(probes["once"])
    code, err = _run(_scenario(tmp_path, {"a": {"fmu": fmu}, "b": {"fmu": fmu}}), tmp_path / "out")
    assert code == 2 and "canBeInstantiatedOnlyOncePerProcess" in err, err


@pytest.mark.parametrize("instances, connections, message", [
    ({"p_int64": 2**63}, [], "'p_int64' of Fmi3Probe is Int64, got 9223372036854775808"),
    ({"p_uint8": -1}, [], "'p_uint8' of Fmi3Probe is UInt8, got -1"),
    ({"blob": "0g"}, [], "'blob' of Fmi3Probe is Binary (hexadecimal digits)"),
    ({}, [["a.y_int64", "b.u64", {"convert": True}]], "a 64-bit integer does not convert into a Real"),
    ({}, [["a.y_int8", "b.u64"]], 'add {"convert": true}'),
    ({}, [["a.y64", "b.u32"]], "only an output of Integer, Enumeration, Boolean, Float32"),
    ({}, [["a.y64", "b.ua[1]"]], "FMI 3.0 sets the array input 'ua' whole"),
])
def test_fmi3_start_values_and_connections_follow_the_rules(tmp_path, probes, instances, connections, message):
    fmu = str(probes["probe"])
    file = _scenario(tmp_path, {"a": {"fmu": fmu, "parameters": instances}, "b": {"fmu": fmu}}, connections)
    code, err = _run(file, tmp_path / "out")
    assert code == 2 and message in err, err


def test_a_converted_connection_and_a_mixed_fmi2_fmi3_system(tmp_path, probes):
    from probe import build_probe as build_fmi2_probe

    fmi2 = str(build_fmi2_probe(tmp_path))
    fmu = str(probes["probe"])
    file = _scenario(tmp_path, {"a": {"fmu": fmu, "parameters": {"u64": 1.5}}, "b": {"fmu": fmi2},
                                "c": {"fmu": fmu}},
                     [["a.y64", "b.u"], ["b.y_int", "c.u_int32"], ["a.y_uint8", "c.u64", {"convert": True}]])
    for loop in LOOPS:
        code, err = _run(file, tmp_path / loop, "--loop", loop)
        assert code == 0, err
    assert (tmp_path / "python" / "timeseries.csv").read_bytes() == (tmp_path / "native" / "timeseries.csv").read_bytes()
    rows = _csv(tmp_path / "python" / "timeseries.csv")
    # b (FMI 2.0, after a) doubles a's Float64 of the same instant (a Real to it); c, after a, takes a's
    # UInt8 (250 + steps) as its Float64 input
    assert rows["b.y_real"][-1] == repr(2.0 * (2.0 * 1.5 + 1.0))
    assert rows["c.y64"][2] == repr(2.0 * float(int(INT_STARTS["UInt8"]) + 2) + 0.2)


def test_a_mixed_fmi2_fmi3_system_round_trips_through_ssp(tmp_path, probes):
    from probe import build_probe as build_fmi2_probe

    fmi2 = str(build_fmi2_probe(tmp_path))
    fmu = str(probes["probe"])
    file = _scenario(tmp_path, {"a": {"fmu": fmu, "parameters": {"p_int64": 9007199254740993, "p_int16": 7,
                                                                 "p32": 0.25, "blob": "0a0b0c", "k[3]": 4.0}},
                                "b": {"fmu": fmi2}, "c": {"fmu": fmu}},
                     [["a.y64", "b.u"], ["a.m[2,1:3]", "c.ua[1:3]"], ["a.y_int64", "c.u_int64"],
                      ["a.y_uint8", "c.u64", {"convert": True}]])
    assert _run(file, tmp_path / "json")[0] == 0
    assert subprocess.run([sys.executable, "-m", "orchestrator", "export-ssp", str(file), str(tmp_path / "s.ssp")],
                          cwd=PROJECT, capture_output=True).returncode == 0
    code, err = _run(tmp_path / "s.ssp", tmp_path / "ssp")
    assert code == 0, err
    assert (tmp_path / "ssp" / "timeseries.csv").read_bytes() == (tmp_path / "json" / "timeseries.csv").read_bytes()
    assert _csv(tmp_path / "ssp" / "timeseries.csv")["a.y_int64"][0] == "9007199254740993"
