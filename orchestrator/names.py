"""The rule for a name that becomes a folder in a results tree (a study's variants,
hand-written or joined from sweep levels), checked before anything runs.

A name is a folder name of its own: letters, digits and ``_ . + -``, at most
:data:`LONGEST` characters, not ``.`` or ``..`` nor hidden (a leading ``.``), and not
the name of something the study writes beside its variants' folders (its dataset, its
tables and figures): otherwise a variant's files would land outside its folder, or
overwrite the study's own.
"""
from __future__ import annotations

import re
from typing import Iterable

#: The longest name, in characters: a folder name may have 255 bytes, and a study's
#: dataset names its parts ``variant=<name>``.
LONGEST = 120
_CHARACTERS = re.compile(r"[A-Za-z0-9_.+-]+")
#: The endings of the files a study writes beside its variants' folders.
WRITTEN = (".csv", ".md", ".parquet", ".png", ".json", ".log", ".txt", ".mat")


def problem(name: str, reserved: Iterable[str] = ()) -> str | None:
    """What is wrong with ``name`` as a folder of a results tree (``None``: nothing);
    ``reserved`` are further names the tree uses."""
    if not name:
        return "is empty"
    if len(name) > LONGEST:
        return f"has {len(name)} characters; a name has at most {LONGEST}"
    if not _CHARACTERS.fullmatch(name):
        return "may hold only letters, digits and _ . + -"
    if name.startswith("."):
        return "may not be '.' or '..' or start with '.'"
    if name in set(reserved) or name.lower().endswith(WRITTEN):
        return "is the name of something the study writes beside its variants"
    return None
