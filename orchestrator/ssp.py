"""A system as an SSP 1.0 package (System Structure and Parameterization), both ways.

:func:`export` writes a loaded system as ``SystemStructure.ssd`` with the FMUs under
``resources/``, as an ``.ssp`` archive or a folder: one ``ssd:Component`` per
instance with a connector for every input and output and its parameter values
inline (``ssv:ParameterSet``), one ``ssd:Connection`` per scalar connection, and
``ssd:DefaultExperiment`` with the start and stop time. What SSP 1.0 has no element
for (nominal and minimum step, coupling, recording, analysis) goes into an
annotation of type :data:`ANNOTATION`, as the JSON of the scenario's sections, so
that a package this module wrote reloads to the same system; other tools ignore it.

:func:`load` reads such a package, or any SSD whose components are FMUs, into a
:class:`~orchestrator.scenario.System`; without the annotation the experiment comes
from ``DefaultExperiment`` and the step must be given (``--step``).

Parameter bindings are read as SSP 1.0 defines them, on components and on the system:
inline (``ssd:ParameterValues``) or from a parameter file (``source``, an ``.ssv``
relative to the SSD), names given a ``prefix``, renamed by a parameter mapping (inline
or an ``.ssm`` file: ``ssm:MappingEntry``, with an optional
``ssc:LinearTransformation`` of a Real); later bindings of one element take priority
over earlier ones, and the system's over its components'. A name that matches no
variable of the component is ignored, as SSP says, with a warning on stderr. What this
reader cannot honour (another MIME type, a source inside the component or on a
server, another transformation, a nested system) is refused, naming the element:
a binding is never dropped in silence.
"""
from __future__ import annotations

import atexit
import io
import json
import logging
import math
import shutil
import tempfile
import zipfile
from importlib import resources
from pathlib import Path
from typing import Callable
from xml.etree import ElementTree as ET

from teleopmodels.timebase import to_seconds

from . import archives
from .files import write_atomically
from .scenario import ScenarioError, System, from_document, parse_json
from .variables import INTEGER_RANGES

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SSM = "http://ssp-standard.org/SSP1/SystemStructureParameterMapping"
#: Type of the annotation that carries what SSP 1.0 cannot say.
ANNOTATION = "org.teleop-cosim.scenario"
#: The scenario entries the annotation carries (what SSP 1.0 cannot say).
CARRIED = frozenset({"description", "experiment", "recording", "analysis", "live", "shared"})
_TC = "urn:teleop-cosim:scenario"
SSD_NAME = "SystemStructure.ssd"
#: Name of every component's inline parameter set: hosts that apply only a named set
#: (ecos: ``--parameterSet``) select this one.
PARAMETER_SET = "scenario"

for prefix, uri in (("ssd", SSD), ("ssc", SSC), ("ssv", SSV), ("ssm", SSM), ("tc", _TC)):
    ET.register_namespace(prefix, uri)


def _q(ns: str, tag: str) -> str:
    return f"{{{ns}}}{tag}"


def ssp_kind(kind: str) -> str:
    """The SSP 1.0 type (``ssc:`` connector, ``ssv:`` parameter) of the master's type
    ``kind``: FMI 3.0's Float32 is a Real, its integers Integers, its Binary written as
    a String of hexadecimal digits (SSP 1.0 has no more)."""
    if kind == "Float32":
        return "Real"
    if kind in INTEGER_RANGES:
        return "Integer"
    return "String" if kind == "Binary" else kind


def value_text(kind: str, value) -> str:
    """A parameter value as SSP and fmucontainer write it: ``true``/``false``, the
    shortest round-trip form of a Real, the integer or string itself."""
    if kind == "Boolean":
        return "true" if value else "false"
    return repr(float(value)) if kind == "Real" else str(value)


