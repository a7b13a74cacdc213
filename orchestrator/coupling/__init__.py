"""Coupling schemes: in which order the FMUs of a system are stepped and see each
other's values within one communication step.

A step of the master algorithm is a sequence of *stages* (:mod:`orchestrator.algorithm`):
in a stage every FMU gets its connected inputs from the current values, then every
FMU of the stage is stepped, then their outputs are read. A scheme is the rule that
turns a system into its stages; it decides nothing else (time, events and the
variable step are the algorithm's).

Every module of this package defines one :class:`CouplingScheme` named ``SCHEME``;
:data:`SCHEMES` collects them by name, and the scenario schema's ``coupling`` values,
the command line's ``--coupling`` choices and the README's table come from it. A new
scheme is one new module here (and its test and README row).
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

if TYPE_CHECKING:
    from ..scenario import System

#: Stages of one step: lists of instance names, in the order they are stepped.
Stages = list[list[str]]


@dataclass(frozen=True)
class CouplingScheme:
    """A coupling scheme: its scenario name, a one-line summary (the README table and
    ``--help``), and the function that gives a system's stages. The function raises
    :class:`~orchestrator.scenario.ScenarioError` for a system it cannot couple (an
    algebraic loop). Every instance of the system appears in exactly one stage."""

    name: str
    summary: str
    stages: Callable[["System"], Stages]


def _discover() -> dict[str, CouplingScheme]:
    schemes = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        scheme = importlib.import_module(f"{__name__}.{info.name}").SCHEME
        schemes[scheme.name] = scheme
    return schemes


#: Every scheme by name; ``gauss-seidel`` is the default.
SCHEMES: dict[str, CouplingScheme] = _discover()
DEFAULT = "gauss-seidel"


def stages(system: "System") -> Stages:
    """The stages of the system's own scheme (``system.experiment.coupling``)."""
    return SCHEMES[system.experiment.coupling].stages(system)


def markdown_table() -> str:
    """The README's table of the schemes (a test keeps the README equal to it)."""
    rows = ["| `coupling` | what each FMU sees within a step |", "| --- | --- |"]
    rows += [f"| `{s.name}`{' (default)' if s.name == DEFAULT else ''} | {s.summary} |" for s in SCHEMES.values()]
    return "\n".join(rows)
