"""The items of an FMI 2.0 Enumeration variable: a value by its item name and back.

A scenario, a study, a sweep or an SSP parameter set may give an Enumeration
parameter either the name of one of its type's items (``"jitter_kind": "gamma"``) or
the item's integer value; the master sets the integer (FMI 2.0 sets an Enumeration as
an Integer). A value that is no item of the type is refused, naming every item.
"""
from __future__ import annotations

import json

from fmpy.model_description import ScalarVariable


def items(var: ScalarVariable) -> dict[str, int]:
    """The items of ``var``'s enumeration type, name -> value, in declaration order
    (empty for a variable that declares no type)."""
    return {item.name: int(item.value) for item in (var.declaredType.items if var.declaredType else [])}


def listed(var: ScalarVariable) -> str:
    """``0 none, 1 uniform, ...``: the items of ``var`` for an error message."""
    return ", ".join(f"{value} {name}" for name, value in items(var).items()) or "none declared"


def value_of(var: ScalarVariable, value: str | int) -> int:
    """The integer of the item ``value`` names, or ``value`` itself if it is the value
    of an item; a ValueError naming the items otherwise (also for a bool or a float)."""
    known = items(var)
    if isinstance(value, str):
        if value in known:
            return known[value]
        raise ValueError(f"has no item '{value}' (items: {listed(var)})")
    if isinstance(value, int) and not isinstance(value, bool) and value in known.values():
        return value
    raise ValueError(f"is an Enumeration: give an item's name or value (items: {listed(var)}), got {json.dumps(value)}")


def name_of(var: ScalarVariable, value: int) -> str | None:
    """The name of the item of ``var``'s type with ``value`` (``None``: no such item)."""
    return next((name for name, v in items(var).items() if v == value), None)
