"""An FMU's variables as the master addresses them, in FMI 2.0 and 3.0 alike.

An FMI 2.0 FMU's variables are its scalar variables, as its model description has them.
An FMI 3.0 FMU's are made to look the same, so that connections, start values, the
recording and the analysis treat both versions with one set of rules:

* **Types.** FMI 3.0's ``Float64`` is called ``Real`` and its ``Int32`` ``Integer``: the
  same values as FMI 2.0's, kept in the same place of the value vector, so an FMI 3.0
  ``Float64`` output feeds an FMI 2.0 ``Real`` input as it is. ``Boolean`` and
  ``Enumeration`` keep their names (an FMI 3.0 Enumeration is got and set as an Int64);
  ``Float32``, ``Int8`` ... ``UInt64``, ``String`` and ``Binary`` keep FMI 3.0's names.
* **Arrays.** A variable with ``<Dimension>`` elements is its elements, ``name[i]`` (one
  dimension) or ``name[i,j]`` (row-major, each index from 1), each with the array's
  value reference and start value; a dimension set by a structural parameter has that
  parameter's value (the scenario's, else its start). A slice ``name[a:b]`` of a
  connection addresses the elements of a one-dimensional array as it does an FMI 2.0
  vector's.

How each type lives in the master's float64 value vector is :func:`storage`'s.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Mapping

import attrs
import numpy as np
from fmpy.model_description import ModelDescription, ModelVariable

#: FMI 3.0 type -> the master's name for it (where FMI 2.0 has the same type).
_SAME_AS_FMI2 = {"Float64": "Real", "Int32": "Integer"}
#: The integer types of FMI 3.0 by the master's name: (least, most) value.
INTEGER_RANGES = {
    "Int8": (-2**7, 2**7 - 1), "UInt8": (0, 2**8 - 1), "Int16": (-2**15, 2**15 - 1), "UInt16": (0, 2**16 - 1),
    "Integer": (-2**31, 2**31 - 1), "UInt32": (0, 2**32 - 1), "Int64": (-2**63, 2**63 - 1), "UInt64": (0, 2**64 - 1)}
#: The number types the value vector holds, by the master's names.
NUMBER_TYPES = ("Real", "Float32", *INTEGER_RANGES, "Enumeration", "Boolean")
#: The 64-bit integer types: their values are kept in the value vector as their own 8
#: bytes (a float64 cannot hold every 64-bit integer), never converted.
RAW_TYPES = {"Int64": "int64", "UInt64": "uint64"}
#: The numpy dtype of each number type's values.
DTYPES = {"Real": "float64", "Float32": "float32", "Int8": "int8", "UInt8": "uint8", "Int16": "int16",
          "UInt16": "uint16", "Integer": "int32", "UInt32": "uint32", "Int64": "int64", "UInt64": "uint64",
          "Enumeration": "int64", "Boolean": "bool"}


@dataclass(frozen=True)
class Element:
    """An element of an FMI 3.0 array: the array's name, the element's place in it
    (row-major, from 0) and the array's size (elements)."""

    array: str
    index: int
    size: int


def is_fmi3(md: ModelDescription) -> bool:
    """Whether ``md`` is an FMI 3.0 model description."""
    return md.fmiVersion.startswith("3.")


def storage(kind: str) -> str:
    """How a value of the master's type ``kind`` is kept in the float64 value vector:
    ``"value"`` (the number itself, exactly: every Float32 and every integer of 32 bits
    or fewer is a float64) or ``"raw"`` (a 64-bit integer's own 8 bytes, read back by
    viewing the entry as an int64 or uint64)."""
    return "raw" if kind in RAW_TYPES else "value"


def decoded(values: np.ndarray, kind: str) -> np.ndarray:
    """The entries ``values`` (float64, one-dimensional) of a variable of the master's
    type ``kind`` as that type's numbers: a 64-bit integer's from its bytes, the
    others converted (exactly) to their own dtype."""
    if kind in RAW_TYPES:
        return np.ascontiguousarray(values).view(RAW_TYPES[kind])
    return values.astype(DTYPES[kind]) if kind != "Real" else values


def shape(var: ModelVariable, sizes: Mapping[str, int]) -> tuple[int, ...]:
    """The dimensions of the FMI 3.0 array ``var``: fixed, or the value of the
    structural parameter that sets it (``sizes`` by name, else its start)."""
    dims = []
    for d in var.dimensions:
        if d.start is not None:
            dims.append(int(d.start))
        else:
            dims.append(int(sizes.get(d.variable.name, d.variable.start)))
    return tuple(dims)


def _element_name(name: str, index: tuple[int, ...]) -> str:
    return f"{name}[{','.join(str(i + 1) for i in index)}]"


def scalars(md: ModelDescription, sizes: Mapping[str, int] | None = None) -> tuple[dict[str, ModelVariable],
                                                                                  dict[str, Element]]:
    """The variables of ``md`` by the names the master uses, and the array elements
    among them (none for FMI 2.0); ``sizes`` are the structural parameters the scenario
    sets (name -> value)."""
    if not is_fmi3(md):
        return {v.name: v for v in md.modelVariables}, {}
    variables: dict[str, ModelVariable] = {}
    elements: dict[str, Element] = {}
    for var in md.modelVariables:
        kind = _SAME_AS_FMI2.get(var.type, var.type)
        if not var.dimensions:
            variables[var.name] = var if kind == var.type else attrs.evolve(var, type=kind)
            continue
        dims = shape(var, sizes or {})
        size = 1
        for d in dims:
            size *= d
        starts = var.start.split() if isinstance(var.start, str) else None
        for k, index in enumerate(itertools.product(*(range(d) for d in dims))):
            name = _element_name(var.name, index)
            start = starts[k] if starts and k < len(starts) else (starts[0] if starts and len(starts) == 1 else None)
            variables[name] = attrs.evolve(var, name=name, type=kind, start=start, dimensions=[], shape=())
            elements[name] = Element(var.name, k, size)
    return variables, elements


def unsupported(md: ModelDescription) -> str | None:
    """What an FMI 3.0 FMU needs that this master does not give: clocks (a Clock
    variable, or a variable ticked by one), which need Scheduled Execution or event
    iterations driven by clock ticks. ``None`` when it needs none."""
    if not is_fmi3(md):
        return None
    for var in md.modelVariables:
        if var.type == "Clock":
            return f"its variable '{var.name}' is a Clock: clocks are not supported"
        if var.clocks:
            return f"its variable '{var.name}' is clocked: clocks are not supported"
    return None
