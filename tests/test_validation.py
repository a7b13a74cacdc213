"""Every FMU the project builds passes fmpy's validation, and its interface is the contract."""
from __future__ import annotations

import subprocess
import sys

import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

from orchestrator import build

CONTRACT = {
    "TwoLinkArm": {"inputs": {"tau[1]": "N.m", "tau[2]": "N.m", "F[1]": "N", "F[2]": "N"},
                   "outputs": {"q[1]": "rad", "q[2]": "rad", "dq[1]": "rad/s", "dq[2]": "rad/s",
                               "ddq[1]": "rad/s2", "ddq[2]": "rad/s2"}},
    "DelayChannel": {"inputs": {f"u[{i}]": None for i in range(1, 7)},
                     "outputs": {**{f"y[{i}]": None for i in range(1, 7)}, "delay": "s", "delay_rate": None,
                                 "delay_accel": "1/s", "next_event_time": "s",
                                 **{f"packets_{n}": None for n in ("sent", "delivered", "lost", "stale")}}},
    "NtsmController": {"inputs": {**{f"{n}[{j}]": u for n, u in (("q", "rad"), ("dq", "rad/s"), ("qr", "rad"),
                                                                  ("dqr", "rad/s"), ("ddqr", "rad/s2")) for j in (1, 2)},
                                  "delay": "s", "delay_rate": None, "delay_accel": "1/s"},
                       "outputs": {**{f"{n}[{j}]": u for n, u in (("tau", "N.m"), ("e", "rad"), ("s", "rad/s"))
                                      for j in (1, 2)}, "W_norm": None, "omega_hat": "N.m", "next_event_time": "s"}},
    "Operator": {"inputs": {}, "outputs": {"F[1]": "N", "F[2]": "N", "next_event_time": "s"}},
    "Environment": {"inputs": {"q[1]": "rad", "q[2]": "rad", "dq[1]": "rad/s", "dq[2]": "rad/s"},
                    "outputs": {"F[1]": "N", "F[2]": "N"}},
    "Recorder": {"inputs": {f"x[{i}]": None for i in range(1, 17)}, "outputs": {}},
}
# The comparison controllers swap in for NtsmController: the same names and units,
# except NTSM2's sliding variable, which is a position (rad).
_CTRL = CONTRACT["NtsmController"]
for _m in ("Ntsm1Controller", "Ntsm2Controller", "PdDampingController", "PdPlusDampingController"):
    CONTRACT[_m] = {"inputs": _CTRL["inputs"], "outputs": dict(_CTRL["outputs"])}
CONTRACT["Ntsm2Controller"]["outputs"].update({"s[1]": "rad", "s[2]": "rad"})
# the wave-variable controller: the controllers' interface and its wave ports
CONTRACT["WaveController"] = {"inputs": {**_CTRL["inputs"], "w_in[1]": None, "w_in[2]": None, "E_in": "J"},
                              "outputs": {**_CTRL["outputs"], "w_out[1]": None, "w_out[2]": None,
                                          **{f"E_{n}": "J" for n in ("sent", "port", "obs", "pc")}}}
# the hand: the operator's force on the master tip, from the master's joint state
CONTRACT["HandOperator"] = {"inputs": {**CONTRACT["Environment"]["inputs"], "drag": None, "x_drag[1]": "m",
                                       "x_drag[2]": "m"},
                            "outputs": {**{f"{n}[{j}]": u for n, u in (("F", "N"), ("x_hand", "m"), ("x_ref", "m"))
                                           for j in (1, 2)}}}
# the three-link arm and its joint-space PD law (three_dof.json)
CONTRACT["ThreeLinkArm"] = {"inputs": {**{f"tau[{j}]": "N.m" for j in (1, 2, 3)}, "F[1]": "N", "F[2]": "N"},
                            "outputs": {**{f"{n}[{j}]": u for n, u in (("q", "rad"), ("dq", "rad/s")) for j in (1, 2, 3)},
                                        "x[1]": "m", "x[2]": "m"}}
CONTRACT["ThreeJointPdController"] = {
    "inputs": {f"{n}[{j}]": u for n, u in (("q", "rad"), ("dq", "rad/s"), ("qr", "rad"), ("dqr", "rad/s"))
               for j in (1, 2, 3)},
    "outputs": {f"{n}[{j}]": u for n, u in (("tau", "N.m"), ("e", "rad")) for j in (1, 2, 3)}}
for _model, _twin in build.C_TWINS.items():  # each C twin swaps in for its pythonfmu FMU
    CONTRACT[_twin] = CONTRACT[_model]
#: The constant outputs of the laws without adaptive estimates (always 0).
NO_SUCH_STATE = {m: {"W_norm", "omega_hat"}
                 for m in ("PdDampingController", "PdPlusDampingController", "PdPlusDampingControllerC",
                           "WaveController", "WaveControllerC")}

#: Every option of each FMU, an Enumeration: parameter -> (its type, its items in value
#: order 0, 1, ...), as docs/fmus.md lists them and scenarios write them.
_ARM = {"uncertainty": ("Uncertainty", ["none", "additive", "literal"]),
        "ddq_mode": ("ArmAcceleration", ["end_of_step", "step_average"])}
_CHANNEL = {"mode": ("ChannelMode", ["continuous", "packet"]),
            "delay_kind": ("DelayKind", ["constant", "sum_of_sines", "trace"]),
            "jitter_kind": ("JitterKind", ["none", "uniform", "normal", "gamma", "pareto"]),
            "loss_kind": ("LossKind", ["none", "bernoulli", "gilbert_elliott"])}
