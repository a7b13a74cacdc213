"""The system structure: what is connected, read and validated from a scenario file.

A scenario is a JSON file checked against ``scenario.schema.json`` and then against
the FMUs' model descriptions, before anything runs. Every error is a
:class:`ScenarioError` naming the file and the JSON path at fault. The schema's
lists of coupling schemes and result formats come from their registries
(:mod:`.coupling`, :mod:`.writers`).

A :class:`System` is what a scenario says, resolved: it keeps no raw JSON, and
:func:`with_overrides` gives a new system rather than changing one.
"""
from __future__ import annotations

import dataclasses
import fnmatch
import json
import math
import re
import zipfile
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Callable, Mapping, Sequence

import jsonschema
from fmpy.model_description import ModelDescription, ScalarVariable

from teleopmodels.timebase import NotWholeTicks, nearest_tick, to_seconds, to_ticks

from . import archives, coupling as schemes, enumerations, isolation, model_description, variables as fmi_variables
from . import writers
from .analysis import teleoperation
from .analysis.declarations import DeclarationError, Declarations, declare
from .analysis.report import Report

#: ``name[a:b]``, or the last index of an array element ``name[i,j,a:b]``
_SLICE = re.compile(r"^(?P<base>.*)\[(?P<lead>(?:\d+,)*)(?P<a>\d+):(?P<b>\d+)\]$")


class ScenarioError(ValueError):
    """A scenario that cannot run: ``file: json path: what is wrong``."""

    def __init__(self, file: Path | str, path: str, message: str) -> None:
        super().__init__(f"{file}: {path}: {message}")
        self.file, self.path, self.message = str(file), path, message


@dataclass
class Instance:
    """An FMU instance: its file, model description and the start values to set."""

    name: str
    fmu: Path
    md: ModelDescription
    variables: dict[str, ScalarVariable]
    #: ``{variable name: (type, value reference, value)}``
    parameters: dict[str, tuple[str, int, object]] = field(default_factory=dict)
    #: The FMI 3.0 array elements among ``variables`` (:mod:`.variables`; none in FMI 2.0).
    elements: dict[str, fmi_variables.Element] = field(default_factory=dict)

    @property
    def feedthrough(self) -> bool:
        """Whether any output depends directly on an input (FMI ModelStructure).

        An output without a ``dependencies`` attribute depends on every input."""
        for unknown in self.md.outputs:
            deps = unknown.dependencies
            if deps is None or any(v.causality == "input" for v in deps):
                return True
        return False

    def value(self, name: str) -> object:
        """The start value of the variable ``name``: the scenario's, else the model's
        (as a float, int, bool or str by the variable's type); :class:`ValueError`
        naming it when there is none."""
        if name in self.parameters:
            return self.parameters[name][2]
        var = self.variables.get(name)
        if var is None or var.start is None:
            why = "no variable" if var is None else "no start value for"
            raise ValueError(f"{self.md.modelName} instance '{self.name}' has {why} '{name}'")
        if var.type == "Boolean":
            return var.start in ("true", "1")
        try:
            if var.type in ("Real", "Float32"):
                return float(var.start)
            return var.start if var.type in ("String", "Binary") else int(var.start)
        except ValueError:
            raise ValueError(f"{self.md.modelName} instance '{self.name}': the start value of '{name}' is "
                             f"{var.start!r}, no {var.type}") from None

    def outputs(self) -> list[ScalarVariable]:
        """The outputs the master can read: those of a number type (not String, Binary)."""
        return [v for v in self.variables.values() if v.causality == "output" and v.type in fmi_variables.NUMBER_TYPES]


@dataclass(frozen=True)
class Connection:
    """``source.output -> destination.input``: both of one number type, or (``convert``)
    an Integer, Enumeration or Boolean output into a Real input."""

    source: str
    output: str
    destination: str
    input: str
    convert: bool = False


@dataclass(frozen=True)
class Experiment:
    """Start, stop, nominal and minimum step as integer ticks, the coupling scheme,
    whether steps shorten to reach announced events, and the relative tolerance
    handed to the FMUs (``None``: none given)."""

    start: int
    stop: int
    step: int
    min_step: int
    coupling: str
    variable_step: bool
    tolerance: float | None = None


