"""Package one FMU: a pythonfmu script, or a C model compiled here.

Run in a fresh interpreter (``python -m orchestrator.packaging SCRIPT FMU``): after an
FMU was loaded in a process, ``import pythonfmu`` there resolves to the FMU's copy
and a build from that process lacks binaries (FMI-NOTES).

pythonfmu 0.7 leaves out what ``fmpy validate`` asks for; this adds, from the FMU
class's own declarations (:class:`teleopmodels.fmi.FmuFace`):

* ``UnitDefinitions`` and the ``unit`` of every Real variable;
* ``ModelStructure/Outputs`` dependencies: none for an FMU without direct
  feedthrough, every input otherwise (the master algorithm orders on these);
* ``ModelStructure/InitialUnknowns``: every output (all are ``initial="calculated"``).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

from .files import replacing

MODELS_PACKAGE = "teleopmodels"


def complete_model_description(xml: bytes, units: dict[str, str], feedthrough: bool) -> bytes:
    """The modelDescription ``xml`` with units, output dependencies and initial unknowns."""
    root = ET.fromstring(xml)
    variables = root.find("ModelVariables").findall("ScalarVariable")
    if units:
        unit_defs = ET.Element("UnitDefinitions")
        for name in sorted(set(units.values())):
            ET.SubElement(unit_defs, "Unit", name=name)
        root.insert(list(root).index(root.find("CoSimulation")) + 1, unit_defs)
    inputs, outputs = [], []
    for index, var in enumerate(variables, start=1):
        name = var.get("name")
        if name in units and var.find("Real") is not None:
            var.find("Real").set("unit", units[name])
        if var.get("causality") == "input":
            inputs.append(str(index))
        elif var.get("causality") == "output":
            outputs.append(str(index))
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    deps = " ".join(inputs) if feedthrough else ""
    if outputs:
        out_node = ET.SubElement(structure, "Outputs")
        init_node = ET.SubElement(structure, "InitialUnknowns")
        for index in outputs:
            ET.SubElement(out_node, "Unknown", index=index, dependencies=deps)
            ET.SubElement(init_node, "Unknown", index=index)
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


def package(script: Path, fmu_path: Path) -> None:
    """Build ``script`` into ``fmu_path`` (written atomically) with the models package."""
    from pythonfmu.builder import FmuBuilder, get_model_class

    script = script.resolve()
    models_dir = script.parent / MODELS_PACKAGE
    sys.path.insert(0, str(script.parent))
    cls = get_model_class(script)
    instance = cls(instance_name="packaging")
    with tempfile.TemporaryDirectory(prefix="teleop_build_") as tmp:
        built = FmuBuilder.build_FMU(script, dest=Path(tmp) / f"{cls.__name__}.fmu",
                                     project_files=[models_dir], canGetAndSetFMUstate=True,
                                     canSerializeFMUstate=True)
        with replacing(fmu_path) as partial, zipfile.ZipFile(built) as src, \
                zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as dst:
            for item in sorted(src.infolist(), key=lambda i: i.filename):
                data = src.read(item.filename)
                if item.filename == "modelDescription.xml":
                    data = complete_model_description(data, instance.units, cls.FEEDTHROUGH)
                if "__pycache__" not in item.filename:
                    dst.writestr(item.filename, data)


class CompileError(RuntimeError):
    """The C compiler failed; the message holds its output."""


def package_c(source: Path, fmu_path: Path) -> None:
    """Compile the C model ``source`` (its modelDescription.xml beside it) into
    ``fmu_path`` (written atomically), with the FMI 2.0 headers shipped by fmpy. The
    FMU holds the binary for this platform and the source under ``sources/``."""
    import fmpy

    headers = Path(fmpy.__file__).parent / "c-code"
    xml = source.with_name("modelDescription.xml")
    identifier = ET.parse(xml).getroot().find("CoSimulation").get("modelIdentifier")
    compiler = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        raise CompileError("no C compiler found (install gcc, or set CC)")
    with tempfile.TemporaryDirectory(prefix="teleop_cbuild_") as tmp:
        binary = Path(tmp) / f"{identifier}{fmpy.sharedLibraryExtension}"
        cmd = [compiler, "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", f"-I{headers}",
               str(source), "-o", str(binary), "-lm"]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise CompileError(f"{' '.join(cmd)}\n{proc.stdout}{proc.stderr}")
        with replacing(fmu_path) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(xml, "modelDescription.xml")
            z.write(binary, f"binaries/{fmpy.platform}/{binary.name}")
            z.write(source, f"sources/{source.name}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: python -m orchestrator.packaging SCRIPT.py OUT.fmu")
    package(Path(sys.argv[1]), Path(sys.argv[2]))