def system_structure(system: System, packed: dict[Path, str] | None = None) -> bytes:
    """The ``SystemStructure.ssd`` of ``system``, FMUs referenced as ``resources/<file>``
    (``packed``: the file name of each FMU, :func:`.archives.packed_names`)."""
    packed = packed or archives.packed_names(inst.fmu for inst in system.instances.values())
    name = system.file.stem
    root = ET.Element(_q(SSD, "SystemStructureDescription"), version="1.0", name=name)
    sys_el = ET.SubElement(root, _q(SSD, "System"), name=name)
    elements = ET.SubElement(sys_el, _q(SSD, "Elements"))
    for inst in system.instances.values():
        comp = ET.SubElement(elements, _q(SSD, "Component"), name=inst.name,
                             type="application/x-fmu-sharedlibrary", source=f"resources/{packed[inst.fmu]}")
        connectors = ET.SubElement(comp, _q(SSD, "Connectors"))
        for var in inst.variables.values():  # FMI 3.0 arrays by element, as connections name them
            if var.causality in ("input", "output"):
                conn = ET.SubElement(connectors, _q(SSD, "Connector"), name=var.name, kind=var.causality)
                kind = ET.SubElement(conn, _q(SSC, ssp_kind(var.type)))  # units stay in the FMU: SSP would need ssd:Units
                if var.type == "Enumeration":
                    kind.set("name", var.declaredType.name if var.declaredType else var.name)
        if inst.parameters:
            binding = ET.SubElement(ET.SubElement(comp, _q(SSD, "ParameterBindings")), _q(SSD, "ParameterBinding"))
            values = ET.SubElement(binding, _q(SSD, "ParameterValues"))
            pset = ET.SubElement(values, _q(SSV, "ParameterSet"), version="1.0", name=PARAMETER_SET)
            params = ET.SubElement(pset, _q(SSV, "Parameters"))
            for pname, (kind, _, value) in inst.parameters.items():
                p = ET.SubElement(params, _q(SSV, "Parameter"), name=pname)
                kind = ssp_kind(kind)
                if kind == "Enumeration":  # by value: libcosim and ecos read no ssv:Enumeration (docs/interop.md)
                    kind = "Integer"
                ET.SubElement(p, _q(SSV, kind), value=value_text(kind, value))
    connections = ET.SubElement(sys_el, _q(SSD, "Connections"))
    for c in system.connections:
        link = ET.SubElement(connections, _q(SSD, "Connection"), startElement=c.source, startConnector=c.output,
                             endElement=c.destination, endConnector=c.input)
        if c.convert:  # SSP 1.0 has no word for it: the annotation carries it
            note = ET.SubElement(ET.SubElement(link, _q(SSD, "Annotations")), _q(SSC, "Annotation"), type=ANNOTATION)
            ET.SubElement(note, _q(_TC, "Connection")).text = json.dumps({"convert": True})
    ex = system.experiment
    ET.SubElement(root, _q(SSD, "DefaultExperiment"), startTime=repr(to_seconds(ex.start)),
                  stopTime=repr(to_seconds(ex.stop)))
    annotation = ET.SubElement(ET.SubElement(root, _q(SSD, "Annotations")), _q(SSC, "Annotation"), type=ANNOTATION)
    carried = scenario_sections(system)
    ET.SubElement(annotation, _q(_TC, "Scenario")).text = json.dumps(carried, indent=1)
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


def scenario_sections(system: System) -> dict:
    """The scenario sections SSP 1.0 has no element for, from the system: the
    description, the experiment (s), the recording, the analysis, the live entry and the
    shared parameters."""
    ex, rec = system.experiment, system.recording
    carried: dict = {"description": system.description} if system.description else {}
    carried["experiment"] = {"start": to_seconds(ex.start), "stop": to_seconds(ex.stop), "step": to_seconds(ex.step),
                             "min_step": to_seconds(ex.min_step), "coupling": ex.coupling,
                             "variable_step": ex.variable_step}
    if ex.tolerance is not None:
        carried["experiment"]["tolerance"] = ex.tolerance
    carried["recording"] = {"variables": list(rec.patterns), "formats": list(rec.formats)}
    if rec.interval is not None:
        carried["recording"]["interval"] = to_seconds(rec.interval)
    if system.analysis:
        carried["analysis"] = system.analysis
    if system.live is not None:
        carried["live"] = system.live
    if system.shared is not None:
        carried["shared"] = system.shared
    return carried


def export(system: System, out: Path) -> Path:
    """Write ``system`` to ``out``: an ``.ssp`` archive (written atomically) or, for
    any other name, a folder with the same content."""
    packed = archives.packed_names(inst.fmu for inst in system.instances.values())
    ssd = system_structure(system, packed)
    fmus = {name: path for path, name in packed.items()}
    if out.suffix == ".ssp":
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr(SSD_NAME, ssd)
            for name, path in sorted(fmus.items()):
                z.write(path, f"resources/{name}")
        write_atomically(out, buf.getvalue())
    else:
        (out / "resources").mkdir(parents=True, exist_ok=True)
        for name, path in fmus.items():
            shutil.copyfile(path, out / "resources" / name)
        write_atomically(out / SSD_NAME, ssd)
    return out