@dataclass(frozen=True)
class Recording:
    """What a run records: the outputs (``(instance, variable)``, resolved from the
    glob ``patterns``), the interval (ticks; ``None``: every communication point) and
    the result formats (names of :data:`orchestrator.writers.FORMATS`)."""

    patterns: tuple[str, ...]
    variables: tuple[tuple[str, str], ...]
    interval: int | None
    formats: tuple[str, ...]

    @property
    def columns(self) -> list[str]:
        """The recorded outputs as ``instance.variable``."""
        return [f"{i}.{v}" for i, v in self.variables]


@dataclass(frozen=True)
class System:
    """Everything a run needs to know about what is connected, how it is stepped
    (the experiment) and what is recorded and analysed."""

    file: Path
    description: str
    instances: dict[str, Instance]
    connections: list[Connection]
    experiment: Experiment
    recording: Recording
    analysis: dict | None
    #: The recorded input changes the run applies (``inputs`` of the scenario), if any.
    inputs: Path | None = None
    #: Parameters declared once and bound to several instances (``shared`` of the
    #: scenario, as written; their values are already in the bound instances).
    shared: dict | None = None
    #: What the metrics read: the analysis section's declarations (None without one).
    declared: Declarations | None = None
    #: What a person may change in a live run (``live`` of the scenario): ``drag``
    #: and ``tunable`` (``instance.variable`` -> ``(least, most)``), checked here.
    live: dict | None = None


#: The keys of an analysis section that declare (the rest are the preset's roles or shared).
_DECLARED = ("tracking", "efforts", "states", "ports", "blocks", "contacts", "events", "late")


def ticks(file: Path | str, path: str, seconds: float) -> int:
    """``seconds`` as ticks; a value that is not finite or not whole ticks is a
    :class:`ScenarioError` at ``path`` (a JSON path, or the command-line option that
    gave it)."""
    if not math.isfinite(seconds):
        raise ScenarioError(file, path, f"{seconds!r} is not a finite time")
    try:
        return to_ticks(seconds)
    except NotWholeTicks as exc:
        raise ScenarioError(file, path, str(exc)) from None


def with_overrides(system: System, stop: float | None = None, step: float | None = None,
                   coupling: str | None = None, record_interval: float | None = None,
                   formats: Sequence[str] | None = None) -> System:
    """A copy of ``system`` with the stop time (s), nominal step (s), coupling scheme,
    recording interval (s) or result formats replaced where given (command-line
    options: an error names the option)."""
    ex, rec = system.experiment, system.recording
    changes: dict = {}
    if stop is not None:
        changes["stop"] = ticks(system.file, "--stop", stop)
        if changes["stop"] <= ex.start:
            raise ScenarioError(system.file, "--stop", "stop must be after start")
    if step is not None:
        changes["step"] = ticks(system.file, "--step", step)
        if changes["step"] <= 0:
            raise ScenarioError(system.file, "--step", "the step must be positive")
        changes["min_step"] = min(ex.min_step, changes["step"])
    if coupling is not None:
        if coupling not in schemes.SCHEMES:
            raise ScenarioError(system.file, "--coupling", f"unknown coupling scheme '{coupling}' "
                                f"(known: {', '.join(schemes.SCHEMES)})")
        changes["coupling"] = coupling
    recording: dict = {}
    if record_interval is not None:
        recording["interval"] = _interval(system.file, "--record-interval", record_interval)
    if formats is not None:
        unknown = [f for f in formats if f not in writers.FORMATS]
        if unknown or not formats:
            raise ScenarioError(system.file, "--format", f"unknown result format '{(unknown or [''])[0]}' "
                                f"(known: {', '.join(writers.FORMATS)})")
        recording["formats"] = tuple(dict.fromkeys(formats))
    new = dataclasses.replace(ex, **changes)
    if (new.stop - new.start) // new.step > MAX_STEPS:
        raise ScenarioError(system.file, "--stop" if stop is not None else "--step",
                            f"more than {MAX_STEPS} steps of the nominal step")
    _check_capabilities(system.file, system.instances, new)
    return dataclasses.replace(system, experiment=new, recording=dataclasses.replace(rec, **recording))


