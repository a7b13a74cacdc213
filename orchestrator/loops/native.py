"""The native stepping loop: ``native.c``, driven from here (see :mod:`orchestrator.loops`).

The plan's calls become a table of operations (:class:`_Op`, the C ``Op``): each
fill, cast, set, step and get with the address of its FMI function, its component,
value references and buffers, exactly the arguments the reference loop passes. The C
loop runs whole blocks of steps on it and returns with the rows, or at the first
call that failed, which is then raised here as the reference loop raises it.

The library is compiled on first use into the cache's ``native/`` (:mod:`..cache`;
named by the digest of ``native.c`` and the compiler flags, so a change builds a new
one; written atomically, so concurrent processes can build it at once).
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import tempfile
from functools import lru_cache
from pathlib import Path

import numpy as np

from .. import cache
from . import BLOCK, Block, Stepping, pacing
from .reference import step_failed

SOURCE = Path(__file__).with_name("native.c")
#: Where the library goes (None: the cache's ``native/``, looked up at each use).
FOLDER: Path | None = None


def _folder() -> Path:
    return FOLDER if FOLDER is not None else cache.root() / "native"
#: The C loop's operation kinds (``enum`` in native.c).
FILL, CAST_IN, SET, STEP, GET, CAST_OUT, SET3, STEP3, GET3 = range(9)
#: The element types of a cast's typed buffer (``CT_*`` in native.c), by numpy dtype.
CAST_TYPES = {np.dtype(t): k for k, t in enumerate(("int32", "float32", "int8", "uint8", "int16", "uint16", "uint32",
                                                    "int64", "bool"))}
#: What ``teleop_steps`` returns.
GOING, STOPPED, HALTED, FAILED, BEHIND, PAUSED = range(6)


class _Op(ctypes.Structure):
    _fields_ = [("kind", ctypes.c_int32), ("slave", ctypes.c_int32), ("fn", ctypes.c_void_p),
                ("component", ctypes.c_void_p), ("vr", ctypes.c_void_p), ("n", ctypes.c_size_t),
                ("target", ctypes.c_void_p), ("source", ctypes.c_void_p), ("n_values", ctypes.c_size_t),
                ("ctype", ctypes.c_int32)]


class _Loop(ctypes.Structure):
    _fields_ = [("start", ctypes.c_int64), ("stop", ctypes.c_int64), ("step", ctypes.c_int64),
                ("min_step", ctypes.c_int64), ("values", ctypes.c_void_p), ("n_values", ctypes.c_int64),
                ("events", ctypes.c_void_p), ("n_events", ctypes.c_int64), ("ops", ctypes.c_void_p),
                ("n_ops", ctypes.c_int64), ("halt", ctypes.c_void_p), ("pause_at", ctypes.c_void_p),
                ("profile", ctypes.c_void_p),
                ("pace", ctypes.c_void_p),
                ("ticks", ctypes.c_int64), ("steps", ctypes.c_int64), ("failed_op", ctypes.c_int64),
                ("status", ctypes.c_int32), ("failed_time", ctypes.c_double), ("failed_h", ctypes.c_double)]


def _digest() -> str:
    from .. import packaging  # the compiler flags live there

    h = hashlib.sha256(SOURCE.read_bytes())
    h.update(Path(packaging.__file__).read_bytes())
    return h.hexdigest()[:16]


def library_path() -> Path:
    """Where the library of the current ``native.c`` is (or will be) built."""
    return _folder() / f"teleop_loop_{_digest()}.so"


#: The library's functions: name, argument types, result type (None: as ctypes has it).
_SYMBOLS = [
    ("teleop_steps", [ctypes.POINTER(_Loop), ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int64, ctypes.c_double,
                      ctypes.POINTER(ctypes.c_int64)], ctypes.c_int),
    ("teleop_at_or_after", [ctypes.c_double, ctypes.POINTER(ctypes.c_int64)], ctypes.c_int),
    ("teleop_noop_transfer", [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p], None),
    ("teleop_noop_step", [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int], None),
]


@lru_cache(maxsize=None)
def _library() -> ctypes.CDLL:
    """The loaded library, compiled first if it is not built yet
    (:class:`~orchestrator.packaging.CompileError` when it cannot be)."""
    from ..packaging import compile_shared

    path = library_path()
    cache.private(path.parent)
    if not cache.verified(path):
        fd, tmp = tempfile.mkstemp(prefix=".teleop_loop_", suffix=".so", dir=_folder())
        os.close(fd)
        try:
            compile_shared(SOURCE, Path(tmp), [])
            os.replace(tmp, path)
        finally:
            Path(tmp).unlink(missing_ok=True)
        cache.record(path)
    lib = ctypes.CDLL(str(path))
    for name, argtypes, restype in _SYMBOLS:
        try:
            function = getattr(lib, name)
        except AttributeError:  # a library of that name and digest, but not this loop's
            raise OSError(f"{path} has no symbol {name}: it is not the stepping loop of this native.c") from None
        function.argtypes = argtypes
        if restype is not None:
            function.restype = restype
    return lib


def ensure_built(force: bool = False) -> Path:
    """Compile the library if it is missing (or, with ``force``, again) and load it; its
    path (:class:`~orchestrator.packaging.CompileError` when it cannot be built)."""
    if force:
        library_path().unlink(missing_ok=True)
        _library.cache_clear()
    _library()
    return library_path()


def unavailable() -> str | None:
    """Why the native loop cannot run here (no compiler, a failed compile), or ``None``."""
    from ..packaging import CompileError

    try:
        _library()
    except (CompileError, OSError) as exc:
        return str(exc)
    return None


def at_or_after(seconds: float) -> int | None:
    """The C loop's :func:`~teleopmodels.timebase.ticks_at_or_after` (for the tests)."""
    out = ctypes.c_int64()
    return out.value if _library().teleop_at_or_after(seconds, ctypes.byref(out)) else None


