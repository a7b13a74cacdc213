"""The FMI 3.0 face of the project's C models: one model source, two FMI faces.

A C model (``fmus/c/name.c``) is written against FMI 2.0. Its FMI 3.0 FMU compiles the
same source with its FMI 2.0 functions renamed (``FMI2_FUNCTION_PREFIX``) under the
FMI 3.0 functions of ``fmus/c/fmi3_face.h``, which call them; its model description is
the FMI 2.0 one's, rewritten (:func:`fmi3_description`): the same names, value
references, units, starts, causalities and variabilities, Real as Float64, Integer as
Int32, the type definitions and the model structure in FMI 3.0's form. So every number
the FMI 3.0 twin computes is the FMI 2.0 twin's (``tests/test_fmi3_twins.py``).
"""
from __future__ import annotations

import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Mapping

from .packaging import description_of, package_c

#: FMI 2.0 type element -> FMI 3.0 variable element.
_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "Enumeration": "Enumeration",
          "String": "String"}
#: The CoSimulation attributes FMI 3.0 keeps, with its spelling where it changed.
_FLAGS = {**{k: k for k in ("modelIdentifier", "needsExecutionTool", "canHandleVariableCommunicationStepSize",
                            "canBeInstantiatedOnlyOncePerProcess")},
          "canGetAndSetFMUstate": "canGetAndSetFMUState", "canSerializeFMUstate": "canSerializeFMUState"}


def fmi3_description(fmi2_xml: str) -> str:
    """The FMI 3.0 model description of a project C model from its FMI 2.0 one."""
    old = ET.fromstring(fmi2_xml)
    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "3.0", "modelName": old.get("modelName"), "instantiationToken": old.get("guid"),
        **{k: old.get(k) for k in ("description", "author", "generationTool", "variableNamingConvention")
           if old.get(k) is not None}})
    cs = old.find("CoSimulation")
    ET.SubElement(root, "CoSimulation", {new: cs.get(k) for k, new in _FLAGS.items() if cs.get(k) is not None})
    units = old.find("UnitDefinitions")
    if units is not None:
        root.append(units)
    types = old.find("TypeDefinitions")
    if types is not None:
        defs = ET.SubElement(root, "TypeDefinitions")
        for simple in types:
            inner = simple[0]
            kind = "EnumerationType" if inner.tag == "Enumeration" else f"{_TYPES[inner.tag]}Type"
            element = ET.SubElement(defs, kind, {"name": simple.get("name"), **(
                {"description": simple.get("description")} if simple.get("description") else {}), **inner.attrib})
            for item in inner:
                element.append(item)
    experiment = old.find("DefaultExperiment")
    if experiment is not None:
        root.append(experiment)
    variables = ET.SubElement(root, "ModelVariables")
    by_index, seen = {}, set()
    for index, sv in enumerate(old.find("ModelVariables"), start=1):
        inner = sv[0]
        vr = sv.get("valueReference")
        if vr in seen:
            raise ValueError(f"{old.get('modelName')}: value reference {vr} is used twice; FMI 3.0 needs them unique")
        seen.add(vr)
        by_index[str(index)] = vr
        attrs = {k: sv.get(k) for k in ("name", "valueReference", "description", "causality", "variability",
                                         "initial") if sv.get(k) is not None}
        start = inner.get("start")
        attrs.update({k: v for k, v in inner.attrib.items() if k != "start"})
        element = ET.SubElement(variables, _TYPES[inner.tag], attrs)
        if start is not None:
            if inner.tag == "String":  # FMI 3.0 gives a String's start as an element
                ET.SubElement(element, "Start", {"value": start})
            else:
                element.set("start", start)
    # FMI 3.0 declares the independent variable; the model keeps no value under it
    ET.SubElement(variables, "Float64", {"name": "time", "valueReference": str(max(int(v) for v in seen) + 1),
                                         "causality": "independent", "variability": "continuous",
                                         "description": "simulation time (not readable)"})
    structure = ET.SubElement(root, "ModelStructure")
    old_structure = old.find("ModelStructure")
    for group, tag in (("Outputs", "Output"), ("InitialUnknowns", "InitialUnknown")):
        for unknown in old_structure.find(group) if old_structure.find(group) is not None else ():
            attrs = {"valueReference": by_index[unknown.get("index")]}
            deps = unknown.get("dependencies")
            if deps is not None:
                attrs["dependencies"] = " ".join(by_index[d] for d in deps.split())
            ET.SubElement(structure, tag, attrs)
    ET.indent(root)
    return '<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="unicode") + "\n"


def package_c_fmi3(source: Path, fmu_path: Path, resources: Mapping[str, Path] | None = None) -> None:
    """Compile the C model ``source`` (``fmus/c/name.c``, its FMI 2.0 description beside
    it) into the FMI 3.0 FMU ``fmu_path`` (see the module doc; the face's headers are
    beside ``source``), with the ``resources`` folders (:func:`.packaging.package_c`)."""
    with tempfile.TemporaryDirectory(prefix="teleop_face3_") as tmp:
        folder = Path(tmp)
        wrapper = folder / f"{source.stem}_fmi3.c"
        wrapper.write_text(f'/* {source.name} behind its FMI 3.0 face (orchestrator/face3.py) */\n'
                           '#define FMI2_FUNCTION_PREFIX teleop2_\n'
                           f'#include "{source.name}"\n#include "fmi3_face.h"\n')
        description_of(wrapper).write_text(fmi3_description(description_of(source).read_text()))
        for part in [source, *source.parent.glob("*.h")]:
            (folder / part.name).write_bytes(part.read_bytes())
        package_c(wrapper, fmu_path, resources)


if __name__ == "__main__":
    import sys

    if len(sys.argv) != 3:
        sys.exit("usage: python -m orchestrator.face3 fmus/c/MODEL.c OUT.fmu")
    package_c_fmi3(Path(sys.argv[1]), Path(sys.argv[2]))
