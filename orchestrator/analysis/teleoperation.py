"""The teleoperation preset: an ``analysis`` section of roles (``master`` and ``slave``,
each a ``plant``, a ``controller`` and a ``channel``; an ``operator``; an
``environment``) expanded to declarations (:mod:`.declarations`), and reported in the
layout its metrics.json, tables and figures have always had.

The roles expand to, per side ``s`` with plant ``P`` and controller ``C``:

* tracking ``s``: error ``C.e[*]``, follower ``P.q[*]``, rate ``P.dq[*]``;
* effort ``s``: ``C.tau[*]``;
* states ``s.omega_hat``, ``s.W_norm``: where ``C`` has them (an output that is not constant);
* ports ``master_controller``, ``slave_controller``: ``C.tau[*]`` on ``P.q[*]``;
  ``operator``: ``F[*]`` of the operator on the master tip, ``environment``: of the
  environment on the slave tip (planar tips of the plants' ``l1``, ``l2``);
* block ``communication``: both controller ports, each with its controller's nominal
  gravity model as the field (``z_nom[4]``, ``z_nom[5]``, ``g``, when it has
  ``z_nom[1..5]`` and ``g``);
* contact ``wall``: the environment port, when its ``wall`` is on, against its ``n[1..2]``
  and ``c``, the slave tip from the Environment's own link lengths; the operator port
  for the push and the master's depth;
* events: the operator's force pulses (``start[i]``, ``end[i]``).

The preset is a layer over the generic analysis: nothing in the core knows these roles.
"""
from __future__ import annotations

from pathlib import Path
from typing import Any, Collection, Mapping, Sequence

import numpy as np

from .declarations import BlockPort, Contact, Declarations, DeclarationError, Field, Port, Position, Tracking
from .report import Report

SIDES = ("master", "slave")
JOINTS = (1, 2)
#: The adaptive estimates read from a controller that has them.
ADAPTIVE = ("omega_hat", "W_norm")
#: The outputs the preset reads from each role.
NEEDS = {"controller": ("e[1]", "e[2]", "tau[1]", "tau[2]"), "plant": ("q[1]", "q[2]", "dq[1]", "dq[2]"),
         "channel": ("delay",), "operator": ("F[1]", "F[2]"), "environment": ("F[1]", "F[2]")}
#: The study signals, per side (``master.e[1]`` ...).
SERIES = [(side, signal, j) for side in SIDES for signal in ("e", "tau") for j in JOINTS]


def is_preset(section: Mapping) -> bool:
    """Whether an analysis section is written in the preset's roles."""
    return "master" in section or "slave" in section


def operator_windows(operator: Any) -> list[tuple[float, float]]:
    """The force windows ``[start, end)`` (s) of an operator instance's active pulses."""
    windows = []
    i = 1
    while f"start[{i}]" in operator.variables:
        a, b = float(operator.value(f"start[{i}]")), float(operator.value(f"end[{i}]"))
        if b > a:
            windows.append((a, b))
        i += 1
    return sorted(windows)


def _check_roles(section: Mapping, instances: Mapping[str, Any]) -> None:
    for side in SIDES:
        if side not in section:
            raise DeclarationError("$.analysis", f"the teleoperation roles need a '{side}' side")
    roles = [(f"$.analysis.{side}.{role}", name) for side in SIDES for role, name in section[side].items()]
    roles += [(f"$.analysis.{role}", section[role]) for role in ("operator", "environment") if role in section]
    for path, name in roles:
        if name not in instances:
            raise DeclarationError(path, f"unknown instance '{name}'")
        role, variables = path.rsplit(".", 1)[1], instances[name].variables
        missing = [v for v in NEEDS[role] if v not in variables or variables[v].causality != "output"]
        if role == "plant" and ("operator" in section or "environment" in section):
            missing += [v for v in ("l1", "l2") if v not in variables]  # its tip, for the ports' energy
        if missing:
            raise DeclarationError(path, f"the analysis needs the {role} '{name}' to have "
                                   f"{', '.join(missing)} (outputs; l1, l2 its link lengths)")


