"""The numba ``cfunc`` of the native control callback (the fallback of :mod:`sim.native` where the C library,
``sim/_native.c``, is not built): the same code, imported only when used, since numba's import and the loading
of the cached cfunc cost ~0.45 s of CPU a process (``iaco-dwa run carton_room --quiet``: 1.44 s against the C
build's 0.97 s user CPU, medians of 5).

The slot table's address reaches the cached ``cfunc`` through a linker symbol (``llvmlite.binding.add_symbol``),
so the compiled code can be cached on disk and the table still be this process's. It reads ``ncon``,
``contact`` and ``time`` from the ``mjData`` struct at the offsets of MuJoCo 4.0.1's ``mjdata.h``
(:data:`sim.native.LAYOUT`, checked by :func:`sim.native.layout_problem` before it is used).
"""

from __future__ import annotations

from typing import Any

import llvmlite.binding as llvm
from llvmlite import ir
from numba import cfunc, njit, types
from numba.extending import intrinsic

from sim.native import (
    _TABLE,
    ACT,
    ACTIVE,
    CALLS,
    CAPACITY,
    CHECK,
    CHECKING,
    CTRL,
    DATA,
    DOF,
    DT,
    FOUND,
    FOUND_TIME,
    HAS_LAST,
    HI,
    INTEGRAL,
    KD,
    KI,
    KIND,
    KP,
    LAST,
    LAYOUT,
    LO,
    NGEOM,
    PENDING,
    PID,
    QVEL,
    TARGET,
    WORDS,
)

__all__ = ["CALLBACK"]

_NCON, _TIME, _CONTACT = LAYOUT.ncon, LAYOUT.time, LAYOUT.contact
_CSIZE, _CGEOM = LAYOUT.contact_size, LAYOUT.contact_geom
_SYMBOL = "iaco_dwa_sim_native_slots_v1"
llvm.add_symbol(_SYMBOL, _TABLE.ctypes.data)  # before the cfunc is compiled or loaded from its cache


# -- raw memory access for the callback (LLVM loads and stores at an integer address)
def _intrinsic(fn: Any) -> Any:
    """``numba.extending.intrinsic`` (typed ``Any``: its call signature is the typing function's, not the call's)."""
    return intrinsic(fn)


def _pointer(builder: Any, addr: Any, ty: Any) -> Any:
    return builder.inttoptr(addr, ty.as_pointer())


