"""Which FMUs the project builds, and building them when missing or stale.

The sources are ``fmus/fmu_*.py`` plus the ``teleopmodels`` package they bundle,
and the models in C (``fmus/c/``: ``name.c`` and its ``name.xml`` model description,
sharing ``fmu_common.h``, compiled here against the FMI 2.0 headers that fmpy ships),
installed with the package as ``teleop_fmus``. The FMUs go to the user's cache
(:mod:`.cache`), at ``fmus/<digest>/<Model>.fmu`` with the digest the SHA-256 of their
sources (script, models package, packaging code, pythonfmu version): an FMU is built
when the one for its sources is missing. Each build runs in a fresh interpreter (see
:mod:`.packaging`).
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import tempfile
from functools import lru_cache
from importlib.metadata import PackageNotFoundError, version
from importlib.util import find_spec
from pathlib import Path

from . import cache
from .packaging import MODELS_PACKAGE, description_of

#: The FMU sources (the installed ``teleop_fmus``: ``fmus/`` of a checkout).
SOURCES = Path(find_spec("teleop_fmus").origin).parent

#: Model name (the FMU's modelIdentifier) -> FMU script in fmus/.
MODELS = {
    "TwoLinkArm": "fmu_two_link_arm.py",
    "ThreeLinkArm": "fmu_three_link_arm.py",
    "ThreeJointPdController": "fmu_three_joint_pd_controller.py",
    "DelayChannel": "fmu_delay_channel.py",
    "NtsmController": "fmu_ntsm_controller.py",
    "Ntsm1Controller": "fmu_ntsm1_controller.py",
    "Ntsm2Controller": "fmu_ntsm2_controller.py",
    "PdDampingController": "fmu_pd_damping_controller.py",
    "PdPlusDampingController": "fmu_pd_plus_damping_controller.py",
    "WaveController": "fmu_wave_controller.py",
    "Operator": "fmu_operator.py",
    "HandOperator": "fmu_hand_operator.py",
    "Environment": "fmu_environment.py",
    "Recorder": "fmu_recorder.py",
    "TwoLinkArmC": "c/two_link_arm.c",
    "OperatorC": "c/operator.c",
    "EnvironmentC": "c/environment.c",
    "DelayChannelC": "c/delay_channel.c",
    "NtsmControllerC": "c/ntsm_controller.c",
    "WaveControllerC": "c/wave_controller.c",
    "HandOperatorC": "c/hand_operator.c",
    "PdPlusDampingControllerC": "c/pd_plus_damping_controller.c",
}


def seed_rule(model: str):
    """The rule that says, from an instance's parameter values, whether its ``seed``
    reaches anything it computes (:func:`teleopmodels.network.seed_reaches`), for
    the project models that have a seed; ``None`` for any other model (a foreign FMU's
    seed is taken to reach its results)."""
    if model in ("DelayChannel", "DelayChannelC"):
        from teleopmodels.network import seed_reaches
        return seed_reaches
    return None


def unsupported_platform(os_name: str = os.name) -> str | None:
    """Why this platform cannot run the project (None: it can). The FMUs are built for
    the host with POSIX tools (a ``cc``, shared objects), so Windows is refused."""
    if os_name == "nt":
        return ("teleop-cosim runs on Linux and other POSIX systems: its FMUs and native loop are built for the "
                "host with a POSIX C toolchain, and Windows is not supported")
    return None


class BuildError(RuntimeError):
    """An FMU failed to build; the message holds the builder's output."""


#: Each pythonfmu model that has a C twin (the same interface, the same results to the bit).
C_TWINS = {"TwoLinkArm": "TwoLinkArmC", "NtsmController": "NtsmControllerC", "Operator": "OperatorC",
           "Environment": "EnvironmentC", "DelayChannel": "DelayChannelC", "WaveController": "WaveControllerC",
           "HandOperator": "HandOperatorC", "PdPlusDampingController": "PdPlusDampingControllerC"}


def is_c_model(model: str) -> bool:
    return MODELS[model].endswith(".c")