def validate(ssd: bytes) -> list[str]:
    """Problems of an SSD against the SSP 1.0 XML schema (the copy fmpy ships)."""
    from lxml import etree

    schema_file = resources.files("fmpy.ssp").joinpath("schema", "SystemStructureDescription.xsd")
    with resources.as_file(schema_file) as path:
        schema = etree.XMLSchema(etree.parse(str(path)))
    if schema.validate(etree.fromstring(ssd)):
        return []
    return [f"line {e.line}: {e.message}" for e in schema.error_log]


def _unpacked(path: Path) -> Path:
    """The folder holding SystemStructure.ssd: ``path`` itself, or a temporary copy of
    the archive's content (removed when the process ends)."""
    if path.is_dir():
        if not (path / SSD_NAME).is_file():
            raise ScenarioError(path, "$", f"no {SSD_NAME} in this folder")
        return path
    if not path.is_file():
        raise ScenarioError(path, "$", "file not found")
    folder = Path(tempfile.mkdtemp(prefix="teleop_ssp_"))
    atexit.register(shutil.rmtree, folder, ignore_errors=True)
    try:
        with zipfile.ZipFile(path) as z:
            archives.check(z)
            z.extractall(folder)
    except zipfile.BadZipFile:
        raise ScenarioError(path, "$", "not an SSP archive (zip)") from None
    except archives.ArchiveTooLarge as exc:
        raise ScenarioError(path, "$", f"this archive {exc}") from None
    if not (folder / SSD_NAME).is_file():
        raise ScenarioError(path, "$", f"no {SSD_NAME} at the top of the archive")
    return folder


def _parameter(el: ET.Element):
    """The value of an ``ssv:Parameter`` (an Enumeration's item name, which the
    scenario maps to its value); :class:`ValueError` saying what is wrong."""
    for kind in ("Real", "Integer", "Boolean", "String", "Enumeration"):
        v = el.find(_q(SSV, kind))
        if v is not None:
            text = v.get("value")
            if text is None:
                raise ValueError(f"parameter '{el.get('name')}': its {kind} has no value attribute")
            if kind == "Boolean" and text not in ("true", "false", "1", "0"):
                raise ValueError(f"parameter '{el.get('name')}': '{text}' is no Boolean")
            try:
                value = {"Real": float, "Integer": int, "Boolean": lambda s: s in ("true", "1"), "String": str,
                         "Enumeration": str}[kind](text)
            except ValueError:
                raise ValueError(f"parameter '{el.get('name')}': '{text[:40]}' is no {kind}") from None
            if kind == "Real" and not math.isfinite(value):
                raise ValueError(f"parameter '{el.get('name')}': {text} is not a finite number")
            return value
    raise ValueError(f"parameter '{el.get('name')}' has no Real, Integer, Boolean, String or Enumeration value")


LOG = logging.getLogger("orchestrator")
#: The MIME types of a parameter set and a parameter mapping (the defaults).
_SET_TYPE, _MAP_TYPE = "application/x-ssp-parameter-set", "application/x-ssp-parameter-mapping"


def _source_file(path: Path, folder: Path, el: ET.Element, where: str) -> Path:
    """The file a binding's or mapping's ``source`` names (relative to the SSD)."""
    source = el.get("source", "")
    if el.get("sourceBase", "SSD") != "SSD":
        raise ScenarioError(path, where, f"sourceBase='{el.get('sourceBase')}' (a source inside the component) "
                                         "is not supported: put the file beside the SSD")
    if "://" in source:
        raise ScenarioError(path, where, f"source '{source}' is not a file of the package (no parameter server)")
    file = (folder / source).resolve()
    if not file.is_relative_to(folder.resolve()) or not file.is_file():
        raise ScenarioError(path, where, f"source '{source}': no such file in the package")
    return file


def _parsed(path: Path, file: Path, where: str) -> ET.Element:
    try:
        return ET.parse(file).getroot()
    except ET.ParseError as exc:
        raise ScenarioError(path, where, f"{file.name} is not valid XML: {exc}") from None


def _number(path: Path, where: str, el: ET.Element, attribute: str, default: float | None = None) -> float:
    """The attribute ``attribute`` of ``el`` as a finite number (``default`` when it is
    absent); a :class:`.scenario.ScenarioError` at ``where`` naming it otherwise."""
    text = el.get(attribute)
    if text is None and default is not None:
        return default
    try:
        value = float(text)
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value):
        raise ScenarioError(path, f"{where}/@{attribute}", f"'{str(text)[:40]}' is not a finite number")
    return value


