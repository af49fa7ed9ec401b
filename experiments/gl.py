"""Importing MuJoCo when the GL backend asked for cannot load.

``import mujoco`` reads ``MUJOCO_GL`` and imports that backend at once: a bogus value (``MUJOCO_GL=foo``) or
a missing library (``MUJOCO_GL=osmesa`` without libOSMesa) makes the import itself fail, although only
rendering needs GL. :func:`load_mujoco` imports MuJoCo, and if the backend is at fault, imports it again
without one and remembers why: simulation, logs and plots still work, only video does not
(``iaco-dwa run --video`` then runs without video and says so in one line).
"""

from __future__ import annotations

import importlib
import os
import sys

from iaco_dwa.errors import IacoDwaError

__all__ = ["gl_problem", "load_mujoco"]

_PROBLEM: list[str] = []


def _first_line(e: BaseException) -> str:
    text = str(e).strip() or type(e).__name__
    return text.splitlines()[0]


def load_mujoco() -> str:
    """Import ``mujoco`` (once); return "" or why offscreen rendering is unavailable.

    Raises:
        IacoDwaError: MuJoCo cannot be imported even without a GL backend (one line naming the cause).
    """
    if _PROBLEM:
        return _PROBLEM[0]
    if "mujoco" in sys.modules and hasattr(sys.modules["mujoco"], "MjModel"):
        return ""
    backend = os.environ.get("MUJOCO_GL", "")
    try:
        importlib.import_module("mujoco")
        return ""
    except (ImportError, OSError, RuntimeError, AttributeError) as e:
        if not backend:
            raise IacoDwaError(f"cannot import MuJoCo: {_first_line(e)}") from None
        problem = f"offscreen rendering unavailable (MUJOCO_GL={backend}): {_first_line(e)}"
    # the backend is at fault: import MuJoCo without one. "disable" is the value both mujoco and dm_control
    # accept for "no rendering"; the renderer (sim/render.py) then refuses it with a clean RenderError.
    os.environ["MUJOCO_GL"] = "disable"
    for name in [m for m in sys.modules if m == "mujoco" or m.startswith("mujoco.rendering")]:
        del sys.modules[name]
    try:
        importlib.import_module("mujoco")
    except (ImportError, OSError, RuntimeError, AttributeError) as e:
        raise IacoDwaError(f"cannot import MuJoCo ({problem}; without GL: {_first_line(e)})") from None
    _PROBLEM.append(problem)
    return problem


def gl_problem() -> str:
    """Why offscreen rendering is unavailable, as found by :func:`load_mujoco` ("" if it is not known to be)."""
    return _PROBLEM[0] if _PROBLEM else ""
