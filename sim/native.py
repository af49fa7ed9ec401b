"""A control tick as one ``mujoco.mj_step(model, data, nstep)`` call: the wheel PID and the per-step contact
check run natively inside MuJoCo's control callback, with the arithmetic of the Python loop.

:meth:`sim.task.NavigationPhysics.step` runs, per physics step, :meth:`sim.control.WheelPID.update` (it reads
the wheel speeds in ``qvel``, writes the torques to ``ctrl``), ``mj_step``, then
:meth:`sim.robot.QBot.touching_obstacle` (a robot geom in contact with a geom that is neither the robot's nor a
floor plane). MuJoCo calls ``mjcb_control(m, d)`` inside every ``mj_step`` after the position and velocity
stages (collision done: ``d->contact`` holds the contacts of the step's start state, the same contacts that
``d.contact`` holds after the step) and before actuation, i.e. where the Python PID reads ``qvel`` and writes
``ctrl``. The callback installed there does the PID with the same IEEE double operations in the same order
(no fast-math, no fused multiply-add), and the contact test of the same step; a contact found in step ``k``
gets its time from the start of step ``k + 1`` (or from ``d.time`` after the call), which is ``d.time`` after
step ``k``, exactly what the Python loop records as ``first_contact``. So both loops give bit-identical
trajectories (``tests/test_native.py``; the behaviour fingerprint is unchanged).

Two builds of the callback (:func:`backend` chooses once a process, :data:`BACKENDS` in order of preference):
``c``, ``sim/_native.c`` compiled by ``make setup`` (:mod:`sim.native_c`; loaded with ctypes, no numba; it
reads ``mjData`` through MuJoCo's own headers) when it is built from this tree's source for this MuJoCo; else
``numba``, a ``cfunc`` of the same code (:mod:`sim._native_numba`; importing numba and loading the cached
cfunc cost ~0.45 s of CPU a process; it reads ``ncon``, ``contact`` and ``time`` at the offsets of MuJoCo
4.0.1's ``mjdata.h``, :data:`LAYOUT`); else none, and the Python loop runs (:func:`native_problem` says why).
:func:`layout_problem` checks the chosen build's offsets against the bindings on a scratch model once a
process, and the Python loop runs where they do not match.

State lives in a table of slots (:data:`CAPACITY` rows of :data:`WORDS` 8-byte words), one per live
:class:`NativeStepper`, keyed by the ``mjData`` address: the callback is process-global, so it acts only on a
data whose slot is marked active, i.e. inside the ``mj_step`` calls of :meth:`NativeStepper.tick`; it is
installed for a tick and removed after it (reference-counted across threads), and never replaces a callback
someone else installed (the Python loop runs then).
"""

from __future__ import annotations

import ctypes
import threading
import weakref
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

__all__ = [
    "BACKENDS",
    "CAPACITY",
    "LAYOUT",
    "WORDS",
    "Backend",
    "Layout",
    "NativeStepper",
    "backend",
    "check_layout",
    "free_slots",
    "installed",
    "layout_problem",
    "make_backend",
    "native_problem",
    "use_backend",
]


