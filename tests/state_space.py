"""Build StateSpace FMUs (``tests/fmus/state_space.c``): linear models ``x' = A x + B u``,
``y = C x + D u`` standing in for models exported by another tool, and the system the
tests make of them: a leader of three harmonic oscillators, a follower of three carts
and a PD law between them, none of it this project's.
"""
from __future__ import annotations

import shutil
import zlib
from pathlib import Path

import numpy as np

from orchestrator.packaging import package_c
from probe import UNSUPPORTED, model_structure

SOURCE = Path(__file__).with_name("fmus") / "state_space.c"
MAX = 9
BASE = {"A": 0, "B": MAX * MAX, "C": 2 * MAX * MAX, "D": 3 * MAX * MAX, "x0": 4 * MAX * MAX,
        "u": 4 * MAX * MAX + MAX, "y": 4 * MAX * MAX + 2 * MAX}


def build_state_space(folder: Path, identifier: str, a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray,
                      x0: np.ndarray) -> Path:
    """Compile ``folder/<identifier>.fmu`` with these matrices as its start values
    (every element a parameter ``A[i,j]``, ... , ``x0[i]``; inputs ``u[j]``, outputs ``y[i]``,
    each output depending on the inputs where ``D`` has a non-zero in its row)."""
    nx, nu, ny = a.shape[0], b.shape[1], c.shape[0]
    rows, defaults, index = [], [], 0
    outputs, inputs = [], []

    def variable(name: str, vr: int, causality: str, start: float | None) -> None:
        nonlocal index
        index += 1
        if causality == "parameter":
            attrs, real = 'causality="parameter" variability="fixed" initial="exact"', f'<Real start="{start!r}"/>'
            defaults.append(f"{{{vr}, {start!r}}}")
        elif causality == "input":
            attrs, real = 'causality="input" variability="continuous"', '<Real start="0.0"/>'
            inputs.append(index)
        else:
            attrs, real = 'causality="output" variability="continuous"', "<Real/>"
            outputs.append(index)
        rows.append(f'    <ScalarVariable name="{name}" valueReference="{vr}" {attrs}>{real}</ScalarVariable>')

    for name, m in (("A", a), ("B", b), ("C", c), ("D", d)):
        for i in range(m.shape[0]):
            for j in range(m.shape[1]):
                variable(f"{name}[{i + 1},{j + 1}]", BASE[name] + i * MAX + j, "parameter", float(m[i, j]))
    for i in range(nx):
        variable(f"x0[{i + 1}]", BASE["x0"] + i, "parameter", float(x0[i]))
    for j in range(nu):
        variable(f"u[{j + 1}]", BASE["u"] + j, "input", None)
    for i in range(ny):
        variable(f"y[{i + 1}]", BASE["y"] + i, "output", None)
    unknowns = "\n".join(
        f'      <Unknown index="{k}" dependencies="{" ".join(str(inputs[j]) for j in range(nu) if d[i, j] != 0)}"/>'
        for i, k in enumerate(outputs))
    xml = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="{identifier}" guid="{{5a1e0c3d-0000-4000-8000-{zlib.crc32(identifier.encode()):012d}}}"
  generationTool="teleop-cosim tests" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{identifier}" canHandleVariableCommunicationStepSize="true"
    canNotUseMemoryManagementFunctions="true"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
{model_structure(unknowns, chr(10).join(f'      <Unknown index="{k}"/>' for k in outputs))}
</fmiModelDescription>
"""
    src = folder / f"src_{identifier}"
    src.mkdir(parents=True, exist_ok=True)
    shutil.copy(SOURCE, src / f"{identifier}.c")
    shutil.copy(SOURCE.with_name(UNSUPPORTED), src / UNSUPPORTED)
    (src / f"{identifier}.xml").write_text(xml)
    (src / "state_space_defaults.h").write_text(
        f"#define NX {nx}\n#define NU {nu}\n#define NY {ny}\n"
        f"static const struct {{ int vr; double start; }} DEFAULTS[] = {{{', '.join(defaults)}}};\n")
    out = folder / f"{identifier}.fmu"
    package_c(src / f"{identifier}.c", out)
    return out


#: The leader's oscillators: angular frequency (rad/s) and amplitude (m) per axis.
OMEGA, AMPLITUDE = (2.0, 3.0, 5.0), (0.1, 0.05, 0.02)
#: The carts: mass (kg) and viscous friction (N s/m).
MASS, FRICTION = 2.0, 0.5


def leader(folder: Path) -> Path:
    """Three undamped oscillators ``x_k = AMPLITUDE_k cos(OMEGA_k t)``; outputs the three positions."""
    a = np.zeros((6, 6))
    for k, w in enumerate(OMEGA):
        a[k, 3 + k], a[3 + k, k] = 1.0, -w * w
    x0 = np.concatenate((AMPLITUDE, np.zeros(3)))
    return build_state_space(folder, "Leader", a, np.zeros((6, 1)), np.eye(3, 6), np.zeros((3, 1)), x0)


def carts(folder: Path) -> Path:
    """Three carts ``m x'' = u - b x'`` at rest at 0; outputs positions then velocities."""
    a = np.zeros((6, 6))
    a[:3, 3:] = np.eye(3)
    a[3:, 3:] = -FRICTION / MASS * np.eye(3)
    b = np.vstack((np.zeros((3, 3)), np.eye(3) / MASS))
    return build_state_space(folder, "Carts", a, b, np.eye(6), np.zeros((6, 3)), np.zeros(6))


def pd_law(folder: Path, kp: float = 100.0, kd: float = 20.0) -> Path:
    """``u = kp (x_leader - x) - kd v``; inputs the leader's positions, the carts' positions, their velocities."""
    d = np.hstack((kp * np.eye(3), -kp * np.eye(3), -kd * np.eye(3)))
    return build_state_space(folder, "PdLaw", np.zeros((1, 1)), np.zeros((1, 9)), np.zeros((3, 1)), d, np.zeros(1))


def scenario(fmus: dict[str, Path], stop: float = 6.0) -> dict:
    """The leader-follower system with its declared analysis (paths to the three FMUs)."""
    connections = [["leader.y[1:3]", "pd.u[1:3]"], ["follower.y[1:6]", "pd.u[4:9]"], ["pd.y[1:3]", "follower.u[1:3]"]]
    positions = [f"follower.y[{k}]" for k in (1, 2, 3)]
    return {
        "description": "three carts following three oscillators through a PD law: models of another tool",
        "instances": {"leader": {"fmu": str(fmus["leader"])}, "follower": {"fmu": str(fmus["carts"])},
                      "pd": {"fmu": str(fmus["pd"])}},
        "connections": connections,
        "experiment": {"start": 0.0, "stop": stop, "step": 0.001},
        "analysis": {
            "windows": [[3.0, stop]],
            "tracking": {"carts": {"follower": positions, "leader": "leader.y[*]",
                                   "rate": [f"follower.y[{k}]" for k in (4, 5, 6)]}},
            "efforts": {"pd": "pd.y[*]"},
            "ports": {"pd": {"effort": "pd.y[*]", "position": positions}},
            "blocks": {"controller": {"ports": ["pd"]}},
        },
    }