def no_ops() -> tuple | None:
    """C functions shaped like ``fmi2SetReal`` (any transfer) and ``fmi2DoStep`` that do
    nothing and return fmi2OK, or ``None`` without the library."""
    if unavailable() is not None:
        return None
    lib = _library()
    return lib.teleop_noop_transfer, lib.teleop_noop_step


def _address(pointer) -> int:
    return ctypes.cast(pointer, ctypes.c_void_p).value


def _ops(plan) -> tuple[ctypes.Array, list[tuple], list[str]]:
    """The operation table of ``plan``; per operation, what a failure of it raises
    (``(kind, slave, call name)``); and the instance names by slave index."""
    ops, who, names = [], [], []

    def index(slave) -> int:
        if slave.name not in names:
            names.append(slave.name)
        return names.index(slave.name)

    for _, fills, casts_in, sets, steps, gets, casts_out in plan:
        for buf, idx in fills:
            ops.append(_Op(FILL, -1, None, None, None, len(idx), buf.ctypes.data, idx.ctypes.data))
            who.append((FILL, None, ""))
        for dst, src in casts_in:
            ops.append(_Op(CAST_IN, -1, None, None, None, len(dst), dst.ctypes.data, src.ctypes.data,
                           ctype=CAST_TYPES[dst.dtype]))
            who.append((CAST_IN, None, ""))
        for fn, (comp, vr, n, buf, *n_values), name, slave in sets:  # FMI 3.0: the number of values too
            ops.append(_Op(SET3 if n_values else SET, index(slave), _address(fn), comp, ctypes.addressof(vr), n,
                           _address(buf), None, *n_values))
            who.append((SET, slave, name))
        for fn, comp, slave in steps:
            if getattr(fn, "__self__", None) is slave:  # an FMI 3.0 step (not a dry run's C no-op)
                do_step, flags = slave.step_function()
                ops.append(_Op(STEP3, index(slave), _address(do_step), comp, None, 0, ctypes.addressof(flags), None))
            else:
                ops.append(_Op(STEP, index(slave), _address(fn), comp, None, 0, None, None))
            who.append((STEP, slave, "step"))
        for fn, (comp, vr, n, buf, *n_values), name, slave in gets:
            ops.append(_Op(GET3 if n_values else GET, index(slave), _address(fn), comp, ctypes.addressof(vr), n,
                           _address(buf), None, *n_values))
            who.append((GET, slave, name))
        for dst, src in casts_out:
            ops.append(_Op(CAST_OUT, -1, None, None, None, len(dst), dst.ctypes.data, src.ctypes.data,
                           ctype=CAST_TYPES[src.dtype]))
            who.append((CAST_OUT, None, ""))
    return (_Op * len(ops))(*ops), who, names


def run(plan, values: np.ndarray, s: Stepping, block: Block, profile: dict | None) -> None:
    """Step ``plan`` in C from ``s.ticks`` (see the module doc); ``profile`` gathers the
    seconds inside each instance's FMI calls when given."""
    lib = _library()
    ops, who, names = _ops(plan)
    events = np.array(s.events, dtype=np.intp)
    spent = (ctypes.c_double * max(len(names), 1))() if profile is not None else None
    loop = _Loop(start=s.start, stop=s.stop, step=s.step, min_step=s.min_step, values=values.ctypes.data,
                 n_values=len(values), events=events.ctypes.data, n_events=len(events), ops=ctypes.addressof(ops),
                 n_ops=len(ops), halt=ctypes.addressof(s.halt), pause_at=ctypes.addressof(s.pause_at), profile=ctypes.addressof(spent) if spent else None,
                 pace=ctypes.addressof(s.pace) if s.pace is not None else None, ticks=s.ticks, steps=s.steps)
    done = ctypes.c_int64()
    rows, ticks = block.rows.ctypes.data, block.ticks.ctypes.data
    try:
        while True:
            state = lib.teleop_steps(ctypes.byref(loop), ticks, rows, BLOCK, s.handover, ctypes.byref(done))
            s.ticks, s.steps = loop.ticks, loop.steps
            block.deliver(done.value)
            if state == FAILED:
                kind, slave, name = who[loop.failed_op]
                if kind == STEP:
                    step_failed(slave, loop.status, loop.failed_time, loop.failed_h)
                slave.fail(name, loop.status, loop.failed_time)
            if state == BEHIND:
                raise pacing.behind(s.pace)
            if state != GOING:
                return
    finally:
        if spent is not None:
            for k, name in enumerate(names):
                profile[name] = profile.get(name, 0.0) + spent[k]
