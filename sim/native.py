"""A control tick as one ``mujoco.mj_step(model, data, nstep)`` call: the wheel PID and the per-step contact
check run natively inside MuJoCo's control callback, with the arithmetic of the Python loop.

:meth:`sim.task.NavigationPhysics.step` runs, per physics step, :meth:`sim.control.WheelPID.update` (it reads
the wheel speeds in ``qvel``, writes the torques to ``ctrl``), ``mj_step``, then
:meth:`sim.robot.QBot.touching_obstacle` (a robot geom in contact with a geom that is neither the robot's nor a
floor plane). MuJoCo calls ``mjcb_control(m, d)`` inside every ``mj_step`` after the position and velocity
stages (collision done: ``d->contact`` holds the contacts of the step's start state, the same contacts that
``d.contact`` holds after the step) and before actuation, i.e. where the Python PID reads ``qvel`` and writes
``ctrl``. :func:`_control` is a numba ``cfunc`` installed there: it does the PID with the same IEEE double
operations in the same order (no fastmath), and the contact test of the same step; a contact found in step
``k`` gets its time from the start of step ``k + 1`` (or from ``d.time`` after the call), which is
``d.time`` after step ``k``, exactly what the Python loop records as ``first_contact``. So both loops give
bit-identical trajectories (``tests/test_native.py``; the behaviour fingerprint is unchanged).

State lives in a table of slots (:data:`CAPACITY` rows of :data:`WORDS` 8-byte words), one per live
:class:`NativeStepper`, keyed by the ``mjData`` address: the callback is process-global, so it acts only on a
data whose slot is marked active, i.e. inside the ``mj_step`` calls of :meth:`NativeStepper.tick`; it is
installed for a tick and removed after it (reference-counted across threads), and never replaces a callback
someone else installed (the Python loop runs then).
The table's address reaches the cached ``cfunc`` through a linker symbol (``llvmlite.binding.add_symbol``),
so the compiled code can be cached on disk and the table still be this process's.

The callback reads ``ncon``, ``contact`` and ``time`` from the ``mjData`` struct at the offsets of MuJoCo
4.0.1's ``mjdata.h`` (:data:`LAYOUT`); :func:`layout_problem` checks them against the bindings on a scratch model
once a process, and the Python loop runs where they do not match (another MuJoCo version).
"""

from __future__ import annotations

import ctypes
import threading
import weakref
from dataclasses import dataclass
from typing import Any

import llvmlite.binding as llvm
import mujoco
import numpy as np
from llvmlite import ir
from numba import cfunc, njit, types
from numba.extending import intrinsic

__all__ = [
    "CAPACITY",
    "LAYOUT",
    "WORDS",
    "Layout",
    "NativeStepper",
    "free_slots",
    "installed",
    "layout_problem",
    "native_problem",
]


@dataclass(frozen=True)
class Layout:
    """Byte offsets in MuJoCo's structs that the callback reads (``mjdata.h`` of MuJoCo 4.0.1, by ``offsetof``).

    Attributes:
        ncon: ``offsetof(mjData, ncon)`` [B] (int).
        time: ``offsetof(mjData, time)`` [B] (double).
        qvel: ``offsetof(mjData, qvel)`` [B] (pointer; only checked: the callback gets the address from Python).
        ctrl: ``offsetof(mjData, ctrl)`` [B] (pointer; only checked, likewise).
        contact: ``offsetof(mjData, contact)`` [B] (pointer to the contact array).
        contact_size: ``sizeof(mjContact)`` [B].
        contact_geom: ``offsetof(mjContact, geom)`` [B] (two ints).
    """

    ncon: int = 160560
    time: int = 160648
    qvel: int = 160696
    ctrl: int = 160744
    contact: int = 161488
    contact_size: int = 608
    contact_geom: int = 564


LAYOUT = Layout()
_NCON, _TIME, _CONTACT = LAYOUT.ncon, LAYOUT.time, LAYOUT.contact
_CSIZE, _CGEOM = LAYOUT.contact_size, LAYOUT.contact_geom

#: Live steppers at most (one slot each); a physics beyond them runs the Python loop.
CAPACITY = 256
#: 8-byte words per slot.
WORDS = 32
# The words of a slot (ints as int64, the rest float64).
DATA, ACTIVE, PID, CHECK, FOUND_TIME, CALLS = 0, 1, 2, 3, 4, 5
DOF, ACT, HAS_LAST = 6, 8, 10  # two each (left, right)
QVEL, CTRL, KIND, NGEOM = 12, 13, 14, 15
TARGET, INTEGRAL, LAST, LO, HI = 16, 18, 20, 22, 24  # two each
KP, KI, KD, DT = 26, 27, 28, 29
# CHECK: 0 no check, 1 checking, 2 a contact held in the step just run (its time: the next step's start),
# 3 a contact held and FOUND_TIME is d.time after that step.
OFF, CHECKING, PENDING, FOUND = 0, 1, 2, 3