def _interval(file: Path | str, path: str, seconds: float) -> int:
    interval = ticks(file, path, seconds)
    if interval <= 0:
        raise ScenarioError(file, path, "the recording interval must be positive")
    return interval


#: The longest slice ``name[a:b]`` a connection may give (elements).
MAX_SLICE = 10_000
#: The most communication steps a scenario may ask for at its nominal step.
MAX_STEPS = 10**9


def expand(ref: str) -> list[str]:
    """``inst.q[1:2]`` -> ``[inst.q[1], inst.q[2]]``, ``inst.m[2,1:3]`` -> ``[inst.m[2,1],
    inst.m[2,2], inst.m[2,3]]``; other references unchanged. A reversed or too long
    slice is a ValueError."""
    m = _SLICE.match(ref)
    if not m:
        return [ref]
    a, b = int(m["a"]), int(m["b"])
    if b < a:
        raise ValueError(f"'{ref}' is a reversed slice")
    if b - a + 1 > MAX_SLICE:
        raise ValueError(f"'{ref}' has more than {MAX_SLICE} elements")
    return [f"{m['base']}[{m['lead']}{i}]" for i in range(a, b + 1)]


def matches(name: str, pattern: str) -> bool:
    """Whether the output ``name`` is what a recording ``pattern`` names: the name
    itself (``master_plant.q[1]``, whose brackets are no character class), or a glob."""
    return name == pattern or fnmatch.fnmatchcase(name, pattern)


def _check_capabilities(file: Path, instances: dict[str, "Instance"], ex: Experiment) -> None:
    """Refuse a system whose FMUs declare what this master cannot give them: an
    execution tool (but Python, which a pythonfmu FMU needs and has here), a second instance of an FMU that allows one per process, or a
    communication step that varies for an FMU that cannot handle it."""
    announced = [f"{n}.next_event_time" for n, inst in instances.items()
                 if getattr(inst.variables.get("next_event_time"), "causality", None) == "output"]
    per_file: dict[Path, list[str]] = {}
    for name, inst in instances.items():
        where, cs = f"$.instances.{name}.fmu", inst.md.coSimulation
        per_file.setdefault(inst.fmu, []).append(name)
        if cs.needsExecutionTool and not isolation.runs_in_python(inst.fmu):
            raise ScenarioError(file, where, f"{inst.fmu.name} needs its execution tool (needsExecutionTool), "
                                             "which this master cannot start")
        if cs.canBeInstantiatedOnlyOncePerProcess and len(per_file[inst.fmu]) > 1:
            raise ScenarioError(file, where, f"{inst.fmu.name} can be instantiated only once per process "
                                             f"(canBeInstantiatedOnlyOncePerProcess); '{per_file[inst.fmu][0]}' is one")
        if cs.canHandleVariableCommunicationStepSize:
            continue  # an FMI 3.0 fixedInternalStepSize is then the FMU's own affair
        internal = getattr(cs, "fixedInternalStepSize", None)
        if internal and ex.step % max(nearest_tick(float(internal)), 1):
            raise ScenarioError(file, where, f"{inst.fmu.name} steps internally by {float(internal):g} s "
                                             f"(fixedInternalStepSize) and cannot handle a variable communication "
                                             f"step size: the step, {to_seconds(ex.step):g} s, must be a whole "
                                             "multiple of it")
        fixed = f"{inst.fmu.name} cannot handle a variable communication step size, so every step must be " \
                f"the nominal {to_seconds(ex.step):g} s"
        if ex.variable_step and announced:
            raise ScenarioError(file, where, f"{fixed}, but {announced[0]} shortens steps to its events: "
                                             "set experiment.variable_step to false")
        if (ex.stop - ex.start) % ex.step:
            raise ScenarioError(file, where, f"{fixed}, but the last step to the stop time would be shorter")
        own = inst.md.defaultExperiment.stepSize if inst.md.defaultExperiment else None
        if own is not None and nearest_tick(float(own)) != ex.step:
            raise ScenarioError(file, where, f"{fixed}, and its own (DefaultExperiment stepSize) is {float(own):g} s")


#: The types whose every value a Real (float64) holds exactly: they convert into a Real on request.
CONVERTIBLE = ("Integer", "Enumeration", "Boolean", "Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32")


