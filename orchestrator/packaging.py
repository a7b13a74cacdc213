"""Package one FMU: a pythonfmu script, or a C model compiled here.

Run in a fresh interpreter (``python -m orchestrator.packaging SCRIPT FMU``): after an
FMU was loaded in a process, ``import pythonfmu`` there resolves to the FMU's copy
and a build from that process lacks binaries (FMI-NOTES).

pythonfmu 0.7 leaves out what ``fmpy validate`` asks for; this adds, from the FMU
class's own declarations (:class:`teleopmodels.fmi.FmuFace`):

* ``UnitDefinitions`` and the ``unit`` of every Real variable;
* ``TypeDefinitions``: an Enumeration type for each option the class declares
  (:meth:`~teleopmodels.fmi.FmuFace.option`), its items the option's members, and
  those parameters declared as Enumerations of it (pythonfmu has no Enumeration);
* ``ModelStructure/Outputs`` dependencies: none for an FMU without direct
  feedthrough, every input otherwise (the master algorithm orders on these);
* ``ModelStructure/InitialUnknowns``: every output that is ``initial="calculated"``
  (not the constant ones, which are ``exact``); a constant output depends on nothing.

It also gives every Python unit the FMU bundles (the script, ``teleopmodels``,
``pythonfmu``) a content name, ``<name>_<sha256 prefix>``, and rewrites the absolute
imports between them (:func:`content_named`): a pythonfmu FMU runs in its host's
interpreter and shares ``sys.modules``, so without it the first FMU to import a
package would supply it to every later one.
"""
from __future__ import annotations

import ast
import hashlib
import io
import os
import re
import shutil
import subprocess
import sys
import tempfile
import tokenize
import zipfile
from pathlib import Path
from enum import IntEnum
from typing import Mapping, Sequence
from xml.etree import ElementTree as ET

from .files import replacing

MODELS_PACKAGE = "teleopmodels"

#: Hex digits of the SHA-256 in a content name (96 bits: no accidental or forged clash).
NAME_DIGITS = 24
#: ``<name>_<digits>``: a content-named unit (see :func:`content_named`).
CONTENT_NAME = re.compile(rf"^(?P<base>[A-Za-z_]\w*)_(?P<digest>[0-9a-f]{{{NAME_DIGITS}}})$")


class PackagingError(RuntimeError):
    """The FMU's Python code cannot be content-named (an import cycle, an import left
    that the rewrite could not reach)."""


def _unit_of(path: str) -> tuple[str, str] | None:
    """The top-level Python unit a path under ``resources/`` belongs to and the path
    inside it: ``(X, "")`` for ``resources/X.py``, ``(X, rel)`` for ``resources/X/rel``,
    ``None`` for other files."""
    parts = path.split("/", 2)
    if len(parts) < 2 or parts[0] != "resources" or not parts[1] or "__pycache__" in path:
        return None
    if len(parts) == 2:
        return (parts[1][:-3], "") if parts[1].endswith(".py") else None
    return parts[1], parts[2]


def python_units(entries: dict[str, bytes]) -> dict[str, dict[str, bytes]]:
    """The importable units among an FMU's files (paths from the FMU root): a module
    ``resources/X.py`` or a package ``resources/X/`` (one with ``__init__.py``), each as
    its files by path inside it (``""`` for a module)."""
    units: dict[str, dict[str, bytes]] = {}
    for path, data in entries.items():
        found = _unit_of(path)
        if found:
            units.setdefault(found[0], {})[found[1]] = data
    return {u: f for u, f in units.items() if "" in f or "__init__.py" in f}


def unit_digest(files: dict[str, bytes]) -> str:
    """SHA-256 of one unit: its files by path inside the unit (``""`` for a module)."""
    h = hashlib.sha256()
    for rel in sorted(files):
        h.update(rel.encode() + b"\0" + str(len(files[rel])).encode() + b"\0" + files[rel])
    return h.hexdigest()