@dataclass(frozen=True)
class Layout:
    """Byte offsets in MuJoCo's structs that a build of the callback reads (by ``offsetof``; the defaults are
    ``mjdata.h`` of MuJoCo 4.0.1, the numba build's; the C build reports those of the headers it was built with).

    Attributes:
        ncon: ``offsetof(mjData, ncon)`` [B] (int).
        time: ``offsetof(mjData, time)`` [B] (double).
        qvel: ``offsetof(mjData, qvel)`` [B] (pointer; the numba build gets the address from Python).
        ctrl: ``offsetof(mjData, ctrl)`` [B] (pointer; likewise).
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


#: The offsets the numba build reads at (MuJoCo 4.0.1); the C build takes them from MuJoCo's headers.
LAYOUT = Layout()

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

_TABLE = np.zeros((CAPACITY, WORDS), dtype=np.float64)
_INTS = _TABLE.view(np.int64)


# -- the builds of the callback
#: The builds in order of preference (see the module docstring).
BACKENDS = ("c", "numba")
_WORD_NAMES = ("CAPACITY", "WORDS", "DATA", "ACTIVE", "PID", "CHECK", "FOUND_TIME", "CALLS", "DOF", "ACT",
               "HAS_LAST", "QVEL", "CTRL", "KIND", "NGEOM", "TARGET", "INTEGRAL", "LAST", "LO", "HI", "KP", "KI",
               "KD", "DT", "OFF", "CHECKING", "PENDING", "FOUND")  # fmt: skip
_CONTROL_TYPE = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)


@dataclass(frozen=True)
class Backend:
    """One build of the callback.

    Attributes:
        name: ``c`` or ``numba``.
        callback: The ``mjcb_control`` function as a ctypes function pointer.
        layout: The ``mjData``/``mjContact`` offsets it reads with (checked by :func:`layout_problem`).
    """

    name: str
    callback: Any
    layout: Layout


def _c_backend() -> tuple[Backend | None, str]:
    from sim import native_c

    lib, why = native_c.load()
    if lib is None:
        return None, f"the C callback is not used: {why}"
    words = (ctypes.c_int64 * 64)()
    n = lib.iaco_dwa_native_words(words, 64)
    if list(words[:n]) != [globals()[k] for k in _WORD_NAMES]:
        return None, "the C callback's slot words differ from sim/native.py's (run make setup)"
    off = (ctypes.c_int64 * 7)()
    lib.iaco_dwa_native_offsets(off)
    lib.iaco_dwa_native_init(ctypes.c_void_p(_TABLE.ctypes.data))
    callback = _CONTROL_TYPE(("iaco_dwa_native_control", lib))
    return Backend("c", callback, Layout(*off)), ""


def _numba_backend() -> tuple[Backend | None, str]:
    try:
        from sim._native_numba import CALLBACK
    except ModuleNotFoundError as e:  # numba is a dependency, but the planners run without it too
        return None, f"the numba callback needs numba ({e})"
    return Backend("numba", CALLBACK, LAYOUT), ""


_MAKERS = {"c": _c_backend, "numba": _numba_backend}
_BACKEND: list[Backend | None] = []
_NO_BACKEND: list[str] = []
_CHOOSING = threading.Lock()


def make_backend(name: str) -> tuple[Backend | None, str]:
    """The build ``name`` of :data:`BACKENDS` (made anew), or ``(None, why)`` where it is unavailable."""
    return _MAKERS[name]()


def backend() -> Backend | None:
    """The build in use: the first of :data:`BACKENDS` that is available (chosen once a process), or None."""
    if not _BACKEND:
        with _CHOOSING:
            if not _BACKEND:
                chosen = None
                for name in BACKENDS:
                    chosen, why = make_backend(name)
                    if chosen is not None:
                        break
                    _NO_BACKEND.append(why)
                _BACKEND.append(chosen)
    return _BACKEND[0]


def use_backend(chosen: Backend | None) -> None:
    """Use ``chosen`` from now on (tests and benchmarks compare the builds; not while a tick runs)."""
    with _LOCK:
        if _USERS:
            raise RuntimeError("the native callback is installed: a tick is running")
        _BACKEND[:] = [chosen]
        _NO_BACKEND[:] = [] if chosen is not None else ["no native callback is chosen"]
        _LAYOUT_PROBLEM.clear()


# -- installing the process-global callback
_LOCK = threading.Lock()
_USERS = 0
_INSTALLED: Any = None


def _install() -> bool:
    """Install the callback (or count one more user of it); False if another callback is installed."""
    global _USERS, _INSTALLED
    with _LOCK:
        if _USERS == 0:
            chosen = backend()
            if chosen is None or mujoco.get_mjcb_control() is not None:
                return False
            _INSTALLED = chosen.callback
            mujoco.set_mjcb_control(_INSTALLED)
        _USERS += 1
        return True


def _uninstall() -> None:
    """One user less; the last one removes the callback (if it is still ours)."""
    global _USERS, _INSTALLED
    with _LOCK:
        _USERS -= 1
        if _USERS == 0:
            if _INSTALLED is not None and mujoco.get_mjcb_control() is _INSTALLED:
                mujoco.set_mjcb_control(None)
            _INSTALLED = None


def installed() -> bool:
    """True while the native callback is MuJoCo's ``mjcb_control`` (i.e. while a native step runs)."""
    return _INSTALLED is not None and mujoco.get_mjcb_control() is _INSTALLED