_SYMBOL = "iaco_dwa_sim_native_slots_v1"
_TABLE = np.zeros((CAPACITY, WORDS), dtype=np.float64)
_INTS = _TABLE.view(np.int64)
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


_CALLBACK = _control.ctypes


# -- installing the process-global callback
_LOCK = threading.Lock()
_USERS = 0


def _install() -> bool:
    """Install the callback (or count one more user of it); False if another callback is installed."""
    global _USERS
    with _LOCK:
        if _USERS == 0:
            if mujoco.get_mjcb_control() is not None:
                return False
            mujoco.set_mjcb_control(_CALLBACK)
        _USERS += 1
        return True


def _uninstall() -> None:
    """One user less; the last one removes the callback (if it is still ours)."""
    global _USERS
    with _LOCK:
        _USERS -= 1
        if _USERS == 0 and mujoco.get_mjcb_control() is _CALLBACK:
            mujoco.set_mjcb_control(None)


def installed() -> bool:
    """True while the native callback is MuJoCo's ``mjcb_control`` (i.e. while a native step runs)."""
    return mujoco.get_mjcb_control() is _CALLBACK


_LAYOUT_PROBLEM: str | None = None
_SCRATCH = """<mujoco><worldbody><geom type="plane" size="1 1 .1"/>
<body pos="0 0 .05"><joint name="j" type="slide" axis="0 0 1"/><geom size=".1"/></body></worldbody>
<actuator><motor joint="j"/></actuator></mujoco>"""


def _peek(addr: int, ctype: Any) -> Any:
    return ctype.from_address(addr).value


def layout_problem() -> str:
    """Why :data:`LAYOUT` does not fit this MuJoCo ("" if it does): checked once, on a scratch model with one
    contact, against the bindings' own ``ncon``, ``time``, ``qvel``, ``ctrl`` and ``contact`` views."""
    global _LAYOUT_PROBLEM
    if _LAYOUT_PROBLEM is None:
        m = mujoco.MjModel.from_xml_string(_SCRATCH)
        d = mujoco.MjData(m)
        d.time = 1.25
        mujoco.mj_forward(m, d)
        a, c = d._address, d.contact
        checks = {
            "ncon": d.ncon == 1 and _peek(a + LAYOUT.ncon, ctypes.c_int) == 1,
            "time": _peek(a + LAYOUT.time, ctypes.c_double) == 1.25,
            "qvel": _peek(a + LAYOUT.qvel, ctypes.c_void_p) == d.qvel.ctypes.data,
            "ctrl": _peek(a + LAYOUT.ctrl, ctypes.c_void_p) == d.ctrl.ctypes.data,
            "contact": _peek(a + LAYOUT.contact, ctypes.c_void_p) == c.dist.ctypes.data,
            "mjContact": c.geom.strides[0] == LAYOUT.contact_size
            and c.geom.ctypes.data - c.dist.ctypes.data == LAYOUT.contact_geom,
        }
        bad = [k for k, ok in checks.items() if not ok]
        _LAYOUT_PROBLEM = (
            f"the mjData layout of MuJoCo {mujoco.__version__} differs from 4.0.1's ({', '.join(bad)})"
            if bad
            else ""
        )
    return _LAYOUT_PROBLEM


_RK4, _NO_ACTUATION = int(mujoco.mjtIntegrator.mjINT_RK4), int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)


def native_problem(model: mujoco.MjModel) -> str:
    """Why the callback cannot stand in for the Python loop on ``model`` ("" if it can)."""
    opt = model.opt
    if opt.integrator == _RK4:
        return "the RK4 integrator runs the control callback four times a step"
    if opt.disableflags & _NO_ACTUATION:
        return "actuation is disabled (MuJoCo then skips the control callback)"
    return layout_problem()


# -- one physics's slot
_FREE = list(range(CAPACITY - 1, -1, -1))


def free_slots() -> int:
    """How many more :class:`NativeStepper` can be made (of :data:`CAPACITY`)."""
    return len(_FREE)


def _release(slot: int) -> None:
    _INTS[slot, :] = 0
    _FREE.append(slot)