def _imported_tops(source: str) -> set[str]:
    """Top-level names of the absolute imports in ``source``."""
    tops = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            tops.update(a.name.split(".")[0] for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            tops.add(node.module.split(".")[0])
    return tops


def _rewrite_imports(source: str, renames: dict[str, str]) -> str:
    """``source`` with the top-level module name of each absolute import statement
    renamed by ``renames``; nothing else (strings, comments, attributes) is touched."""
    lines = source.splitlines(keepends=True)
    edits = []  # (row, col, old, new), tokenize's 1-based rows
    mode = None  # "from" (before its 'import') or "import": inside such a statement
    expect = False  # the next name is the first of a module path
    start = True
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type in (tokenize.NL, tokenize.COMMENT):
            continue
        if tok.type in (tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT) or tok.string == ";":
            start, mode, expect = True, None, False
            continue
        if start and tok.string in ("from", "import"):
            mode, expect = tok.string, True
        elif expect and tok.type == tokenize.NAME:
            if tok.string in renames:
                edits.append((tok.start[0], tok.start[1], tok.string, renames[tok.string]))
            expect = False
        elif expect:  # a '.' of a relative import: not a top-level name
            expect = False
        elif mode == "from" and tok.string == "import":
            mode = None  # 'from X import a, b': a and b are not modules
        elif mode == "import" and tok.string == ",":
            expect = True
        start = False
    for row, col, old, new in reversed(edits):
        lines[row - 1] = lines[row - 1][:col] + new + lines[row - 1][col + len(old):]
    return "".join(lines)


def content_named(entries: dict[str, bytes]) -> dict[str, bytes]:
    """The files of a pythonfmu FMU with each Python unit under ``resources/`` (a
    module ``X.py`` or a package ``X/``) renamed ``X_<digest>`` and the absolute
    imports between units rewritten. ``digest`` is the first :data:`NAME_DIGITS` hex
    digits of :func:`unit_digest` of the unit as shipped (after the rewrite), so a
    host can check that a unit's name matches its bytes; units are named in
    dependency order. ``resources/slavemodule.txt`` names the renamed script.

    A unit's absolute imports of itself stay as they are (its name depends on its
    bytes): the project's packages import themselves relatively, and pythonfmu's one
    (in ``__main__``, its command line) never runs inside an FMU."""
    def is_code(rel: str) -> bool:
        return rel == "" or rel.endswith(".py")

    units = python_units(entries)
    deps = {u: {t for rel, data in f.items() if is_code(rel) for t in _imported_tops(data.decode())}
            & (units.keys() - {u}) for u, f in units.items()}
    renames: dict[str, str] = {}
    shipped: dict[str, dict[str, bytes]] = {}
    while len(renames) < len(units):
        ready = [u for u in sorted(units) if u not in renames and deps[u] <= renames.keys()]
        if not ready:
            raise PackagingError(f"import cycle between {sorted(units.keys() - renames.keys())}")
        for u in ready:
            files = {rel: _rewrite_imports(data.decode(), renames).encode() if is_code(rel) else data
                     for rel, data in units[u].items()}
            for rel, data in files.items():
                left = _imported_tops(data.decode()) & renames.keys() if is_code(rel) else set()
                if left:
                    raise PackagingError(f"resources/{u}/{rel}: imports of {sorted(left)} not rewritten")
            shipped[u] = files
            renames[u] = f"{u}_{unit_digest(files)[:NAME_DIGITS]}"
    out = {}
    for path, data in entries.items():
        found = _unit_of(path)
        if "__pycache__" in path:
            continue
        if found and found[0] in renames:
            unit, rel = found
            out[f"resources/{renames[unit]}.py" if rel == "" else f"resources/{renames[unit]}/{rel}"] = shipped[unit][rel]
        elif path == "resources/slavemodule.txt":
            out[path] = renames[data.decode().strip()].encode()
        else:
            out[path] = data
    return out


def importing_all_of(entries: dict[str, bytes], package: str) -> dict[str, bytes]:
    """The FMU's files with the bundled ``package``'s ``__init__`` importing each of its
    modules. FMUs of one content share the package in ``sys.modules``, and it outlives
    the folder of the FMU that imported it first (a host removes an FMU's unzipped
    folder when it frees it): a module it had not imported yet would then not be found."""
    prefix = f"resources/{package}/"
    modules = sorted(path[len(prefix):-3] for path in entries
                     if path.startswith(prefix) and path.endswith(".py") and "/" not in path[len(prefix):]
                     and path != f"{prefix}__init__.py")
    init = entries[f"{prefix}__init__.py"].decode()
    init += ("\n# Added by the build (orchestrator.packaging.importing_all_of): the whole package\n"
             f"# is imported with it.\nfrom . import {', '.join(modules)}  # noqa: E402,F401\n")
    return {**entries, f"{prefix}__init__.py": init.encode()}


def enumeration_types(options: Mapping[str, type[IntEnum]]) -> ET.Element:
    """``TypeDefinitions`` with one Enumeration ``SimpleType`` per option type (by
    class name, in name order), each member an ``Item`` (its ``item`` name, value and
    ``description``, :class:`teleopmodels.kinds.Option`)."""
    types = ET.Element("TypeDefinitions")
    for kind in sorted(set(options.values()), key=lambda k: k.__name__):
        simple = ET.SubElement(types, "SimpleType", name=kind.__name__, description=kind.__doc__.strip())
        enumeration = ET.SubElement(simple, "Enumeration")
        for member in kind:
            ET.SubElement(enumeration, "Item", name=member.item, value=str(member.value),
                          description=member.description)
    return types


def complete_model_description(xml: bytes, units: dict[str, str], feedthrough: bool,
                               options: Mapping[str, type[IntEnum]] | None = None) -> bytes:
    """The modelDescription ``xml`` with units, enumeration types (``options``:
    parameter name -> option type), output dependencies and initial unknowns."""
    root = ET.fromstring(xml)
    variables = root.find("ModelVariables").findall("ScalarVariable")
    after = list(root).index(root.find("CoSimulation")) + 1  # the schema's order: units, then types
    if units:
        unit_defs = ET.Element("UnitDefinitions")
        for name in sorted(set(units.values())):
            ET.SubElement(unit_defs, "Unit", name=name)
        root.insert(after, unit_defs)
        after += 1
    if options:
        root.insert(after, enumeration_types(options))
    inputs, outputs, constants = [], [], set()
    for index, var in enumerate(variables, start=1):
        name = var.get("name")
        if name in units and var.find("Real") is not None:
            var.find("Real").set("unit", units[name])
        if options and name in options:
            integer = var.find("Integer")
            integer.tag = "Enumeration"
            integer.set("declaredType", options[name].__name__)
        if var.get("causality") == "input":
            inputs.append(str(index))
        elif var.get("causality") == "output":
            outputs.append(str(index))
            if var.get("variability") == "constant":
                constants.add(str(index))
    structure = root.find("ModelStructure")
    for child in list(structure):
        structure.remove(child)
    deps = " ".join(inputs) if feedthrough else ""
    if outputs:
        out_node = ET.SubElement(structure, "Outputs")
        init_node = ET.SubElement(structure, "InitialUnknowns")
        for index in outputs:
            ET.SubElement(out_node, "Unknown", index=index, dependencies="" if index in constants else deps)
        for index in outputs:
            if index not in constants:
                ET.SubElement(init_node, "Unknown", index=index)
    ET.indent(root)
    return b'<?xml version="1.0" encoding="UTF-8"?>\n' + ET.tostring(root, encoding="utf-8")


def package(script: Path, fmu_path: Path, models_dir: Path | None = None) -> None:
    """Build ``script`` into ``fmu_path`` (written atomically) with the models package
    ``models_dir`` (default: the ``teleopmodels`` folder beside the script)."""
    from pythonfmu.builder import FmuBuilder, get_model_class

    script = script.resolve()
    models_dir = (models_dir or script.parent / MODELS_PACKAGE).resolve()
    sys.path.insert(0, str(models_dir.parent))
    sys.path.insert(0, str(script.parent))
    cls = get_model_class(script)
    instance = cls(instance_name="packaging")
    with tempfile.TemporaryDirectory(prefix="teleop_build_") as tmp:
        built = FmuBuilder.build_FMU(script, dest=Path(tmp) / f"{cls.__name__}.fmu",
                                     project_files=[models_dir], canGetAndSetFMUstate=True,
                                     canSerializeFMUstate=True)
        with zipfile.ZipFile(built) as src:
            entries = {i.filename: src.read(i.filename) for i in src.infolist() if not i.is_dir()}
        entries["modelDescription.xml"] = complete_model_description(entries["modelDescription.xml"],
                                                                     instance.units, cls.FEEDTHROUGH,
                                                                     instance.options)
        entries = content_named(importing_all_of(entries, MODELS_PACKAGE))
        with replacing(fmu_path) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as dst:
            for name in sorted(entries):
                dst.writestr(name, entries[name])


def description_of(source: Path) -> Path:
    """The modelDescription.xml of the C model ``source``: ``name.c`` -> ``name.xml``."""
    return source.with_suffix(".xml")


class CompileError(RuntimeError):
    """The C compiler failed; the message holds its output."""


def c_compiler() -> str | None:
    """The C compiler the project uses: ``$CC``, else ``cc`` or ``gcc`` (None: none)."""
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")


def c_compiler_version() -> dict | None:
    """The compiler and the first line of its ``--version`` (for run.json; None without one)."""
    compiler = c_compiler()
    if compiler is None:
        return None
    try:
        out = subprocess.run([compiler, "--version"], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.SubprocessError):
        out = ""
    return {"command": compiler, "version": out.splitlines()[0] if out else None}


def compile_shared(source: Path, binary: Path, includes: Sequence[Path]) -> None:
    """Compile the C file ``source`` into the shared library ``binary`` with the
    ``includes`` folders, optimized, warnings on, floating-point contraction off: a
    fused multiply-add (the default on some machines) would round differently from
    the Python twin's ``a * b + c``. The compiler is ``$CC``, else ``cc`` or ``gcc``
    (:class:`CompileError` when there is none, or it fails)."""
    compiler = c_compiler()
    if compiler is None:
        raise CompileError("no C compiler found (install gcc, or set CC)")
    cmd = [compiler, "-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared", "-Wall", "-Wextra",
           *(f"-I{folder}" for folder in includes), str(source), "-o", str(binary), "-lm"]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as exc:  # $CC names no program
        raise CompileError(f"{' '.join(cmd)}\n{exc}") from None
    if proc.returncode != 0:
        raise CompileError(f"{' '.join(cmd)}\n{proc.stdout}{proc.stderr}")


def package_c(source: Path, fmu_path: Path, resources: Mapping[str, Path] | None = None) -> None:
    """Compile the C model ``source`` (its model description beside it, the same name
    ending ``.xml``; the headers it includes from its folder) into ``fmu_path`` (written
    atomically), with the FMI 2.0 and 3.0 headers shipped by fmpy (see
    :func:`compile_shared`). The FMU holds the binary for this platform (under the
    platform folder of the description's FMI version: ``linux64`` for 2.0,
    ``x86_64-linux`` for 3.0), the sources under ``sources/``, and each folder of
    ``resources`` (name in the FMU -> folder here) under ``resources/``."""
    import fmpy

    headers = Path(fmpy.__file__).parent / "c-code"
    xml = description_of(source)
    local = sorted(source.parent.glob("*.h"))
    root = ET.parse(xml).getroot()
    identifier = root.find("CoSimulation").get("modelIdentifier")
    platform = fmpy.platform_tuple if root.get("fmiVersion", "").startswith("3.") else fmpy.platform
    with tempfile.TemporaryDirectory(prefix="teleop_cbuild_") as tmp:
        binary = Path(tmp) / f"{identifier}{fmpy.sharedLibraryExtension}"
        compile_shared(source, binary, [headers, source.parent])
        with replacing(fmu_path) as partial, zipfile.ZipFile(partial, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(xml, "modelDescription.xml")
            z.write(binary, f"binaries/{platform}/{binary.name}")
            for part in [source, *local]:
                z.write(part, f"sources/{part.name}")
            for name, folder in sorted((resources or {}).items()):
                for f in sorted(p for p in folder.rglob("*") if p.is_file()):
                    z.write(f, f"resources/{name}/{f.relative_to(folder).as_posix()}")

if __name__ == "__main__":
    if len(sys.argv) not in (3, 4):
        sys.exit("usage: python -m orchestrator.packaging SCRIPT.py OUT.fmu [MODELS_PACKAGE_FOLDER]")
    package(Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3]) if len(sys.argv) == 4 else None)
