"""The FMI 2.0 type contract of the project's own FMUs: a getter or setter of the
wrong type is refused, naming the variable, however the fast paths cache."""
from __future__ import annotations

import tempfile

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from orchestrator import build

CALLS = {"Real": ("getReal", "setReal", 1.0), "Integer": ("getInteger", "setInteger", 1),
         "Boolean": ("getBoolean", "setBoolean", True)}


def _instance(fmu):
    md = read_model_description(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu), tempfile.mkdtemp()),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="typed")
    slave.instantiate(loggingOn=True)  # never freed: pythonfmu drops its object on fmi2Fatal
    slave.setupExperiment(startTime=0.0)
    return md, slave


#: The FMI types other than Real and String each FMU has (checked against the built FMUs below).
TYPED = {"TwoLinkArm": ["Enumeration", "Integer"], "DelayChannel": ["Enumeration", "Integer"],
         "NtsmController": ["Enumeration", "Integer"], "Ntsm1Controller": ["Enumeration", "Integer"],
         "Ntsm2Controller": ["Enumeration", "Integer"], "PdDampingController": [], "PdPlusDampingController": [],
         "WaveController": ["Enumeration"], "Operator": [], "HandOperator": ["Boolean", "Integer"],
         "Environment": ["Boolean"], "Recorder": [], "ThreeLinkArm": ["Integer"], "ThreeJointPdController": [],
         "TwoLinkArmC": ["Enumeration", "Integer"], "OperatorC": [], "EnvironmentC": ["Boolean"],
         "DelayChannelC": ["Enumeration", "Integer"], "NtsmControllerC": ["Enumeration", "Integer"],
         "WaveControllerC": ["Enumeration"], "HandOperatorC": ["Boolean", "Integer"], "PdPlusDampingControllerC": []}


def _wrong_calls():
    for model in build.MODELS:
        for kind in TYPED[model]:
            for call in ("get", "set"):
                yield model, kind, "Real", call  # a Real accessor on a typed variable
        for call in ("get", "set"):
            yield model, "Real", "Integer", call  # an Integer accessor on a Real


def test_the_list_of_typed_variables_is_each_fmus(fmus):
    for model in build.MODELS:
        md = read_model_description(str(fmus[model]))
        assert sorted({v.type for v in md.modelVariables} & {"Integer", "Boolean", "Enumeration"}) == TYPED[model]


@pytest.mark.parametrize("model, kind, accessor, call", list(_wrong_calls()),
                         ids=lambda x: str(x))
def test_an_accessor_of_the_wrong_type_is_refused(fmus, capfd, model, kind, accessor, call):
    md, slave = _instance(fmus[model])
    var = next(v for v in md.modelVariables if v.type == kind and (call == "get" or v.causality != "output"))
    getter, setter, value = CALLS[accessor]
    with pytest.raises(Exception) as err:
        if call == "get":
            getattr(slave, getter)([var.valueReference])
        else:
            getattr(slave, setter)([var.valueReference], [value])
    # fmi2Error from the C arm; pythonfmu reports every Python exception as fmi2Fatal
    assert getattr(err.value, "status", None) == (3 if build.is_c_model(model) else 4)
    assert f"{var.name} (value reference {var.valueReference}) is" in capfd.readouterr().out  # fmpy prints it


# -- a general FMI 2.0 master: the project's probe FMU (tests/fmus/types_probe.c) ------

import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402

import fmpy  # noqa: E402
import numpy as np  # noqa: E402
import pyarrow.parquet as pq  # noqa: E402
from scipy.io import loadmat  # noqa: E402

from conftest import PROJECT  # noqa: E402
from probe import build_probe  # noqa: E402

START_A = {"u": 1.5, "k_in": 3, "b_in": True, "e_in": 0, "choice": "stop", "tag": "A", "h": 5.0}


@pytest.fixture(scope="module")
def probes(tmp_path_factory):
    folder = tmp_path_factory.mktemp("probes")
    return {"types": build_probe(folder), "fixed": build_probe(folder, "FixedProbe", variable_step=False, step_size=0.1),
            "once": build_probe(folder, "OnceProbe", once_per_process=True),
            "tool": build_probe(folder, "ToolProbe", needs_tool=True)}


