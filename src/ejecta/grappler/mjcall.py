"""MuJoCo from compiled code: ``mj_step`` and the step's contacts and constraints, read in numba.

The controller's period is a few microseconds of arithmetic around ``mj_step``; from Python,
each period also pays the call into MuJoCo, the views of the arena arrays (contacts and
constraint forces move every step) and the numba dispatch of the kernels, ~30 us a period
against ~120 us of physics (issue 14, item 5).
:func:`ejecta.grappler.kernels.period_stretch_t` instead runs whole stretches of periods (the
deployment, the hold) in one compiled call: it calls MuJoCo's C ``mj_step`` through its
address and reads the arena through the ``mjData`` layout.

The layout is not written here by hand: :func:`layout` builds ``ctypes`` structures from the
declarations MuJoCo ships with its bindings (:mod:`mujoco.introspect`) and checks them, on a
live ``MjData``, against the bindings' own views (the arena pointers, ``ncon``, ``nefc``, the
time, and the contact fields' offsets and stride). If any check fails - a MuJoCo whose
declarations and library disagree - :func:`layout` returns None and the controller keeps its
Python loop, which computes the same thing (``tests/grappler/test_grappler_compiled_loop.py``
holds the two bit-identical).

Caveat: MuJoCo reports errors by calling a handler the bindings install, which raises a
Python exception; inside a compiled stretch there is no Python frame to raise into. The
controller's scenes do not produce MuJoCo errors (warnings are counted in ``MjData.warning``,
which the stretch does not need), but a scene that did would abort the process.
"""

from __future__ import annotations

import ctypes
import os
from functools import cache, lru_cache
from typing import Any, NamedTuple

import mujoco
import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

_VALUE_TYPES = {
    "int": ctypes.c_int,
    "mjtBool": ctypes.c_ubyte,
    "mjtByte": ctypes.c_ubyte,
    "mjtNum": ctypes.c_double,
    "mjtSize": ctypes.c_int64,
    "size_t": ctypes.c_size_t,
    "uint64_t": ctypes.c_uint64,
    "uintptr_t": ctypes.c_size_t,
    "float": ctypes.c_float,
}


class Layout(NamedTuple):
    """Addresses and byte offsets the compiled loops read.

    ``mj_step`` : address of MuJoCo's ``mj_step``.  ``time``, ``ncon``, ``nefc``,
    ``contact``, ``efc_type``, ``efc_id``, ``efc_force`` : offsets in ``mjData`` (the last four
    hold pointers).  ``con_size`` : ``sizeof(mjContact)``.  ``con_geom``, ``con_efc`` :
    offsets in ``mjContact``.
    """

    mj_step: int
    time: int
    ncon: int
    nefc: int
    contact: int
    efc_type: int
    efc_id: int
    efc_force: int
    con_size: int
    con_geom: int
    con_efc: int


def _ctype(t: object) -> type:
    from mujoco.introspect import ast_nodes

    if isinstance(t, ast_nodes.PointerType):
        return ctypes.c_void_p
    if isinstance(t, ast_nodes.ArrayType):
        c = _ctype(t.inner_type)
        for extent in reversed(t.extents):
            c = c * extent
        return c
    if isinstance(t, ast_nodes.ValueType):
        return _VALUE_TYPES[t.name] if t.name in _VALUE_TYPES else _struct(t.name)
    raise TypeError(f"unsupported MuJoCo field type {t!r}")


@cache
def _struct(name: str) -> type:
    from mujoco.introspect import structs

    fields = [(f.name, _ctype(f.type)) for f in structs.STRUCTS[name].fields]
    return type(name, (ctypes.Structure,), {"_fields_": fields})


@lru_cache(maxsize=1)
def _library_step() -> int:
    path = os.path.join(os.path.dirname(mujoco.__file__), f"libmujoco.so.{mujoco.__version__}")
    lib = ctypes.CDLL(path)  # the library the bindings already loaded: the same handle
    return int(ctypes.cast(lib.mj_step, ctypes.c_void_p).value or 0)


def layout(d: mujoco.MjData) -> Layout | None:
    """The :class:`Layout`, checked on ``d`` (which must hold at least one contact), or None.

    None when MuJoCo's library cannot be opened, its declarations cannot be read, or any
    offset disagrees with the bindings' views of ``d``.
    """
    if d.ncon == 0 or d.nefc == 0:
        raise ValueError("layout check needs an MjData with contacts (d.ncon > 0)")
    try:
        data_t, con_t = _struct("mjData"), _struct("mjContact")
        step = _library_step()
    except (OSError, KeyError, TypeError, AttributeError):
        return None
    lay = Layout(
        step,
        data_t.time.offset,
        data_t.ncon.offset,
        data_t.nefc.offset,
        data_t.contact.offset,
        data_t.efc_type.offset,
        data_t.efc_id.offset,
        data_t.efc_force.offset,
        ctypes.sizeof(con_t),
        con_t.geom.offset,
        con_t.efc_address.offset,
    )
    raw = data_t.from_address(d._address)
    con = d.contact
    base = con.dist.ctypes.data
    checks = (
        step != 0,
        raw.time == d.time,
        raw.ncon == d.ncon,
        raw.nefc == d.nefc,
        raw.contact == base,
        raw.efc_type == d.efc_type.ctypes.data,
        raw.efc_id == d.efc_id.ctypes.data,
        raw.efc_force == d.efc_force.ctypes.data,
        con.geom.strides[0] == lay.con_size,
        con.geom.ctypes.data - base == lay.con_geom,
        con.efc_address.ctypes.data - base == lay.con_efc,
    )
    return lay if all(checks) else None


