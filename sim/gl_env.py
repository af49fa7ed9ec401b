"""``MUJOCO_GL``, normalised once, before MuJoCo or dm_control is imported.

``import mujoco`` and ``import dm_control`` read ``MUJOCO_GL`` and import that GL backend at once, but they
read it differently: MuJoCo lower-cases and strips it (``EGL`` works), dm_control does not (``EGL`` raises
at import), and an empty value means "choose one" to both (on Linux without a display that is GLFW, which
aborts the process when a renderer is made). :func:`normalise_mujoco_gl` runs when the package ``sim`` is
first imported (``sim/__init__.py``), so before any of its modules imports MuJoCo or dm_control, whichever
of them the caller imports first: it strips and lower-cases the value and sets ``egl`` (headless, on the CPU
with Mesa) when it is unset or empty. A caller who imported ``mujoco`` before ``sim`` already got the
backend of the environment as it was then: :func:`mujoco_backend` says which one MuJoCo chose, and
:mod:`sim.render` refuses GLFW without a display with one line instead of letting the process abort.
"""

from __future__ import annotations

import os
import sys

__all__ = ["DEFAULT_BACKEND", "mujoco_backend", "normalise_mujoco_gl"]

#: The backend set when ``MUJOCO_GL`` is unset or empty.
DEFAULT_BACKEND = "egl"


def normalise_mujoco_gl() -> str:
    """Strip and lower-case ``MUJOCO_GL`` (``egl`` if unset or empty) in ``os.environ``; return the value."""
    raw = os.environ.get("MUJOCO_GL")
    value = (raw or "").strip().lower() or DEFAULT_BACKEND
    if raw != value:
        os.environ["MUJOCO_GL"] = value
    return value


def mujoco_backend() -> str:
    """The GL backend the imported ``mujoco`` chose (``egl``, ``osmesa``, ``glfw``, ...), "" if not known.

    "" when mujoco is not imported yet, was imported without GL (``MUJOCO_GL=disable``), or its backend
    failed to load.
    """
    ctx = sys.modules.get("mujoco.rendering.classic.gl_context") or sys.modules.get("mujoco.gl_context")
    cls = getattr(ctx, "GLContext", None) if ctx is not None else None
    module = getattr(cls, "__module__", "") or ""
    return module.split(".")[1] if module.startswith("mujoco.") and module.count(".") >= 1 else ""