@_intrinsic
def _table(typingctx: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        gv = builder.module.globals.get(_SYMBOL)
        if gv is None:
            gv = ir.GlobalVariable(builder.module, ir.IntType(64), name=_SYMBOL)
            gv.linkage = "external"
        return builder.ptrtoint(gv, ir.IntType(64))

    return types.int64(), codegen


@_intrinsic
def _ld_f64(typingctx: Any, addr: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.load(_pointer(builder, args[0], ir.DoubleType()))

    return types.float64(types.int64), codegen


@_intrinsic
def _st_f64(typingctx: Any, addr: Any, value: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        builder.store(args[1], _pointer(builder, args[0], ir.DoubleType()))
        return context.get_dummy_value()

    return types.none(types.int64, types.float64), codegen


@_intrinsic
def _ld_i64(typingctx: Any, addr: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.load(_pointer(builder, args[0], ir.IntType(64)))

    return types.int64(types.int64), codegen


@_intrinsic
def _st_i64(typingctx: Any, addr: Any, value: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        builder.store(args[1], _pointer(builder, args[0], ir.IntType(64)))
        return context.get_dummy_value()

    return types.none(types.int64, types.int64), codegen


@_intrinsic
def _ld_i32(typingctx: Any, addr: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.sext(builder.load(_pointer(builder, args[0], ir.IntType(32))), ir.IntType(64))

    return types.int64(types.int64), codegen


@_intrinsic
def _ld_i8(typingctx: Any, addr: Any) -> Any:
    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        return builder.sext(builder.load(_pointer(builder, args[0], ir.IntType(8))), ir.IntType(64))

    return types.int64(types.int64), codegen


# -- the callback
@njit(cache=True, error_model="numpy")
def _pid(row: int) -> None:  # pragma: no cover - runs natively
    """:meth:`sim.control.WheelPID.update` on the slot at ``row``: the same operations in the same order."""
    qvel, ctrl = _ld_i64(row + 8 * QVEL), _ld_i64(row + 8 * CTRL)
    dt = _ld_f64(row + 8 * DT)
    kp, ki, kd = _ld_f64(row + 8 * KP), _ld_f64(row + 8 * KI), _ld_f64(row + 8 * KD)
    for k in range(2):
        speed = _ld_f64(qvel + 8 * _ld_i64(row + 8 * (DOF + k)))
        err = _ld_f64(row + 8 * (TARGET + k)) - speed
        rate = 0.0
        if _ld_i64(row + 8 * (HAS_LAST + k)) != 0:
            rate = (speed - _ld_f64(row + 8 * (LAST + k))) / dt
        _st_f64(row + 8 * (LAST + k), speed)
        _st_i64(row + 8 * (HAS_LAST + k), 1)
        lo, hi = _ld_f64(row + 8 * (LO + k)), _ld_f64(row + 8 * (HI + k))
        integral = _ld_f64(row + 8 * (INTEGRAL + k))
        candidate = integral + ki * err * dt
        raw = kp * err + candidate - kd * rate
        u = hi if raw > hi else lo if raw < lo else raw
        if raw == u or (err > 0.0) != (raw > u):
            integral = candidate
        _st_f64(row + 8 * (INTEGRAL + k), hi if integral > hi else lo if integral < lo else integral)
        _st_f64(ctrl + 8 * _ld_i64(row + 8 * (ACT + k)), u)


@njit(cache=True, error_model="numpy")
def _touching(row: int, d: int) -> bool:  # pragma: no cover - runs natively
    """:meth:`sim.robot.QBot.touching_obstacle` on ``d``'s current contacts (geom kinds: 1 robot, 2 floor,
    0 anything else; a negative id counts from the end, as a Python index does)."""
    ncon = _ld_i32(d + _NCON)
    if ncon == 0:
        return False
    con, kind, ngeom = _ld_i64(d + _CONTACT), _ld_i64(row + 8 * KIND), _ld_i64(row + 8 * NGEOM)
    for i in range(ncon):
        at = con + i * _CSIZE + _CGEOM
        a, b = _ld_i32(at), _ld_i32(at + 4)
        ka = _ld_i8(kind + (a + ngeom if a < 0 else a))
        kb = _ld_i8(kind + (b + ngeom if b < 0 else b))
        if (ka == 1 and kb == 0) or (kb == 1 and ka == 0):
            return True
    return False


@cfunc(types.void(types.int64, types.int64), cache=True, error_model="numpy")
def _control(m: int, d: int) -> None:  # pragma: no cover - runs natively
    """``mjcb_control``: the PID and the contact check of the active slot of ``d`` (nothing for any other data)."""
    base = _table()
    row = 0
    for s in range(CAPACITY):
        if _ld_i64(base + 8 * (s * WORDS + DATA)) == d:
            row = base + 8 * s * WORDS
            break
    if row == 0 or _ld_i64(row + 8 * ACTIVE) == 0:
        return
    _st_i64(row + 8 * CALLS, _ld_i64(row + 8 * CALLS) + 1)
    if _ld_i64(row + 8 * PID) != 0:
        _pid(row)
    check = _ld_i64(row + 8 * CHECK)
    if check == PENDING:  # the contact held in the previous step: this step starts at d.time after it
        _st_f64(row + 8 * FOUND_TIME, _ld_f64(d + _TIME))
        _st_i64(row + 8 * CHECK, FOUND)
    elif check == CHECKING and _touching(row, d):
        _st_i64(row + 8 * CHECK, PENDING)


#: The callback as a ctypes function pointer (what ``mujoco.set_mjcb_control`` takes).
CALLBACK = _control.ctypes