def with_c_twins(doc: dict) -> dict:
    """A copy of the scenario document ``doc`` whose instances of a model with a C twin
    (:data:`C_TWINS`) run the twin: the same results, faster."""
    instances = {name: {**inst, "fmu": C_TWINS.get(inst.get("fmu"), inst.get("fmu"))}
                 for name, inst in doc.get("instances", {}).items()}
    return {**doc, "instances": instances}


def c_resources(model: str) -> dict[str, Path]:
    """The folders the FMU of the C model ``model`` carries under ``resources/`` (name
    there -> folder here): the channel's bundled traces."""
    return {"traces": models_package() / "traces"} if model == "DelayChannelC" else {}


def models_package() -> Path:
    """The folder of the models package the pythonfmu FMUs bundle: beside the scripts
    in a checkout, the installed ``teleopmodels`` otherwise."""
    beside = SOURCES / MODELS_PACKAGE
    return beside if beside.is_dir() else Path(find_spec(MODELS_PACKAGE).origin).parent


def source_hash(model: str) -> str:
    """SHA-256 over everything the FMU of ``model`` is built from."""
    h = hashlib.sha256()
    source = SOURCES / MODELS[model]
    files = [source, Path(__file__).with_name("packaging.py")]
    if is_c_model(model):
        files += [description_of(source), *sorted(source.parent.glob("*.h"))]
        files += [f for folder in c_resources(model).values() for f in sorted(folder.rglob("*")) if f.is_file()]
        tools = ("fmpy",)  # the FMI headers
    else:
        files += sorted(f for f in models_package().rglob("*")
                        if f.is_file() and "__pycache__" not in f.parts and f.suffix != ".pyc")
        tools = ("pythonfmu",)
    for f in files:
        h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
    for tool in tools:
        h.update(str(installed_version(tool)).encode())
    return h.hexdigest()


@lru_cache(maxsize=None)
def installed_version(package: str) -> str | None:
    """The installed version of ``package`` (None: not installed), looked up once per
    process: importlib.metadata searches the whole of sys.path, which grows by a folder
    for every pythonfmu FMU loaded."""
    try:
        return version(package)
    except PackageNotFoundError:
        return None


def fmu_path(model: str) -> Path:
    """Where the FMU of ``model``'s current sources is (or goes) in the cache."""
    return cache.root() / "fmus" / source_hash(model)[:16] / f"{model}.fmu"


def is_stale(model: str) -> bool:
    """Whether the FMU of ``model``'s current sources is missing, or is not the file
    that was built there (:func:`.cache.verified`: then it is removed)."""
    path = fmu_path(model)
    cache.private(path.parent)
    return not cache.verified(path)


def build(model: str) -> Path:
    """Build one FMU (a pythonfmu one in a subprocess) into the cache, and record its digest."""
    out = fmu_path(model)
    cache.private(out.parent)
    if is_c_model(model):
        from .packaging import CompileError, package_c
        try:
            package_c(SOURCES / MODELS[model], out, c_resources(model))
        except CompileError as exc:
            raise BuildError(f"building {model} from fmus/{MODELS[model]} failed:\n{exc}") from None
    else:
        with tempfile.TemporaryDirectory(prefix="teleop_build_") as cwd:  # nothing lands where we were started
            proc = subprocess.run([sys.executable, "-m", "orchestrator.packaging", str(SOURCES / MODELS[model]),
                                   str(out), str(models_package())], cwd=cwd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise BuildError(f"building {model} from fmus/{MODELS[model]} failed:\n{proc.stdout}{proc.stderr}")
    cache.record(out)
    return out


def ensure_built(models=None, force: bool = False) -> list[str]:
    """Build the missing or stale FMUs among ``models`` (default: all); returns those built."""
    built = []
    for m in models or MODELS:
        if force or is_stale(m):
            build(m)
            built.append(m)
    return built


def resolve_model(name: str) -> Path | None:
    """The built FMU of a project model (building it if needed), ``None`` for other names."""
    if name not in MODELS:
        return None
    ensure_built([name])
    return fmu_path(name)