def _has_state(controller: Any, name: str) -> bool:
    """Whether the controller has the estimate ``name``: an output that is not constant."""
    var = controller.variables.get(name)
    return var is not None and var.causality == "output" and var.variability != "constant"


def _gravity(controller: Any) -> Field | None:
    """A controller's nominal gravity model (``z_nom[4..5]``, ``g``; None if it has not
    all of ``z_nom[1..5]`` and ``g``)."""
    names = [f"z_nom[{i}]" for i in range(1, 6)]
    if not all(n in controller.variables for n in names + ["g"]):
        return None
    return Field((float(controller.value("z_nom[4]")), float(controller.value("z_nom[5]"))),
                 float(controller.value("g")))


def _tip(q: tuple[str, ...], lengths_of: Any) -> Position:
    """The planar tip at the joint angles ``q`` with the link lengths ``l1``, ``l2`` of ``lengths_of``."""
    return Position(q, (float(lengths_of.value("l1")), float(lengths_of.value("l2"))))


def declare(section: Mapping, instances: Mapping[str, Any]) -> Declarations:
    """The declarations the roles of ``section`` expand to (see the module doc);
    :class:`.declarations.DeclarationError` at the role at fault."""
    _check_roles(section, instances)
    ctrl = {side: section[side]["controller"] for side in SIDES}
    plant = {side: section[side]["plant"] for side in SIDES}

    def signals(inst: str, name: str) -> tuple[str, ...]:
        return tuple(f"{inst}.{name}[{j}]" for j in JOINTS)

    operator, environment = section.get("operator"), section.get("environment")
    try:
        tips = {side: _tip(signals(plant[side], "q"), instances[plant[side]])
                for side in SIDES} if operator or environment else {}
        ports = {}
        if operator:
            ports["operator"] = Port(signals(operator, "F"), tips["master"])
        if environment:
            ports["environment"] = Port(signals(environment, "F"), tips["slave"])
        for side in SIDES:
            ports[f"{side}_controller"] = Port(signals(ctrl[side], "tau"), Position(signals(plant[side], "q")))
        block = tuple(BlockPort(f"{side}_controller", _gravity(instances[ctrl[side]])) for side in SIDES)
        contacts = {}
        env = instances[environment] if environment else None
        if env is not None and "wall" in env.variables and env.value("wall"):
            contacts["wall"] = Contact("environment", (float(env.value("n[1]")), float(env.value("n[2]"))),
                                       float(env.value("c")), "operator" if operator else None,
                                       _tip(signals(plant["slave"], "q"), env))
        events = operator_windows(instances[operator]) if operator else []
    except ValueError as exc:  # a start value the analysis reads, missing or garbled in a model description
        raise DeclarationError("$.analysis", f"the analysis cannot read what it needs: {exc}") from None
    return Declarations(
        windows=tuple(tuple(w) for w in section.get("windows", [])), events=tuple(events),
        quiet=tuple(tuple(w) for w in section["quiet_windows"]) if "quiet_windows" in section else None,
        settle_threshold=section.get("settle_threshold", 0.01),
        tracking={side: Tracking(signals(ctrl[side], "e"), signals(plant[side], "q"), None, signals(plant[side], "dq"))
                  for side in SIDES},
        efforts={side: signals(ctrl[side], "tau") for side in SIDES},
        states={f"{side}.{name}": f"{ctrl[side]}.{name}" for side in SIDES for name in ADAPTIVE
                if _has_state(instances[ctrl[side]], name)},
        ports=ports, blocks={"communication": block}, contacts=contacts, report=TeleoperationReport(section))