_LAYOUT_PROBLEM: list[str] = []
_SCRATCH = """<mujoco><worldbody><geom type="plane" size="1 1 .1"/>
<body pos="0 0 .05"><joint name="j" type="slide" axis="0 0 1"/><geom size=".1"/></body></worldbody>
<actuator><motor joint="j"/></actuator></mujoco>"""


def _peek(addr: int, ctype: Any) -> Any:
    return ctype.from_address(addr).value


def check_layout(layout: Layout) -> str:
    """Why ``layout`` does not fit this MuJoCo ("" if it does): on a scratch model with one contact, against the
    bindings' own ``ncon``, ``time``, ``qvel``, ``ctrl`` and ``contact`` views."""
    m = mujoco.MjModel.from_xml_string(_SCRATCH)
    d = mujoco.MjData(m)
    d.time = 1.25
    mujoco.mj_forward(m, d)
    a, c = d._address, d.contact
    checks = {
        "ncon": d.ncon == 1 and _peek(a + layout.ncon, ctypes.c_int) == 1,
        "time": _peek(a + layout.time, ctypes.c_double) == 1.25,
        "qvel": _peek(a + layout.qvel, ctypes.c_void_p) == d.qvel.ctypes.data,
        "ctrl": _peek(a + layout.ctrl, ctypes.c_void_p) == d.ctrl.ctypes.data,
        "contact": _peek(a + layout.contact, ctypes.c_void_p) == c.dist.ctypes.data,
        "mjContact": c.geom.strides[0] == layout.contact_size
        and c.geom.ctypes.data - c.dist.ctypes.data == layout.contact_geom,
    }
    bad = [k for k, ok in checks.items() if not ok]
    return (
        f"the mjData layout of MuJoCo {mujoco.__version__} differs from the callback's ({', '.join(bad)})"
        if bad
        else ""
    )


def layout_problem() -> str:
    """Why the offsets of the build in use (:func:`backend`) do not fit this MuJoCo ("" if they do, or if there
    is no build): :func:`check_layout`, once a process. Not while another callback is installed (compiling the
    scratch model would run it; the tick then runs in the Python loop anyway, :meth:`NativeStepper.tick`)."""
    if not _LAYOUT_PROBLEM:
        if mujoco.get_mjcb_control() is not None:
            return ""
        chosen = backend()
        _LAYOUT_PROBLEM.append("" if chosen is None else check_layout(chosen.layout))
    return _LAYOUT_PROBLEM[0]


_RK4, _NO_ACTUATION = int(mujoco.mjtIntegrator.mjINT_RK4), int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)


def native_problem(model: mujoco.MjModel) -> str:
    """Why the callback cannot stand in for the Python loop on ``model`` ("" if it can)."""
    opt = model.opt
    if opt.integrator == _RK4:
        return "the RK4 integrator runs the control callback four times a step"
    if opt.disableflags & _NO_ACTUATION:
        return "actuation is disabled (MuJoCo then skips the control callback)"
    if backend() is None:
        return "no native callback: " + "; ".join(_NO_BACKEND)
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

    @property
    def backend(self) -> str:
        """The name of the build of the callback that runs this stepper's ticks (of :data:`BACKENDS`)."""
        chosen = backend()
        return "" if chosen is None else chosen.name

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