_SLIDING = {"ddqr_source": ("ReceivedAcceleration", ["input", "low_pass", "from_velocity", "zero"])}
OPTIONS = {"TwoLinkArm": _ARM, "TwoLinkArmC": _ARM, "DelayChannel": _CHANNEL, "DelayChannelC": _CHANNEL,
           "NtsmController": _SLIDING, "NtsmControllerC": _SLIDING, "Ntsm1Controller": _SLIDING,
           "Ntsm2Controller": _SLIDING,
           **{m: {"side": ("WaveSide", ["master", "slave"]),
                  "treatment": ("WaveTreatment", ["none", "delay_gain", "tdpa"])}
              for m in ("WaveController", "WaveControllerC")}}
#: The Integer parameters left: counts and seeds, no option among them.
INTEGERS = {"TwoLinkArm": {"substeps"}, "TwoLinkArmC": {"substeps"}, "ThreeLinkArm": {"substeps"}, "DelayChannel": {"seed"},
            "DelayChannelC": {"seed"}, "HandOperator": {"substeps", "moves"}, "HandOperatorC": {"substeps", "moves"},
            **{m: {"rbf_nodes"} for m in ("NtsmController", "NtsmControllerC", "Ntsm1Controller", "Ntsm2Controller")}}

FEEDTHROUGH = {m: m.removesuffix("C").endswith("Controller") or m.startswith(("Environment", "HandOperator"))
               for m in CONTRACT if m != "Recorder"}


@pytest.mark.parametrize("model", sorted(build.MODELS))
def test_fmpy_validate_finds_no_problem(fmus, model):
    assert validate_fmu(str(fmus[model])) == []


@pytest.mark.interop
@pytest.mark.parametrize("model", sorted(build.MODELS))
def test_fmutool_check_finds_no_problem(fmus, model):
    # fmu-manipulation-toolbox's checker, a second validator next to fmpy's
    code = "import sys; from fmu_manipulation_toolbox.cli.fmutool import fmutool; sys.exit(fmutool())"
    proc = subprocess.run([sys.executable, "-c", code, "-input", str(fmus[model]), "-check"],
                          capture_output=True, text=True)
    report = proc.stdout + proc.stderr
    assert proc.returncode == 0, report
    assert "This FMU seems to be compliant with FMI-2.0." in report
    assert "No semantic error against the FMI-2 standard." in report
    assert not [line for line in report.splitlines() if line.split("|")[0].strip() in ("WARNING", "ERROR", "CRITICAL")]


@pytest.mark.parametrize("model", sorted(build.MODELS))
def test_interface_names_units_causality_and_feedthrough(fmus, model):
    md = read_model_description(str(fmus[model]))
    got = {c: {v.name: v.unit for v in md.modelVariables if v.causality == c} for c in ("input", "output")}
    assert got["input"] == CONTRACT[model]["inputs"]
    assert got["output"] == CONTRACT[model]["outputs"]
    constant = {v.name for v in md.modelVariables if v.causality == "output" and v.variability == "constant"}
    assert constant == NO_SUCH_STATE.get(model, set())  # declared, so that the metrics say "missing"
    deps = {len(u.dependencies) > 0 for u in md.outputs if u.variable.variability != "constant"}
    assert deps == ({FEEDTHROUGH[model]} if md.outputs else set())
    assert all(not u.dependencies for u in md.outputs if u.variable.variability == "constant")


@pytest.mark.parametrize("model", sorted(build.MODELS))
def test_every_option_is_an_enumeration_of_named_items(fmus, model):
    md = read_model_description(str(fmus[model]))
    options = {}
    for v in md.modelVariables:
        if v.type == "Enumeration":
            items = v.declaredType.items
            assert [int(i.value) for i in items] == list(range(len(items))) and all(i.description for i in items)
            assert int(v.start) in range(len(items)) and v.causality == "parameter" and v.variability == "fixed"
            options[v.name] = (v.declaredType.name, [i.name for i in items])
    assert options == OPTIONS.get(model, {})
    assert {v.name for v in md.modelVariables if v.type == "Integer"} == INTEGERS.get(model, set())


_TWO_INSTANCES = """
import sys, tempfile
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
md = read_model_description(sys.argv[1])
unzipped = extract(sys.argv[1], tempfile.mkdtemp())
alive = []
for name in ("first", "second"):
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=name)
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    alive.append(fmu)
for fmu in alive:  # the whole life cycle: an instance left to the interpreter's exit is not one
    fmu.terminate()
    fmu.freeInstance()
print("both freed", flush=True)
# pythonfmu 0.7.0 can corrupt its heap at the interpreter's exit after the instances are
# gone, in some memory layouts (FMI-NOTES: "corrupted double-linked list"); that is not
# what this test is about, and a process boundary contains it: leave without finalizing
import os
os._exit(0)
"""


@pytest.mark.parametrize("model", sorted(build.MODELS))
def test_two_instances_live_in_one_process(fmus, model, tmp_path):
    # In a subprocess: pythonfmu 0.7.0 crashed the host on the second instance of a
    # model class that inherits its __init__ (every scenario has two controllers). In a
    # folder of its own: a Recorder writes its file into the working folder.
    proc = subprocess.run([sys.executable, "-c", _TWO_INSTANCES, str(fmus[model])], capture_output=True, text=True,
                          cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout == "both freed\n", proc.stderr[-2000:]
