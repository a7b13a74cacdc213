"""A system packed into one FMU by ``fmucontainer`` (fmu-manipulation-toolbox).

:func:`description` turns a loaded system into fmucontainer's JSON description:
one embedded FMU per instance (named ``<instance>.fmu``, its file given by
``path``: FMUs keyed by content, :func:`.archives.packed_names`), every connection as a ``link``, every parameter value as a ``start``
value, and every Real output that feeds no connection exposed as the container
output ``instance.variable``. fmucontainer itself names the connected outputs
``instance.variable`` (local variables of the container), so every Real output of
every instance can be read under the name it has in a run's ``timeseries.csv``. The
container steps its FMUs at the system's nominal step in fmucontainer's default
(parallel, Jacobi-like) mode.

:func:`build` runs ``fmucontainer`` on it (in a fresh interpreter) and writes the
container FMU atomically.
"""
from __future__ import annotations

import json
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from teleopmodels.timebase import to_seconds

from .archives import packed_names
from .build import BuildError
from .files import replacing
from .scenario import System
from .ssp import value_text

_FMUCONTAINER = "import sys; from fmu_manipulation_toolbox.cli.fmucontainer import fmucontainer; sys.exit(fmucontainer())"


def description(system: System) -> dict:
    """fmucontainer's JSON description of ``system`` (see the module doc)."""
    packed = packed_names(inst.fmu for inst in system.instances.values())
    fmu = {name: f"{name}.fmu" for name in system.instances}
    linked = {(c.source, c.output) for c in system.connections}
    return {
        "name": f"{system.file.stem}.fmu",
        "step_size": to_seconds(system.experiment.step),
        "auto_link": False, "auto_input": False, "auto_output": False, "auto_parameter": False,
        "fmu": list(fmu.values()),
        "path": {fmu[name]: packed[inst.fmu] for name, inst in system.instances.items()},
        "link": [[fmu[c.source], c.output, fmu[c.destination], c.input] for c in system.connections],
        "start": [[fmu[name], pname, value_text(kind, value)]
                  for name, inst in system.instances.items() for pname, (kind, _, value) in inst.parameters.items()],
        "output": [[fmu[name], v.name, f"{name}.{v.name}"] for name, inst in system.instances.items()
                   for v in inst.outputs() if (name, v.name) not in linked],
    }


def build(system: System, out: Path) -> Path:
    """Pack ``system`` into the container FMU ``out``."""
    doc = description(system)
    with tempfile.TemporaryDirectory(prefix="teleop_container_") as tmp:
        work = Path(tmp)
        for path, name in packed_names(inst.fmu for inst in system.instances.values()).items():
            shutil.copyfile(path, work / name)
        (work / "container.json").write_text(json.dumps(doc, indent=1))
        proc = subprocess.run([sys.executable, "-c", _FMUCONTAINER, "-container", "container.json",
                               "-fmu-directory", str(work)], cwd=work, capture_output=True, text=True)
        built = work / doc["name"]
        if proc.returncode != 0 or not built.is_file():
            raise BuildError(f"fmucontainer failed for {system.file.name}:\n{proc.stdout}{proc.stderr}")
        with replacing(out) as partial:
            shutil.copyfile(built, partial)
    return out