class NativeStepper:
    """The slot of one ``mjData`` and the native tick (:meth:`tick`); the slot is freed with the stepper.

    Args:
        model: The raw ``mujoco.MjModel``.
        data: The raw ``mujoco.MjData``; its ``qvel`` and ``ctrl`` views are stable for its lifetime.

    Raises:
        RuntimeError: if every slot is taken (:data:`CAPACITY`; :func:`free_slots` says whether one is free).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        if not _FREE:
            raise RuntimeError(f"all {CAPACITY} native stepping slots are in use")
        self.model, self.data = model, data
        self.slot = _FREE.pop()
        self.address = int(data._address)
        ints = _INTS[self.slot]
        ints[:] = 0
        ints[QVEL], ints[CTRL] = data.qvel.ctypes.data, data.ctrl.ctypes.data
        ints[DATA] = self.address
        self._row, self._ints = _TABLE[self.slot], ints
        self._kind_of: Any = None
        self._kind = np.zeros(0, dtype=np.int8)
        self._finalizer = weakref.finalize(self, _release, self.slot)

    def model_problem(self) -> str:
        """:func:`native_problem` of this stepper's model."""
        return native_problem(self.model)

    @property
    def calls(self) -> int:
        """Callbacks that acted on this data so far (one per physics step of :meth:`step`)."""
        return int(self._ints[CALLS])

    def _load_pid(self, wheels: Any) -> None:
        """The PID's state, gains and time step into the slot (ints DOF..HAS_LAST and floats TARGET..DT are
        contiguous: one assignment each)."""
        dof, act, lo, hi = wheels.native_layout()
        target, integral, last = wheels.native_state()
        g = wheels.gains
        self._ints[PID] = 1
        self._ints[DOF : HAS_LAST + 2] = [*dof, *act, last[0] is not None, last[1] is not None]
        self._row[TARGET : DT + 1] = [*target, *integral, 0.0 if last[0] is None else last[0],
                                      0.0 if last[1] is None else last[1], *lo, *hi, g.kp, g.ki, g.kd,
                                      self.model.opt.timestep]  # fmt: skip

    def _save_pid(self, wheels: Any) -> None:
        """The integral and the last measurement back into ``wheels``."""
        h0, h1 = self._ints[HAS_LAST : HAS_LAST + 2].tolist()
        i0, i1, l0, l1 = self._row[INTEGRAL : LAST + 2].tolist()
        wheels.load_native_state([i0, i1], [l0 if h0 else None, l1 if h1 else None])

    def _load_check(self, qbot: Any) -> None:
        if qbot is None:
            self._ints[CHECK] = OFF
            return
        if self._kind_of is not qbot:
            self._kind = np.asarray(qbot._geom_kind, dtype=np.int8)  # 1 robot, 2 floor, 0 other
            self._kind_of = qbot
            self._ints[KIND], self._ints[NGEOM] = self._kind.ctypes.data, len(self._kind)
        self._ints[CHECK] = CHECKING

    def _run(self, nstep: int) -> float | None:
        """``nstep`` steps in one ``mj_step`` call; the time after the first step whose contacts touched an
        obstacle (then the check stops), or None."""
        ints = self._ints
        calls = int(ints[CALLS])
        ints[ACTIVE] = 1
        try:
            mujoco.mj_step(self.model, self.data, nstep)
        finally:
            ints[ACTIVE] = 0
        if int(ints[CALLS]) - calls != nstep:  # the PID must run exactly once a step, as in the Python loop
            raise RuntimeError(
                f"native stepping: the control callback ran {int(ints[CALLS]) - calls} times in {nstep} steps "
                "(set IACO_DWA_STEPPING=python)"
            )
        check = int(ints[CHECK])
        if check == PENDING:
            ints[CHECK] = OFF
            return float(self.data.time)
        if check == FOUND:
            ints[CHECK] = OFF
            return float(self._row[FOUND_TIME])
        return None

    def tick(self, physics: Any, nstep: int) -> bool:
        """:meth:`sim.task.NavigationPhysics.step` natively: ``nstep`` physics steps with ``physics.wheels``' PID
        before each and ``physics.contact_check`` (a :meth:`~sim.robot.QBot.touching_obstacle`) after each until
        it holds (``physics.first_contact``); one ``mj_step`` call, or one per ``physics.hook_every`` steps
        with ``physics.hook`` between them.

        Returns:
            False if the callback could not be installed (another one is): nothing was stepped.
        """
        if not _install():
            return False
        wheels, hook, every = physics.wheels, physics.hook, physics.hook_every
        check = physics.contact_check if physics.first_contact is None else None
        try:
            if wheels is not None:
                self._load_pid(wheels)
            else:
                self._ints[PID] = 0
            self._load_check(None if check is None else check.__self__)
            left = nstep
            while left > 0:
                chunk = left if hook is None or not every else min(left, every - physics._count % every)
                first = self._run(chunk)
                physics._count += chunk
                left -= chunk
                if first is not None:
                    physics.first_contact = first
                if hook is not None and every and physics._count % every == 0:
                    hook(self.model, self.data)
        finally:
            self._ints[CHECK] = OFF
            if wheels is not None:
                self._save_pid(wheels)
            _uninstall()
        return True