def connection_refused(source: str, destination: str, convert: bool) -> str | None:
    """Why an output of type ``source`` cannot feed an input of type ``destination``
    (the master's names, :mod:`.variables`; ``convert``: the connection asks for a
    conversion to Real), or ``None``."""
    for kind in (source, destination):
        if kind not in fmi_variables.NUMBER_TYPES:
            return f"{kind} values are not connected (the master's value vector holds numbers)"
    if source == destination:
        return "convert is only for an output of a type a Real holds exactly into a Real input" if convert else None
    if destination == "Real" and source in CONVERTIBLE:
        return None if convert else 'a different type: add {"convert": true} to pass its value as a Real'
    if destination == "Real" and source in fmi_variables.RAW_TYPES:
        return "a different type, and a 64-bit integer does not convert into a Real (a float64 cannot hold every one)"
    return (f"a different type, and only an output of {', '.join(CONVERTIBLE)} converts "
            "(into a Real input)")


def article(word: str) -> str:
    """``word`` with its indefinite article: "an input", "a local"."""
    return f"{'an' if word[:1] in 'aeiou' else 'a'} {word}"


def not_settable(var: ScalarVariable) -> str | None:
    """Why FMI 2.0 forbids giving ``var`` a value before initialization (``None``
    when it allows it: a parameter, an input, a non-constant variable whose
    ``initial`` is exact or approx)."""
    if var.variability == "constant":
        return "is a constant"
    if var.causality == "independent":
        return "is the independent variable (time)"
    # fmpy fills in the FMI 2.0 default initial where the model description leaves it out
    if var.causality in ("parameter", "structuralParameter", "input") or var.initial in ("exact", "approx"):
        return None
    return (f"is {article(var.causality)} with initial=\"{var.initial}\": FMI 2.0 lets a master set only "
            "parameters, inputs and variables whose initial is exact or approx")


def _typed(value, kind: str, fmi3: bool = False) -> bool:
    """Whether ``value`` (from JSON) is a value of the master's type ``kind``; an
    FMI 3.0 Enumeration is 64-bit, an FMI 2.0 one 32-bit."""
    if kind in ("Real", "Float32"):
        return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
    if kind in fmi_variables.INTEGER_RANGES or kind == "Enumeration":  # a value out of range would wrap
        least, most = fmi_variables.INTEGER_RANGES["Int64" if kind == "Enumeration" and fmi3 else
                                                    "Integer" if kind == "Enumeration" else kind]
        return isinstance(value, int) and not isinstance(value, bool) and least <= value <= most
    if kind == "Boolean":
        return isinstance(value, bool)
    if kind == "Binary":  # as the model description writes it: hexadecimal digits, two per byte
        return isinstance(value, str) and len(value) % 2 == 0 and all(c in "0123456789abcdefABCDEF" for c in value)
    return isinstance(value, str)


def read_json(file: Path) -> dict:
    """Parse a JSON file; a missing or malformed file is a :class:`ScenarioError`."""
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(file, "$", "file not found") from None
    except IsADirectoryError:
        raise ScenarioError(file, "$", "a folder, not a file") from None
    except UnicodeDecodeError as exc:
        raise ScenarioError(file, "$", f"not UTF-8 text (byte {exc.start})") from None
    return parse_json(file, "$", text)


def parse_json(file: Path, where: str, text: str) -> dict:
    """Parse the JSON object ``text`` found at ``where`` in ``file``; anything else
    (not JSON, NaN or Infinity, a key given twice in one object, nested too deeply, not
    an object) is a :class:`ScenarioError` naming both."""
    repeated: dict[int, str] = {}  # id of an object -> the first key it repeats

    def pairs(items: list) -> dict:
        obj: dict = {}
        for key, value in items:
            if key in obj and id(obj) not in repeated:
                repeated[id(obj)] = key
            obj[key] = value
        return obj
    try:
        doc = json.loads(text, parse_constant=_no_constant, object_pairs_hook=pairs)
    except json.JSONDecodeError as exc:
        raise ScenarioError(file, where, f"not valid JSON: {exc.msg} at line {exc.lineno}, column {exc.colno}") from None
    except ValueError as exc:  # NaN or Infinity
        raise ScenarioError(file, where, str(exc)) from None
    except RecursionError:
        raise ScenarioError(file, where, "nested too deeply") from None
    if not isinstance(doc, dict):
        raise ScenarioError(file, where, "must be a JSON object")
    if repeated:
        path, key = _repeated_key(doc, where, repeated)
        raise ScenarioError(file, path, f"the key '{key}' is given twice: JSON would keep only the last")
    return doc