def _mapping(path: Path, folder: Path, binding: ET.Element, where: str) -> dict[str, tuple[str, float, float]]:
    """A binding's parameter mapping: source name -> (target name, factor, offset)."""
    el = binding.find(_q(SSD, "ParameterMapping"))
    if el is None:
        return {}
    where = f"{where}/ParameterMapping"
    if el.get("type", _MAP_TYPE) != _MAP_TYPE:
        raise ScenarioError(path, where, f"type '{el.get('type')}' is no SSP parameter mapping")
    root = _parsed(path, _source_file(path, folder, el, where), where) if el.get("source") \
        else el.find(_q(SSM, "ParameterMapping"))
    if root is None:
        raise ScenarioError(path, where, "neither a source nor an inline ssm:ParameterMapping")
    out = {}
    for i, entry in enumerate(root.iterfind(_q(SSM, "MappingEntry")), start=1):
        at = f"{where}/MappingEntry[{i}]"
        if not entry.get("source") or not entry.get("target"):
            raise ScenarioError(path, at, "a MappingEntry needs source and target")
        factor, offset = 1.0, 0.0
        for transform in entry:
            if transform.tag == _q(SSC, "LinearTransformation"):
                factor = _number(path, f"{at}/LinearTransformation", transform, "factor", 1.0)
                offset = _number(path, f"{at}/LinearTransformation", transform, "offset", 0.0)
            elif transform.tag != _q(SSM, "Annotations"):
                raise ScenarioError(path, at, f"{transform.tag.rpartition('}')[2]} is not supported (only "
                                              "LinearTransformation)")
        out[entry.get("source")] = (entry.get("target"), factor, offset)
    return out


def _bindings(path: Path, folder: Path, owner: ET.Element, where: str) -> dict:
    """The parameters an element's bindings set, in order (later ones win): name (with
    the binding's prefix, mapped) -> value."""
    params: dict = {}
    for i, binding in enumerate(owner.iterfind(f"{_q(SSD, 'ParameterBindings')}/{_q(SSD, 'ParameterBinding')}"),
                                start=1):
        at = f"{where}/ParameterBindings/ParameterBinding[{i}]"
        if binding.get("type", _SET_TYPE) != _SET_TYPE:
            raise ScenarioError(path, at, f"type '{binding.get('type')}' is no SSP parameter set")
        if binding.get("source"):
            pset = _parsed(path, _source_file(path, folder, binding, at), at)
        else:
            pset = binding.find(f"{_q(SSD, 'ParameterValues')}/{_q(SSV, 'ParameterSet')}")
            if pset is None:
                raise ScenarioError(path, at, "neither a source nor an inline ssv:ParameterSet")
        if pset.tag != _q(SSV, "ParameterSet"):
            raise ScenarioError(path, at, f"the source holds no ssv:ParameterSet but {pset.tag}")
        mapping = _mapping(path, folder, binding, at)
        prefix = binding.get("prefix", "")
        for p in pset.iterfind(f"{_q(SSV, 'Parameters')}/{_q(SSV, 'Parameter')}"):
            try:
                value = _parameter(p)
            except ValueError as exc:
                raise ScenarioError(path, at, str(exc)) from None
            name = prefix + p.get("name", "")
            if name in mapping:
                name, factor, offset = mapping[name]
                if (factor, offset) != (1.0, 0.0):
                    if not isinstance(value, float):
                        raise ScenarioError(path, at, f"a LinearTransformation of '{p.get('name')}', which is no Real")
                    value = factor * value + offset
            params[name] = value
    return params


def _known(fmu: Path, params: dict, component: str) -> dict:
    """``params`` without the names that are no variable of ``fmu`` (ignored, as SSP
    says, and logged)."""
    from fmpy import read_model_description

    try:
        names = {v.name for v in read_model_description(str(fmu), validate=False).modelVariables}
    except Exception:  # noqa: BLE001 - the scenario's reader says what is wrong with the FMU
        return params
    unknown = [n for n in params if n not in names]
    if unknown:
        LOG.warning("SSP component %s: %d bound parameters match no variable of %s and are ignored: %s",
                    component, len(unknown), fmu.name, ", ".join(unknown[:20]))
    return {n: v for n, v in params.items() if n in names}