def _scenario(folder, instances, connections=(), **experiment):
    doc = {"instances": instances, "connections": list(connections),
           "experiment": {"stop": 1.0, "step": 0.1, **experiment}, "recording": {"formats": ["csv", "parquet", "mat"]}}
    file = folder / "s.json"
    file.write_text(json.dumps(doc))
    return file


def _run(file, out, *extra):
    proc = subprocess.run([sys.executable, "-m", "orchestrator", "run", str(file), "--out", str(out), "--quiet",
                           *extra], cwd=PROJECT, capture_output=True, text=True, timeout=120)
    return proc.returncode, " ".join(proc.stderr.split())


def _csv(path):
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    return {name: [row.split(",")[j] for row in lines[1:]] for j, name in enumerate(header)}


def test_every_type_is_set_connected_and_recorded_and_agrees_with_fmpy(tmp_path, probes):
    fmu = str(probes["types"])
    file = _scenario(tmp_path, {"a": {"fmu": fmu, "parameters": START_A},
                                "b": {"fmu": fmu, "parameters": {"invert": True, "gain": -0.5}},
                                "c": {"fmu": fmu}},
                     [["a.y_real", "b.u"], ["a.y_int", "b.k_in"], ["a.y_bool", "b.b_in"], ["a.y_enum", "b.e_in"],
                      ["a.count", "c.u", {"convert": True}]], tolerance=1e-6)
    code, err = _run(file, tmp_path / "out")
    assert code == 0, err
    rows = _csv(tmp_path / "out" / "timeseries.csv")
    assert rows["a.y_real"][-1] == "3.0" and rows["a.y_int"][-1] == "4" and rows["a.y_enum"][-1] == "3"
    assert rows["a.h"][0] == "5.0" and rows["a.h"][-1] == "4.0"  # the output's start value, then h(0) - t
    assert rows["b.y_real"][-1] == "-1.5" and rows["b.y_int"][-1] == "5" and rows["b.y_bool"][-1] == "0"
    assert rows["b.y_enum"][-1] == "3" and rows["c.y_real"] == [str(2.0 * k) for k in range(11)]
    assert set(rows["a.tolerance_used"]) == {"1e-06"}

    alone = fmpy.simulate_fmu(fmu, stop_time=1.0, output_interval=0.1, relative_tolerance=1e-6,
                              start_values={**START_A, "choice": 3})
    for name in alone.dtype.names[1:]:
        ours = np.array(rows[f"a.{name}"], dtype=float)
        if name == "step_seen":  # fmpy's steps carry its floating time's rounding, ours are whole ticks
            assert set(ours[1:]) == {0.1} and np.abs(alone[name][1:] - 0.1).max() < 1e-15
            continue
        np.testing.assert_array_equal(ours, alone[name].astype(float), err_msg=name)

    table = pq.read_table(tmp_path / "out" / "timeseries.parquet")
    types = {f.name: str(f.type) for f in table.schema}
    assert types["a.y_int"] == "int32" and types["a.y_enum"] == "int32" and types["a.y_bool"] == "bool"
    assert types["a.y_real"] == "double" and table.column("a.count").to_pylist() == list(range(11))
    signals = loadmat(str(tmp_path / "out" / "timeseries.mat"))["signals"][0, 0]
    assert signals["a_y_int"].dtype == np.int32 and signals["a_y_bool"].dtype == np.uint8  # logical: read as uint8


def test_types_and_conversions_survive_an_ssp_round_trip(tmp_path, probes):
    fmu = str(probes["types"])
    file = _scenario(tmp_path, {"a": {"fmu": fmu, "parameters": START_A}, "c": {"fmu": fmu}},
                     [["a.y_enum", "c.e_in"], ["a.count", "c.u", {"convert": True}]])
    assert _run(file, tmp_path / "json")[0] == 0
    assert subprocess.run([sys.executable, "-m", "orchestrator", "export-ssp", str(file), str(tmp_path / "s.ssp")],
                          cwd=PROJECT, capture_output=True).returncode == 0
    assert _run(tmp_path / "s.ssp", tmp_path / "ssp")[0] == 0
    assert (tmp_path / "ssp" / "timeseries.csv").read_bytes() == (tmp_path / "json" / "timeseries.csv").read_bytes()


