"""Build Fmi3Probe (``tests/fmus/fmi3_probe.c``), an FMI 3.0 co-simulation FMU standing
in for a model exported by another tool: a variable of every FMI 3.0 type as parameter,
input and output, arrays, a time event, self-termination, a fixed step, a clock."""
from __future__ import annotations

import shutil
from pathlib import Path

from orchestrator.packaging import package_c

SOURCE = Path(__file__).with_name("fmus") / "fmi3_probe.c"
#: The FMI 3.0 functions the probe does not support, shared with the project's C FMUs.
UNSUPPORTED = Path(__file__).parents[1] / "fmus" / "c" / "fmi3_unsupported.h"

_INTS = ("Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")
#: Each integer type's parameter start (the C defaults): 2^53 + 1 and 2^64 - 6 need 64 bits.
INT_STARTS = {"Int8": "-3", "UInt8": "250", "Int16": "-300", "UInt16": "65530", "Int32": "-70000",
              "UInt32": "4000000000", "Int64": "9007199254740993", "UInt64": "18446744073709551610"}

#: (type, name, value reference, causality, start, extra attributes, dimensions, dependencies)
VARIABLES = [
    ("Float64", "time", 0, "independent", None, 'variability="continuous"', "", None),
    ("Float64", "gain", 1, "parameter", "2", 'variability="fixed"', "", None),
    ("Float64", "u64", 2, "input", "0", 'unit="m" displayUnit="mm"', "", None),
    ("Float64", "y64", 3, "output", None, 'unit="m"', "", "2"),
    ("Float32", "p32", 4, "parameter", "0.5", 'variability="fixed"', "", None),
    ("Float32", "u32", 5, "input", "0", "", "", None),
    ("Float32", "y32", 6, "output", None, "", "", "5"),
]
for _k, _t in enumerate(_INTS):
    _s = _t.lower()
    VARIABLES += [(_t, f"p_{_s}", 7 + 3 * _k, "parameter", INT_STARTS[_t], 'variability="fixed"', "", None),
                  (_t, f"u_{_s}", 8 + 3 * _k, "input", "0", "", "", None),
                  (_t, f"y_{_s}", 9 + 3 * _k, "output", None, "", "", str(8 + 3 * _k))]
VARIABLES += [
    ("Boolean", "pb", 31, "parameter", "true", 'variability="fixed"', "", None),
    ("Boolean", "ub", 32, "input", "false", "", "", None),
    ("Boolean", "yb", 33, "output", None, "", "", "32"),
    ("Enumeration", "mode", 34, "parameter", "2", 'declaredType="Mode" variability="fixed"', "", None),
    ("Enumeration", "umode", 35, "input", "0", 'declaredType="Mode"', "", None),
    ("Enumeration", "ymode", 36, "output", None, 'declaredType="Mode"', "", "35"),
    ("String", "label", 37, "parameter", "probe", 'variability="fixed"', "", None),
    ("Binary", "blob", 38, "parameter", "0a0b", 'variability="fixed"', "", None),
    ("Int32", "label_len", 39, "output", None, "", "", ""),
    ("Int32", "blob_sum", 40, "output", None, "", "", ""),
    ("Float64", "k", 41, "parameter", "1 2 3", 'variability="fixed"', '<Dimension start="3"/>', None),
    ("Float64", "ua", 42, "input", "0 0 0", "", '<Dimension start="3"/>', None),
    ("Float64", "ya", 43, "output", None, "", '<Dimension start="3"/>', "42"),
    ("Float64", "m", 44, "output", None, "", '<Dimension start="2"/><Dimension start="3"/>', ""),
    ("UInt64", "n", 45, "structuralParameter", "4", 'variability="fixed"', "", None),
    ("Float64", "w", 46, "output", None, "", '<Dimension valueReference="45"/>', ""),
    ("Float64", "event_time", 47, "parameter", "-1", 'variability="fixed" unit="s"', "", None),
    ("Float64", "stop_time", 48, "parameter", "-1", 'variability="fixed" unit="s"', "", None),
    ("Int32", "events", 49, "output", None, "", "", ""),
    ("Float64", "h_out", 50, "output", None, 'unit="s"', "", ""),
    ("Boolean", "event_mode_used", 51, "output", None, "", "", ""),
]


def model_description(identifier: str, variable_step: bool = True, fixed_step: float | None = None,
                      event_mode: bool = True, clock: bool = False, once_per_process: bool = False,
                      needs_tool: bool = False, early_return: bool = False) -> str:
    """The modelDescription.xml of a probe with the given capability flags (``clock``:
    a Clock variable, which this master refuses)."""
    flags = (f'canHandleVariableCommunicationStepSize="{str(variable_step).lower()}" '
             f'hasEventMode="{str(event_mode).lower()}" '
             f'canBeInstantiatedOnlyOncePerProcess="{str(once_per_process).lower()}" '
             f'needsExecutionTool="{str(needs_tool).lower()}" '
             f'mightReturnEarlyFromDoStep="{str(early_return).lower()}"')
    if fixed_step is not None:
        flags += f' fixedInternalStepSize="{fixed_step!r}"'
    rows, outputs, unknowns = [], [], []
    for kind, name, vr, causality, start, extra, dims, deps in VARIABLES:
        attrs = f'name="{name}" valueReference="{vr}" causality="{causality}"'
        attrs += f" {extra}" if extra else ""
        if start is not None and kind not in ("String", "Binary"):
            attrs += f' start="{start}"'
        if kind in ("String", "Binary"):  # FMI 3.0 gives their start values as elements
            rows.append(f'    <{kind} {attrs}><Start value="{start}"/></{kind}>')
        else:
            rows.append(f"    <{kind} {attrs}>{dims}</{kind}>" if dims else f"    <{kind} {attrs}/>")
        if causality == "output":
            outputs.append(f'    <Output valueReference="{vr}" dependencies="{deps}"/>' if deps
                           else f'    <Output valueReference="{vr}" dependencies=""/>')
            unknowns.append(f'    <InitialUnknown valueReference="{vr}"/>')
    if clock:
        rows.append('    <Clock name="tick" valueReference="60" causality="input" intervalVariability="constant" '
                    'intervalDecimal="0.1"/>')
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="{identifier}" instantiationToken="{{c2a0e1b4-3f65-4bd1-9d3e-{identifier.encode().hex()[:12].ljust(12, '0')}}}"
  generationTool="tests/fmi3_probe.py" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="{identifier}" {flags}/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="mm" factor="0.001"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <EnumerationType name="Mode"><Item name="off" value="1"/><Item name="run" value="2"/><Item name="stop" value="3"/></EnumerationType>
  </TypeDefinitions>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
{chr(10).join(outputs)}
{chr(10).join(unknowns)}
  </ModelStructure>
</fmiModelDescription>
"""


def build_probe(folder: Path, identifier: str = "Fmi3Probe", **flags) -> Path:
    """Compile a probe with the capability ``flags`` of :func:`model_description` into
    ``folder/<identifier>.fmu``."""
    src = folder / f"src_{identifier}"
    src.mkdir(parents=True, exist_ok=True)
    shutil.copy(SOURCE, src / f"{identifier}.c")
    shutil.copy(UNSUPPORTED, src / UNSUPPORTED.name)
    (src / f"{identifier}.xml").write_text(model_description(identifier, **flags))
    out = folder / f"{identifier}.fmu"
    package_c(src / f"{identifier}.c", out)
    return out