def document(path: Path, step: float | None = None) -> tuple[Path, dict]:
    """The scenario document of an SSP archive or folder, and the SSD file it came from."""
    folder = _unpacked(path)
    ssd_file = folder / SSD_NAME
    try:
        root = ET.parse(ssd_file).getroot()
    except ET.ParseError as exc:
        raise ScenarioError(path, SSD_NAME, f"not valid XML: {exc}") from None
    system = root.find(_q(SSD, "System"))
    if system is None:
        raise ScenarioError(path, "SystemStructureDescription", "no System element")
    doc: dict = {"instances": {}, "connections": []}
    for i, comp in enumerate(system.iterfind(f"{_q(SSD, 'Elements')}/{_q(SSD, 'Component')}"), start=1):
        name, source = comp.get("name"), comp.get("source")
        if not name or not source:
            missing = "name" if not name else "source"
            raise ScenarioError(path, f"Elements/Component[{i}]", f"a Component needs a {missing} attribute")
        if name in doc["instances"]:
            raise ScenarioError(path, f"Component[@name='{name}']", "a second Component of this name")
        if comp.get("type", "application/x-fmu-sharedlibrary") != "application/x-fmu-sharedlibrary":
            raise ScenarioError(path, f"Component[@name='{name}']", f"type '{comp.get('type')}' (a nested system) "
                                "is not supported: only FMU components")
        params = _bindings(path, folder, comp, f"Component[@name='{name}']")
        doc["instances"][name] = {"fmu": str((folder / source).resolve()), "parameters": params}
    for hierarchical, value in _bindings(path, folder, system, "System").items():  # the system's win
        element, dot, parameter = hierarchical.partition(".")
        if not dot or element not in doc["instances"]:
            LOG.warning("SSP system binding %s names no component's parameter: ignored", hierarchical)
            continue
        doc["instances"][element]["parameters"][parameter] = value
    for name, spec in doc["instances"].items():
        fmu = Path(spec["fmu"])
        if fmu.is_file():
            spec["parameters"] = _known(fmu, spec["parameters"], name)
    for i, c in enumerate(system.iterfind(f"{_q(SSD, 'Connections')}/{_q(SSD, 'Connection')}"), start=1):
        ends = ("startElement", "startConnector", "endElement", "endConnector")
        if any(not c.get(a) for a in ends):
            raise ScenarioError(path, f"Connections/Connection[{i}]", f"a Connection needs {', '.join(ends)}")
        link = [f"{c.get('startElement')}.{c.get('startConnector')}", f"{c.get('endElement')}.{c.get('endConnector')}"]
        note = c.find(f"{_q(SSD, 'Annotations')}/{_q(SSC, 'Annotation')}[@type='{ANNOTATION}']/{_q(_TC, 'Connection')}")
        if note is not None:
            link.append(parse_json(path, f"Connections/Connection[{i}]/Annotations", note.text or ""))
        doc["connections"].append(link)
    carried = root.find(f"{_q(SSD, 'Annotations')}/{_q(SSC, 'Annotation')}[@type='{ANNOTATION}']/{_q(_TC, 'Scenario')}")
    if carried is not None:
        where = f"Annotation[@type='{ANNOTATION}']"
        carried_doc = parse_json(path, where, carried.text or "")
        unknown = sorted(carried_doc.keys() - CARRIED)
        if unknown:
            raise ScenarioError(path, where, f"unknown entries {unknown}; it carries only {sorted(CARRIED)}")
        doc.update(carried_doc)
    else:
        ex = root.find(_q(SSD, "DefaultExperiment"))
        if ex is None or ex.get("stopTime") is None:
            raise ScenarioError(path, "DefaultExperiment", "no stop time: the SSD must give DefaultExperiment/@stopTime")
        if step is None:
            raise ScenarioError(path, "DefaultExperiment", "SSP has no communication step: give --step")
        doc["experiment"] = {"start": _number(path, "DefaultExperiment", ex, "startTime", 0.0),
                             "stop": _number(path, "DefaultExperiment", ex, "stopTime"), "step": step}
    return ssd_file, doc


def load(path: Path, resolve_model: Callable[[str], Path | None], step: float | None = None) -> System:
    """Read an SSP archive or folder as a system (``step`` (s) where the SSD has none)."""
    ssd_file, doc = document(Path(path), step)
    return from_document(ssd_file, doc, resolve_model)
