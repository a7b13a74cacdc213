"""``jacobi``: one stage with every FMU.

Each FMU sees the others' outputs as they were at ``t_k``: one step of lag on every
connection, like libcosim's fixed-step algorithm, and what the SSP and container
exports of a system do in other tools.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

from . import CouplingScheme, Stages

if TYPE_CHECKING:
    from ..scenario import System


def jacobi_stages(system: "System") -> Stages:
    """One stage holding every instance, in the scenario's order."""
    return [list(system.instances)]


SCHEME = CouplingScheme(
    "jacobi",
    "every FMU sees every other's outputs at t_k (one step of lag on each connection, like libcosim)",
    jacobi_stages)