def _repeated_key(node, path: str, repeated: dict[int, str]) -> tuple[str, str] | None:
    """The JSON path of the first object (in document order) that repeats a key, and the key."""
    if isinstance(node, dict):
        if id(node) in repeated:
            return path, repeated[id(node)]
        children = ((f"{path}.{k}" if re.fullmatch(r"[A-Za-z_]\w*", k) else f"{path}['{k}']", v)
                    for k, v in node.items())
    elif isinstance(node, list):
        children = ((f"{path}[{i}]", v) for i, v in enumerate(node))
    else:
        return None
    for child_path, child in children:
        found = _repeated_key(child, child_path, repeated)
        if found:
            return found
    return None


def _no_constant(name: str):
    raise ValueError(f"not valid JSON: {name} is not a number JSON knows")


def _rules(schema: str) -> dict:
    """The package's JSON schema ``schema``, with the registries' names filled in."""
    rules = json.loads(resources.files(__package__).joinpath(schema).read_text())
    enums = rules.get("$defs", {})
    if "coupling" in enums:
        enums["coupling"]["enum"] = list(schemes.SCHEMES)
    if "format" in enums:
        enums["format"]["enum"] = list(writers.FORMATS)
    return rules


#: JSON Schema's draft 2020-12 with a strict "integer": 2.0 is a number with a zero
#: fraction, which the draft counts as an integer; a count or a seed given as 2.0 is
#: a mistake (a float where the code needs an int), so it is refused here.
_Validator = jsonschema.validators.extend(
    jsonschema.Draft202012Validator,
    type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine(
        "integer", lambda _, value: isinstance(value, int) and not isinstance(value, bool)))


def check_schema(file: Path, doc: dict, schema: str) -> None:
    """Raise a :class:`ScenarioError` at the first place ``doc`` breaks the package's
    JSON schema file ``schema``."""
    rules = _rules(schema)
    # the error jsonschema ranks most relevant: inside a oneOf, the branch that came closest
    error = jsonschema.exceptions.best_match(_Validator(rules).iter_errors(doc))
    if error is not None:
        raise ScenarioError(file, error.json_path, error.message)


def load(file: Path | str, resolve_model: Callable[[str], Path | None]) -> System:
    """Read and validate a scenario. ``resolve_model`` maps a project model name (e.g.
    ``TwoLinkArm``) to its built FMU, or returns ``None`` for a name it does not know."""
    file = Path(file)
    return from_document(file, read_json(file), resolve_model)


def _set_parameter(file: Path, inst: Instance, pname: str, value, path: str) -> None:
    """Give ``inst``'s variable ``pname`` the start ``value`` (the document's, at JSON
    ``path``), checked against its model description."""
    md, var = inst.md, inst.variables.get(pname)
    if var is None:
        raise ScenarioError(file, path, f"{md.modelName} has no variable '{pname}'")
    why = not_settable(var)
    if why:
        raise ScenarioError(file, path, f"'{pname}' of {md.modelName} {why}")
    if var.type == "Enumeration":  # an item by its name or its value
        try:
            value = enumerations.value_of(var, value)
        except ValueError as exc:
            raise ScenarioError(file, path, f"'{pname}' of {md.modelName} {exc}") from None
    if not _typed(value, var.type, fmi_variables.is_fmi3(md)):
        kind = f"{var.type} (hexadecimal digits)" if var.type == "Binary" else var.type
        raise ScenarioError(file, path, f"'{pname}' of {md.modelName} is {kind}, got {json.dumps(value)}")
    inst.parameters[pname] = (var.type, var.valueReference, float(value) if var.type in ("Real", "Float32") else value)