class TeleoperationReport(Report):
    """The preset's layout: ``sides`` of joints, ``energy``, ``operator``, ``contact``
    (docs/analysis.md), and the paper's figures."""

    def __init__(self, section: Mapping) -> None:
        self.section = section

    def metrics(self, result: dict) -> dict:
        an = self.section
        out: dict = {"time_span": result["time_span"], "force_windows": result["events"],
                     "quiet_windows": result["quiet_windows"], "late_window": result["late_window"],
                     "settle_threshold": result["settle_threshold"], "sides": {}}
        states = result["states"]
        for side in SIDES:
            tracked, effort = result["tracking"][side], result["efforts"][side]
            joints = {}
            for j in JOINTS:
                tr, ef = tracked[str(j)], effort[str(j)]
                joints[f"joint{j}"] = {
                    "rms_error": tr["rms_error"], "peak_error_in_force_window": tr["peak_error"],
                    "reaching_time": tr["reaching_time"], "settling_time": tr["settling_time"],
                    "settling_time_before_force": tr["settling_time_before_events"],
                    "quiet": {w: {"rms_dq": q["rms_rate"], "peak_to_peak_q": q["peak_to_peak"]}
                              for w, q in tr["quiet"].items()},
                    "rms_torque": ef["rms"], "peak_torque": ef["peak"], "torque_total_variation": ef["total_variation"]}
            # an estimate the controller has not is missing (None), not 0
            state = {name: states.get(f"{side}.{name}", {"final": None, "late_slope": None}) for name in ADAPTIVE}
            out["sides"][side] = {"controller": an[side]["controller"], "joints": joints,
                                  "final_W_norm": state["W_norm"]["final"],
                                  "final_omega_hat": state["omega_hat"]["final"],
                                  "late_slope": {name: state[name]["late_slope"] for name in ADAPTIVE}}
        ports, block = result["ports"], result["blocks"]["communication"]
        out["energy"] = {
            "operator": ports["operator"]["work"] if "operator" in ports else None,
            "environment": ports["environment"]["work"] if "environment" in ports else None,
            "controllers": {side: ports[f"{side}_controller"]["work"] for side in SIDES},
            "block": {"final": block["final"], "min": block["min"], "min_time": block["min_time"],
                      "generated": block["generated"],
                      "gravity_compensation": {side: block["fields"][f"{side}_controller"] for side in SIDES}}}
        if "operator" in ports and "windows" in ports["operator"]:
            out["operator"] = {"windows": {w: {"mean_push": m["mean_effort"], "mean_master_travel": m["mean_travel"]}
                                           for w, m in ports["operator"]["windows"].items()}}
        if "wall" in result["contacts"]:
            out["contact"] = result["contacts"]["wall"]
        return out

    def energy_table(self, columns: list[str], rows: np.ndarray) -> tuple[list[str], np.ndarray]:
        """The block's observer as ``E_obs``, and an operator or environment port the
        system has not as zeros, as energy.csv has always had them."""
        col = {c.replace("E_obs.communication", "E_obs"): k for k, c in enumerate(columns)}
        zero = np.zeros(len(rows))
        names = ["time"] + [f"{n}_{end}" for n in ("E_obs", "operator", "environment", "master_controller",
                                                   "slave_controller") for end in ("min", "max")]
        return names, np.column_stack([rows[:, col[n]] if n in col else zero for n in names])

    def series(self, declared: Declarations) -> dict[str, str]:
        return {f"{side}.{signal}[{j}]": f"{self.section[side]['controller']}.{signal}[{j}]"
                for side, signal, j in SERIES}

    def figure_columns(self, declared: Declarations, outputs: Collection[str]) -> list[str]:
        from .figures import columns

        return columns(self.section, outputs)

    def write_figures(self, out: Path, declared: Declarations, t: np.ndarray, data: np.ndarray,
                      columns: Sequence[str], energy: tuple[list[str], np.ndarray], contacts: Mapping) -> None:
        from . import figures

        figures.write_figures(out, self.section, t, data, columns)
        figures.write_energy_figure(out, *energy)
        if "wall" in contacts:
            figures.write_contact_figure(out, self.section, contacts["wall"], declared.contacts["wall"].position,
                                         t, data, columns)