def step_seconds(d: mujoco.MjData) -> float:
    """Wall time [s] MuJoCo's ``mj_step`` has taken on ``d``, by MuJoCo's own step timer
    (``mjTIMER_STEP``; it counts steps taken from Python and from compiled code alike)."""
    return float(d.timer[int(mujoco.mjtTimer.mjTIMER_STEP)].duration)


# ------------------------------------------------------------------ compiled-side access
_I8P = ir.IntType(8).as_pointer()


@intrinsic
def call_step(typingctx: Any, fn: Any, m: Any, d: Any) -> Any:
    """Call ``mj_step(m, d)`` through the function address ``fn`` (all three intp)."""
    sig = types.void(types.intp, types.intp, types.intp)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        fnty = ir.FunctionType(ir.VoidType(), [_I8P, _I8P])
        fptr = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(fptr, [builder.inttoptr(args[1], _I8P), builder.inttoptr(args[2], _I8P)])
        return context.get_dummy_value()

    return sig, codegen


def _loader(nbtype: types.Type) -> Any:
    @intrinsic
    def load(typingctx: Any, addr: Any) -> Any:
        sig = nbtype(types.intp)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            ptr = builder.inttoptr(args[0], context.get_value_type(nbtype).as_pointer())
            return builder.load(ptr)

        return sig, codegen

    return load


#: Load an int32 / int64 / float64 from an address (intp).
load_i32 = _loader(types.int32)
load_i64 = _loader(types.int64)
load_f64 = _loader(types.float64)


@numba.njit(cache=True)
def step_counts(lay: Layout, d: int) -> tuple[int, int]:  # pragma: no cover - compiled
    """(ncon, nefc) of the last step of the ``mjData`` at address ``d``."""
    return load_i32(d + lay.ncon), load_i32(d + lay.nefc)


@numba.njit(cache=True)
def data_time(lay: Layout, d: int) -> float:  # pragma: no cover - compiled
    """``mjData.time`` [s] of the ``mjData`` at address ``d``."""
    return load_f64(d + lay.time)


@numba.njit(cache=True)
def read_step(
    lay: Layout,
    d: int,
    efc_type: np.ndarray,
    efc_id: np.ndarray,
    efc_force: np.ndarray,
    con_geom: np.ndarray,
    con_efc: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Copy the step's constraint rows (type, id, force) and contacts (geoms, first row) into
    arrays that hold at least :func:`step_counts` of them."""
    ncon, nefc = step_counts(lay, d)
    p_type = load_i64(d + lay.efc_type)
    p_id = load_i64(d + lay.efc_id)
    p_force = load_i64(d + lay.efc_force)
    for i in range(nefc):
        efc_type[i] = load_i32(p_type + 4 * i)
        efc_id[i] = load_i32(p_id + 4 * i)
        efc_force[i] = load_f64(p_force + 8 * i)
    p_con = load_i64(d + lay.contact)
    for k in range(ncon):
        c = p_con + k * lay.con_size
        con_geom[k, 0] = load_i32(c + lay.con_geom)
        con_geom[k, 1] = load_i32(c + lay.con_geom + 4)
        con_efc[k] = load_i32(c + lay.con_efc)


class Scratch(NamedTuple):
    """Arrays a compiled stretch copies each step's constraint rows and contacts into."""

    efc_type: np.ndarray
    efc_id: np.ndarray
    efc_force: np.ndarray
    con_geom: np.ndarray
    con_efc: np.ndarray


def scratch(n_con: int = 256, n_efc: int = 2048) -> Scratch:
    """Empty :class:`Scratch` for ``n_con`` contacts and ``n_efc`` constraint rows (a stretch
    grows its own copy when a step has more)."""
    i4 = np.int32
    return Scratch(
        np.zeros(n_efc, i4),
        np.zeros(n_efc, i4),
        np.zeros(n_efc),
        np.zeros((n_con, 2), i4),
        np.zeros(n_con, i4),
    )


@lru_cache(maxsize=1)
def process_layout() -> Layout | None:
    """:func:`layout`, checked once per process on a probe scene with one contact."""
    probe = mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><geom type="plane" size="1 1 0.1"/><body pos="0 0 0.05">'
        '<freejoint/><geom type="sphere" size="0.1"/></body></worldbody></mujoco>'
    )
    d = mujoco.MjData(probe)
    mujoco.mj_forward(probe, d)
    return layout(d)