def _bind_shared(file: Path, doc: dict, instances: dict[str, Instance]) -> None:
    """Give every variable a ``shared`` parameter binds its value. A copy the document
    also sets is accepted when equal, refused (naming both) when it contradicts it."""
    for name, spec in doc.get("shared", {}).items():
        for k, ref in enumerate(spec["binds"]):
            path = f"$.shared.{name}.binds[{k}]"
            inst_name, _, var_name = ref.partition(".")
            inst = instances.get(inst_name)
            if inst is None:
                raise ScenarioError(file, path, f"unknown instance '{inst_name}' in '{ref}'")
            own = inst.parameters.get(var_name)
            _set_parameter(file, inst, var_name, spec["value"], path)
            if own is not None and own != inst.parameters[var_name]:
                raise ScenarioError(file, f"$.instances.{inst_name}.parameters['{var_name}']",
                                    f"{own[2]!r} contradicts the shared parameter '{name}' ({spec['value']!r}, "
                                    f"$.shared.{name}) it is bound to: set the shared parameter, or unbind it")


def from_document(file: Path, doc: dict, resolve_model: Callable[[str], Path | None], *,
                  schema_checked: bool = False) -> System:
    """Validate a scenario document that came from ``file`` (FMU paths are relative to
    its folder; errors name it) against the schema (unless ``schema_checked``: a
    study's task, whose document the study validated) and the FMUs."""
    if not schema_checked:
        check_schema(file, doc, "scenario.schema.json")

    instances: dict[str, Instance] = {}
    for name, spec in doc["instances"].items():
        where = f"$.instances.{name}"
        fmu = resolve_model(spec["fmu"])
        if fmu is None:
            fmu = (file.parent / spec["fmu"]).resolve()
            if fmu.suffix != ".fmu" or not fmu.is_file():
                raise ScenarioError(file, f"{where}.fmu", f"'{spec['fmu']}' is neither a model of this project nor an .fmu file")
        try:
            with zipfile.ZipFile(fmu) as z:
                archives.check(z)
            md = model_description.read(fmu)
        except archives.ArchiveTooLarge as exc:
            raise ScenarioError(file, f"{where}.fmu", f"{fmu.name}: this archive {exc}") from None
        except Exception as exc:  # noqa: BLE001 - not a zip, no or a broken modelDescription.xml
            raise ScenarioError(file, f"{where}.fmu", f"{fmu.name} is not a readable FMU: {exc}") from None
        if md.coSimulation is None:
            raise ScenarioError(file, f"{where}.fmu", f"{fmu.name} is not a co-simulation FMU")
        found = model_description.problems(fmu)
        if found:
            more = f" (and {len(found) - 1} more)" if len(found) > 1 else ""
            raise ScenarioError(file, f"{where}.fmu", f"{fmu.name}: its modelDescription.xml fails fmpy's validation: "
                                f"{' '.join(found[0].split())}{more}")
        if "content_sha256" in spec and archives.content_digest(fmu) != spec["content_sha256"]:
            raise ScenarioError(file, f"{where}.content_sha256", f"{fmu.name}'s content is not the one this scenario "
                                "was resolved with (its model code changed since): rebuild from those sources or "
                                "remove the digest to run the FMU as it is")
        why = fmi_variables.unsupported(md)
        if why:
            raise ScenarioError(file, f"{where}.fmu", f"{fmu.name}: {why}")
        given = spec.get("parameters", {})
        sizes = {v.name: given[v.name] for v in md.modelVariables
                 if v.causality == "structuralParameter" and isinstance(given.get(v.name), int)}
        scalars, elements = fmi_variables.scalars(md, sizes)
        inst = Instance(name, fmu, md, scalars, elements=elements)
        for pname, value in given.items():
            _set_parameter(file, inst, pname, value, f"{where}.parameters['{pname}']")
        instances[name] = inst
    _bind_shared(file, doc, instances)
    try:
        isolation.check({name: inst.fmu for name, inst in instances.items()})
    except isolation.CodeConflict as exc:
        raise ScenarioError(file, f"$.instances.{exc.instance}.fmu", str(exc)) from None

    def variable(ref: str, path: str, causality: str) -> tuple[str, ScalarVariable]:
        inst_name, _, var_name = ref.partition(".")
        if inst_name not in instances:
            raise ScenarioError(file, path, f"unknown instance '{inst_name}' in '{ref}'")
        var = instances[inst_name].variables.get(var_name)
        if var is None:
            raise ScenarioError(file, path, f"{instances[inst_name].md.modelName} instance '{inst_name}' has no variable '{var_name}'")
        if var.causality != causality:
            raise ScenarioError(file, path, f"'{ref}' is {article(var.causality)}; a connection needs {article(causality)} here")
        return inst_name, var

    connections: list[Connection] = []
    fed: dict[str, str] = {}
    for i, (src, dst, *options) in enumerate(doc["connections"]):
        convert = bool(options and options[0].get("convert"))
        try:
            srcs, dsts = expand(src), expand(dst)
        except ValueError as exc:
            raise ScenarioError(file, f"$.connections[{i}]", str(exc)) from None
        if len(srcs) != len(dsts):
            raise ScenarioError(file, f"$.connections[{i}]", f"'{src}' has {len(srcs)} elements, '{dst}' has {len(dsts)}")
        for s_ref, d_ref in zip(srcs, dsts):
            s_inst, s_var = variable(s_ref, f"$.connections[{i}][0]", "output")
            d_inst, d_var = variable(d_ref, f"$.connections[{i}][1]", "input")
            why = connection_refused(s_var.type, d_var.type, convert)
            if why:
                raise ScenarioError(file, f"$.connections[{i}]", f"'{s_ref}' is {s_var.type}, '{d_ref}' is {d_var.type}: {why}")
            if d_ref in fed:
                raise ScenarioError(file, f"$.connections[{i}][1]", f"input '{d_ref}' is already connected to '{fed[d_ref]}'")
            fed[d_ref] = s_ref
            connections.append(Connection(s_inst, s_var.name, d_inst, d_var.name, convert))
    for name, inst in instances.items():
        _check_whole_arrays(file, inst, fed)
        for pname in inst.parameters:
            if f"{name}.{pname}" in fed:
                raise ScenarioError(file, f"$.instances.{name}.parameters['{pname}']",
                                    f"input '{pname}' is connected to '{fed[f'{name}.{pname}']}', which sets it")

    ex = doc["experiment"]
    start = ticks(file, "$.experiment.start", ex.get("start", 0.0))
    stop = ticks(file, "$.experiment.stop", ex["stop"])
    step = ticks(file, "$.experiment.step", ex["step"])
    # the default min_step is a thousandth of the step, in whole ticks
    min_step = ticks(file, "$.experiment.min_step", ex["min_step"]) if "min_step" in ex else max(step // 1000, 1)
    if stop <= start:
        raise ScenarioError(file, "$.experiment.stop", "stop must be after start")
    if not 0 < min_step <= step:
        raise ScenarioError(file, "$.experiment.min_step", "min_step must be positive and at most step")
    if (stop - start) // step > MAX_STEPS:
        raise ScenarioError(file, "$.experiment.stop", f"more than {MAX_STEPS} steps of the nominal step")
    tolerance = ex.get("tolerance")
    if tolerance is not None and not math.isfinite(tolerance):
        raise ScenarioError(file, "$.experiment.tolerance", "must be a finite number")
    experiment = Experiment(start, stop, step, min_step, ex.get("coupling", schemes.DEFAULT),
                            ex.get("variable_step", True), tolerance)
    _check_capabilities(file, instances, experiment)

    rec = doc.get("recording", {})
    all_outputs = [(n, v.name) for n, inst in instances.items() for v in inst.outputs()]
    recorded: list[tuple[str, str]] = []
    patterns = rec.get("variables", ["*"])
    for j, pattern in enumerate(patterns):
        hits = [o for o in all_outputs if matches(f"{o[0]}.{o[1]}", pattern)]
        if not hits:
            strings = [f"{n}.{v.name}" for n, inst in instances.items() for v in inst.variables.values()
                       if v.causality == "output" and v.type in ("String", "Binary")
                       and matches(f"{n}.{v.name}", pattern)]
            raise ScenarioError(file, f"$.recording.variables[{j}]", f"'{pattern}' matches only String or Binary outputs "
                                f"({', '.join(strings[:3])}), which are not recorded" if strings else
                                f"'{pattern}' matches no output")
        recorded += [o for o in hits if o not in recorded]
    interval = _interval(file, "$.recording.interval", rec["interval"]) if "interval" in rec else None
    recording = Recording(tuple(patterns), tuple(recorded), interval, tuple(dict.fromkeys(rec.get("formats", ["csv"]))))

    analysis = doc.get("analysis")
    declared = _declarations(file, instances, analysis) if analysis else None
    system = System(file, doc.get("description", ""), instances, connections, experiment, recording, analysis,
                    declared=declared)
    if "inputs" in doc:
        system = dataclasses.replace(system, inputs=_recorded_inputs(file, system, doc["inputs"]))
    if "live" in doc:
        system = dataclasses.replace(system, live=_live(file, system, doc["live"]))
    if "shared" in doc:
        system = dataclasses.replace(system, shared=doc["shared"])
    return system


def _check_whole_arrays(file: Path, inst: Instance, fed: Mapping[str, str]) -> None:
    """Refuse an FMI 3.0 array input only some of whose elements are connected: FMI 3.0
    sets an array whole, so the master would have to make up the others."""
    arrays: dict[str, list[str]] = {}
    for name, element in inst.elements.items():
        if inst.variables[name].causality == "input":
            arrays.setdefault(element.array, []).append(name)
    for array, names in arrays.items():
        connected = [n for n in names if f"{inst.name}.{n}" in fed]
        if connected and len(connected) != len(names):
            missing = [n for n in names if f"{inst.name}.{n}" not in fed]
            raise ScenarioError(file, "$.connections", f"'{inst.name}.{connected[0]}' is connected but "
                                f"'{inst.name}.{missing[0]}' is not: FMI 3.0 sets the array input '{array}' whole, "
                                f"so connect all its {len(names)} elements")


def _declarations(file: Path, instances: Mapping[str, Instance], analysis: dict) -> Declarations:
    """The analysis section as declarations: the teleoperation roles expanded by their
    preset, or the declarations as written (:mod:`.analysis.declarations`)."""
    try:
        if teleoperation.is_preset(analysis):
            written = [key for key in _DECLARED if key in analysis]
            if written:
                raise DeclarationError(f"$.analysis.{written[0]}", "the teleoperation roles (master, slave) "
                                       "expand to their own declarations: write either, not both")
            return teleoperation.declare(analysis, instances)
        return declare(analysis, instances, Report())
    except DeclarationError as exc:
        raise ScenarioError(file, exc.path, exc.message) from None


def _settable_at(file: Path, path: str, system: System, name: str, prefix: str = "") -> ScalarVariable:
    """The variable ``instance.variable`` that the run can set between steps; why it
    cannot is a :class:`ScenarioError` at ``path`` (its message after ``prefix``)."""
    from .execution import settable

    try:
        return settable(system, name)[1]
    except (KeyError, ValueError, TypeError) as exc:
        raise ScenarioError(file, path, prefix + exc.args[0]) from None


def _live(file: Path, system: System, live: dict) -> dict:
    """The ``live`` entry, each tunable a Real that can be set between steps with a
    finite range ``least < most``."""
    tunable = {}
    for name, (least, most) in live.get("tunable", {}).items():
        path = f"$.live.tunable['{name}']"
        var = _settable_at(file, path, system, name)
        if var.type != "Real":
            raise ScenarioError(file, path, f"'{name}' is a {var.type}: a slider sets a Real")
        if not (math.isfinite(least) and math.isfinite(most) and least < most):
            raise ScenarioError(file, path, f"[{least}, {most}] is no range: two finite numbers, the least first")
        tunable[name] = (float(least), float(most))
    return {"drag": live.get("drag", "spring"), "tunable": tunable}


def _recorded_inputs(file: Path, system: System, name: str) -> Path:
    """The inputs file ``name`` (relative to ``file``), every change of which sets a
    variable the run can set between steps."""
    from .live_inputs import RecordedInputs

    path = (file.parent / name).resolve()
    try:
        recorded = RecordedInputs(path)
    except OSError as exc:
        raise ScenarioError(file, "$.inputs", f"'{name}': {exc.strerror or exc}") from None
    except ValueError as exc:
        raise ScenarioError(file, "$.inputs", str(exc)) from None
    for variable in sorted(recorded.names()):
        _settable_at(file, "$.inputs", system, variable, f"{path.name}: ")
    return path