def test_an_fmu_that_ends_its_simulation_ends_the_run_normally(tmp_path, probes):
    fmu = str(probes["types"])
    file = _scenario(tmp_path, {"a": {"fmu": fmu, "parameters": {"end_time": 0.55}}, "b": {"fmu": fmu}},
                     [["a.y_real", "b.u"]])
    code, err = _run(file, tmp_path / "out")
    assert code == 0 and "a ended its simulation (fmi2Terminated) at t = 0.55 s" in err, err
    run = json.loads((tmp_path / "out" / "run.json").read_text())
    assert run["status"] == "terminated" and run["terminated_by"] == {"instance": "a", "last_successful_time": 0.55}
    assert run["time_reached"] == 0.5 and run["steps"] == 5
    assert _csv(tmp_path / "out" / "timeseries.csv")["time"][-1] == "0.5"
    assert "a ended its simulation" in (tmp_path / "out" / "run.log").read_text()


def test_a_model_that_needs_a_tolerance_gets_the_experiments(tmp_path, probes):
    fmu = str(probes["types"])
    file = _scenario(tmp_path, {"a": {"fmu": fmu, "parameters": {"requires_tolerance": True}}})
    code, err = _run(file, tmp_path / "none")
    assert code == 1 and "a: fmi2ExitInitializationMode returned fmi2Error" in err
    log = (tmp_path / "none" / "run.log").read_text()
    assert "this model needs a tolerance" in log and "run failed: SlaveError" in log  # the FMU's and ours
    file = _scenario(tmp_path, {"a": {"fmu": fmu, "parameters": {"requires_tolerance": True}}}, tolerance=1e-8)
    assert _run(file, tmp_path / "given")[0] == 0
    assert set(_csv(tmp_path / "given" / "timeseries.csv")["a.tolerance_used"]) == {"1e-08"}


@pytest.mark.parametrize("change, message", [
    ({"instances": {"op": {"fmu": "Operator"}}}, "but op.next_event_time shortens steps to its events"),
    ({"experiment": {"stop": 1.05}}, "the last step to the stop time would be shorter"),
    ({"experiment": {"step": 0.05}}, "its own (DefaultExperiment stepSize) is 0.1 s"),
], ids=["events", "short last step", "not its step"])
def test_an_fmu_with_a_fixed_step_is_refused_a_step_that_varies(tmp_path, probes, change, message):
    file = _scenario(tmp_path, {"f": {"fmu": str(probes["fixed"]), "parameters": {"fixed_step": 0.1}},
                                **change.get("instances", {})}, **change.get("experiment", {}))
    code, err = _run(file, tmp_path / "out")
    assert code == 2 and "$.instances.f.fmu: FixedProbe.fmu cannot handle a variable communication step size" in err
    assert message in err and not (tmp_path / "out").exists()


def test_an_fmu_with_a_fixed_step_runs_on_its_grid(tmp_path, probes):
    file = _scenario(tmp_path, {"f": {"fmu": str(probes["fixed"]), "parameters": {"fixed_step": 0.1}},
                                "op": {"fmu": "Operator"}}, variable_step=False)
    code, err = _run(file, tmp_path / "out")
    assert code == 0, err
    assert set(_csv(tmp_path / "out" / "timeseries.csv")["f.step_seen"][1:]) == {"0.1"}


@pytest.mark.parametrize("instances, message", [
    ({"a": "once", "b": "once"}, "can be instantiated only once per process (canBeInstantiatedOnlyOncePerProcess)"),
    ({"a": "tool"}, "needs its execution tool (needsExecutionTool), which this master cannot start"),
])
def test_capabilities_this_master_cannot_meet_are_refused(tmp_path, probes, instances, message):
    file = _scenario(tmp_path, {n: {"fmu": str(probes[p])} for n, p in instances.items()})
    code, err = _run(file, tmp_path / "out")
    assert code == 2 and message in err, err


