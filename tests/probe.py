"""Build TypesProbe (``tests/fmus/types_probe.c``), a C FMU standing in for a model
exported by another tool: a variable of every FMI 2.0 type as parameter, input and
output, a start value on an output, self-termination, a tolerance, a fixed step."""
from __future__ import annotations

import shutil
from pathlib import Path
from xml.sax.saxutils import quoteattr

from orchestrator.packaging import package_c

SOURCE = Path(__file__).with_name("fmus") / "types_probe.c"
#: The header of the FMI functions the test FMUs do not support, beside each source.
UNSUPPORTED = "fmi2_unsupported.h"

#: (name, type, value reference, causality, variability, initial, start) per variable.
VARIABLES = [
    ("gain", "Real", 0, "parameter", "fixed", "exact", "2.0"),
    ("u", "Real", 1, "input", "continuous", None, "0.0"),
    ("y_real", "Real", 2, "output", "continuous", None, None),
    ("h", "Real", 3, "output", "continuous", "exact", "10.0"),
    ("end_time", "Real", 4, "parameter", "fixed", "exact", "-1.0"),
    ("tolerance_used", "Real", 5, "output", "discrete", None, None),
    ("step_seen", "Real", 6, "output", "discrete", None, None),
    ("fixed_step", "Real", 7, "parameter", "fixed", "exact", "0.0"),
    ("fault_time", "Real", 8, "parameter", "fixed", "exact", "0.0"),
    ("fault", "Integer", 7, "parameter", "fixed", "exact", "0"),
    ("offset", "Integer", 0, "parameter", "fixed", "exact", "1"),
    ("k_in", "Integer", 1, "input", "discrete", None, "0"),
    ("y_int", "Integer", 2, "output", "discrete", None, None),
    ("count", "Integer", 3, "output", "discrete", None, None),
    ("choice", "Enumeration", 4, "parameter", "fixed", "exact", "2"),
    ("e_in", "Enumeration", 5, "input", "discrete", None, "0"),
    ("y_enum", "Enumeration", 6, "output", "discrete", None, None),
    ("invert", "Boolean", 0, "parameter", "fixed", "exact", "false"),
    ("b_in", "Boolean", 1, "input", "discrete", None, "false"),
    ("y_bool", "Boolean", 2, "output", "discrete", None, None),
    ("even", "Boolean", 3, "output", "discrete", None, None),
    ("requires_tolerance", "Boolean", 4, "parameter", "fixed", "exact", "false"),
    ("tag", "String", 0, "parameter", "fixed", "exact", "probe"),
    ("label", "String", 1, "output", "discrete", None, None),
]


def model_description(identifier: str, variable_step: bool = True, step_size: float | None = None,
                      once_per_process: bool = False, needs_tool: bool = False, aliases: tuple[str, ...] = (),
                      naming: str = "structured") -> str:
    """The modelDescription.xml of a probe with the given capability flags; ``aliases``
    are further names of the output ``y_real`` (any characters the ``naming``
    convention allows: with ``flat``, any)."""
    rows, outputs, inputs, calculated = [], [], [], []
    extra = [(name, "Real", 2, "output", "continuous", None, None) for name in aliases]
    for index, (name, kind, vr, causality, variability, initial, start) in enumerate(VARIABLES + extra, start=1):
        attrs = f'name={quoteattr(name)} valueReference="{vr}" causality="{causality}" variability="{variability}"'
        if initial:
            attrs += f' initial="{initial}"'
        type_attrs = f' start="{start}"' if start is not None else ""
        if kind == "Enumeration":
            type_attrs = ' declaredType="Mode"' + type_attrs
        rows.append(f"    <ScalarVariable {attrs}><{kind}{type_attrs}/></ScalarVariable>")
        (outputs if causality == "output" else inputs if causality == "input" else []).append(index)
        if causality == "output" and initial != "exact":  # an exact start is no initial unknown
            calculated.append(index)
    deps = " ".join(str(i) for i in inputs)
    unknowns = "\n".join(f'    <Unknown index="{i}" dependencies="{deps}"/>' for i in outputs)
    initial = "\n".join(f'    <Unknown index="{i}"/>' for i in calculated)
    step = f' stepSize="{step_size}"' if step_size else ""
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{identifier}" guid="{{7b2d3a6e-{identifier[:4].lower():0<4}-4d1e-9c3a-000000000001}}"
  generationTool="teleop-cosim tests" variableNamingConvention="{naming}" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{identifier}" needsExecutionTool="{str(needs_tool).lower()}"
    canHandleVariableCommunicationStepSize="{str(variable_step).lower()}"
    canBeInstantiatedOnlyOncePerProcess="{str(once_per_process).lower()}" canNotUseMemoryManagementFunctions="true"/>
  <TypeDefinitions>
    <SimpleType name="Mode"><Enumeration>
      <Item name="unset" value="0"/><Item name="idle" value="1"/><Item name="run" value="2"/><Item name="stop" value="3"/>
    </Enumeration></SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="1.0"{step}/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
{model_structure(unknowns, initial)}
</fmiModelDescription>
"""


def model_structure(outputs: str, initial: str) -> str:
    """The ModelStructure element of the ``<Unknown>`` lines of the outputs and the initial unknowns."""
    return f"""  <ModelStructure>
    <Outputs>
{outputs}
    </Outputs>
    <InitialUnknowns>
{initial}
    </InitialUnknowns>
  </ModelStructure>"""


def build_probe(folder: Path, identifier: str = "TypesProbe", **flags) -> Path:
    """Compile a probe FMU with the capability ``flags`` of :func:`model_description`
    into ``folder/<identifier>.fmu``."""
    src = folder / f"src_{identifier}"
    src.mkdir(parents=True, exist_ok=True)
    shutil.copy(SOURCE, src / f"{identifier}.c")
    shutil.copy(SOURCE.with_name(UNSUPPORTED), src / UNSUPPORTED)
    (src / f"{identifier}.xml").write_text(model_description(identifier, **flags))
    out = folder / f"{identifier}.fmu"
    package_c(src / f"{identifier}.c", out)
    return out
