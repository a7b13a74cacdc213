"""``gauss-seidel``: FMUs without direct feedthrough first, then the others in order.

The first stage holds the FMUs without direct feedthrough (``ModelStructure`` says
none of their outputs depends on an input: arms, channels, operator); they see every
input as it was at ``t_k``. Then each FMU with direct feedthrough (controllers,
environment) is a stage of its own, in topological order of the connections among
them, and sees the values at ``t_{k+1}``: a controller reads its plant's outputs of
the same instant, and the plant holds that torque over the next step. A cycle among
feedthrough FMUs, a feedthrough FMU feeding itself included, is an algebraic loop and
is rejected.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from . import CouplingScheme, Stages

if TYPE_CHECKING:
    from ..scenario import System


def gauss_seidel_stages(system: "System") -> Stages:
    """The stages described in the module doc."""
    from ..scenario import ScenarioError

    names = list(system.instances)
    first = [n for n in names if not system.instances[n].feedthrough]
    rest = [n for n in names if system.instances[n].feedthrough]
    for c in system.connections:
        if c.source == c.destination and c.source in rest:
            raise ScenarioError(system.file, "$.connections",
                                f"algebraic loop: direct-feedthrough FMU '{c.source}' feeds its own input {c.input}")
    deps = {n: {c.source for c in system.connections if c.destination == n and c.source in rest}
            for n in rest}
    stages: Stages = [first] if first else []
    while deps:
        ready = [n for n in rest if n in deps and not deps[n]]
        if not ready:
            loop = " -> ".join(sorted(deps))
            raise ScenarioError(system.file, "$.connections",
                                f"algebraic loop among direct-feedthrough FMUs: {loop}")
        for n in ready:
            stages.append([n])
            del deps[n]
            for d in deps.values():
                d.discard(n)
    return stages


SCHEME = CouplingScheme(
    "gauss-seidel",
    "FMUs without direct feedthrough (plants, channels, operator) see the values at t_k; each feedthrough FMU "
    "(controller, environment) then sees the values at t_k+1 of the FMUs it reads, in topological order",
    gauss_seidel_stages)