@pytest.mark.parametrize("connection, message", [
    (["a.y_real", "b.k_in"], "a different type, and only an output of Integer, Enumeration, Boolean, Float32"),
    (["a.y_int", "b.u"], 'a different type: add {"convert": true} to pass its value as a Real'),
    (["a.y_int", "b.k_in", {"convert": True}], "convert is only for"),
    (["a.label", "b.u"], "String values are not connected"),
    (["a.y_enum", "b.k_in"], "a different type"),
])
def test_connections_between_types_follow_the_rules(tmp_path, probes, connection, message):
    fmu = str(probes["types"])
    file = _scenario(tmp_path, {"a": {"fmu": fmu}, "b": {"fmu": fmu}}, [connection])
    code, err = _run(file, tmp_path / "out")
    assert code == 2 and "$.connections[0]" in err and message in err, err


@pytest.mark.parametrize("parameters, message", [
    ({"y_real": 1.0}, "is an output with initial=\"calculated\": FMI 2.0 lets a master set only"),
    ({"choice": "fast"}, "$.instances.a.parameters['choice']: 'choice' of TypesProbe has no item 'fast' "
                         "(items: 0 unset, 1 idle, 2 run, 3 stop)"),
    ({"choice": 4}, "$.instances.a.parameters['choice']: 'choice' of TypesProbe is an Enumeration: give an item's "
                    "name or value (items: 0 unset, 1 idle, 2 run, 3 stop), got 4"),
    ({"choice": 2.5}, "is an Enumeration: give an item's name or value (items: 0 unset, 1 idle, 2 run, 3 stop), "
                      "got 2.5"),
    ({"tag": 3}, "is String, got 3"),
], ids=["calculated output", "no such item", "no such value", "enumeration", "string"])
def test_start_values_follow_fmi_2(tmp_path, probes, parameters, message):
    file = _scenario(tmp_path, {"a": {"fmu": str(probes["types"]), "parameters": parameters}})
    code, err = _run(file, tmp_path / "out")
    assert code == 2 and message in err, err


def test_a_connected_input_takes_no_start_value_and_strings_are_not_recorded(tmp_path, probes):
    fmu = str(probes["types"])
    file = _scenario(tmp_path, {"a": {"fmu": fmu}, "b": {"fmu": fmu, "parameters": {"u": 1.0}}}, [["a.y_real", "b.u"]])
    code, err = _run(file, tmp_path / "out")
    assert code == 2 and "input 'u' is connected to 'a.y_real', which sets it" in err, err
    doc = json.loads(file.read_text())
    doc["instances"]["b"]["parameters"] = {}
    doc["recording"] = {"variables": ["a.label"]}
    file.write_text(json.dumps(doc))
    code, err = _run(file, tmp_path / "out")
    assert code == 2 and "'a.label' matches only String or Binary outputs (a.label), which are not recorded" in err, err


def test_names_with_commas_and_quotes_read_back_whole_in_every_format(tmp_path):
    odd = ('y,"real"', 'der(y, "x")')
    fmu = build_probe(tmp_path, "OddNamesProbe", aliases=odd, naming="flat")  # structured names hold no comma
    file = _scenario(tmp_path, {"a": {"fmu": str(fmu), "parameters": {"u": 1.5}}})
    code, err = _run(file, tmp_path / "out")
    assert code == 0, err
    import csv
    with open(tmp_path / "out" / "timeseries.csv", newline="") as f:
        rows = list(csv.reader(f))
    header = rows[0]
    assert {f"a.{n}" for n in odd} <= set(header) and len(header) == len(set(header))
    for name in odd:  # an alias of y_real: the same column, under the name read back whole
        assert [r[header.index(f"a.{name}")] for r in rows[1:]] == [r[header.index("a.y_real")] for r in rows[1:]]
    table = pq.read_table(tmp_path / "out" / "timeseries.parquet")
    assert {f"a.{n}" for n in odd} <= set(table.column_names)
    assert loadmat(str(tmp_path / "out" / "timeseries.mat"))["signals"].dtype.names  # the MAT file reads back
