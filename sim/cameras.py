"""The video's cameras: names a user may give (``top``, ``follow``, ``chase``, ``head``, the model's own names)
and a top view that fits the map.

* ``top``: a free orthographic camera straight above the map's centre that shows the whole map (with a 6 %
  margin; it sets the model's ``vis.global_.fovy``, the frame height in metres of an orthographic free
  camera), +x to the right, +y up; tall obstacles do not lean outwards as in a perspective view. The
  frame's size follows the map's aspect ratio within a pixel budget (:func:`top_view_size`), so a
  4.5 x 13.5 m BARN world gives a frame taller than wide instead of a third of a 640 x 480 one.
* ``follow``: a free camera that tracks the robot's base from behind and above (MuJoCo's tracking camera:
  it follows the body's position, not its heading, so the picture does not spin).
* ``chase`` and ``head``: the robot's own cameras (``qbot/chase`` behind and above it, ``qbot/head`` the
  Kinect's view); any camera name of the compiled model works as well (``qbot/chase``).

An unknown name is a :class:`~sim.render.RenderError` naming the choices (exit 2 on the command line), raised
by :func:`check_camera` before an episode runs.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from sim.render import RenderError

__all__ = [
    "CAMERA_ALIASES",
    "FREE_CAMERAS",
    "VIDEO_SUFFIXES",
    "camera_choices",
    "check_camera",
    "check_video_path",
    "resolve_camera",
    "top_view_size",
]

#: Short names of the robot's own cameras (``models/qbot2e.xml``), prefixed as in a built scene.
CAMERA_ALIASES = {"chase": "qbot/chase", "head": "qbot/head"}
#: Cameras that are not in the model: made here.
FREE_CAMERAS = ("top", "follow")
#: Containers ffmpeg's libx264 writes here (the video module writes H.264, which these hold).
VIDEO_SUFFIXES = (".mp4", ".mov", ".mkv")
_ROBOT_XML = Path(__file__).resolve().parents[1] / "models" / "qbot2e.xml"
_TOP_MARGIN = 1.06  # the top view shows 6 % more than the map, so walls at the edge stay in the frame


def _model_cameras(model: Any) -> list[str]:
    return [model.camera(i).name for i in range(model.ncam)]


def camera_choices(model: Any = None) -> list[str]:
    """The camera names a user may give: the free ones, the aliases and the model's cameras (the robot's
    own model when ``model`` is None)."""
    if model is None:
        import mujoco

        robot = mujoco.MjModel.from_xml_path(str(_ROBOT_XML))
        names = ["qbot/" + n for n in _model_cameras(robot)]
    else:
        names = _model_cameras(model)
    aliases = [a for a, full in CAMERA_ALIASES.items() if full in names]
    return [*FREE_CAMERAS, *aliases, *names]


def _model_name(model: Any, camera: str) -> str | None:
    """The model camera ``camera`` stands for, or None."""
    names = _model_cameras(model)
    for name in (camera, CAMERA_ALIASES.get(camera, ""), "qbot/" + camera):
        if name and name in names:
            return name
    return None


def check_camera(camera: str, model: Any = None) -> str:
    """Return ``camera`` if it names a camera (see the module docstring), else raise RenderError.

    Args:
        camera: The name given by the user.
        model: The compiled scene (None: check against the robot's own model, for a check before any scene
            is built).
    """
    if camera in FREE_CAMERAS:
        return camera
    if model is None:
        choices = camera_choices()
        if camera in choices:
            return camera
        raise RenderError(f"unknown camera {camera!r}: use one of {', '.join(choices)}")
    if _model_name(model, camera) is not None:
        return camera
    raise RenderError(
        f"camera {camera!r} is not in the model (cameras: {', '.join(_model_cameras(model)) or 'none'}) "
        f"nor a free view ({', '.join(FREE_CAMERAS)})"
    )


def check_video_path(path: str | Path) -> Path:
    """Raise RenderError unless ``path`` ends in a video container this module writes (``.mp4`` ...)."""
    p = Path(path)
    if p.suffix.lower() not in VIDEO_SUFFIXES:
        raise RenderError(
            f"{p}: a video must be written as {', '.join(VIDEO_SUFFIXES)} (H.264), not {p.suffix or 'no suffix'!r}"
        )
    return p


def top_view_size(extent: tuple[float, float, float, float], budget: int = 640 * 480, longest: int = 1280
                  ) -> tuple[int, int]:  # fmt: skip
    """The frame size ``(width, height)`` [px] of a top view of ``extent`` = (x0, x1, y0, y1) [m].

    The frame has the map's aspect ratio (with the view's margin), about ``budget`` pixels and no side above
    ``longest``; both sides are even (yuv420p) and at least 64 px.
    """
    x0, x1, y0, y1 = extent
    aspect = max(x1 - x0, 1e-6) / max(y1 - y0, 1e-6)  # width / height
    h = math.sqrt(budget / aspect)
    w = h * aspect
    scale = min(1.0, longest / max(w, h))
    w, h = w * scale, h * scale

    def even(v: float) -> int:
        return max(64, 2 * round(v / 2))

    return even(w), even(h)


def resolve_camera(mujoco: Any, model: Any, camera: str, extent: Any = None, size: tuple[int, int] = (640, 480)
                   ) -> Any:  # fmt: skip
    """A camera id of the model or an ``MjvCamera`` for ``camera`` (see the module docstring).

    Args:
        mujoco: The imported ``mujoco`` module.
        model: The compiled model.
        camera: A name :func:`check_camera` accepts.
        extent: ``(x0, x1, y0, y1)`` [m] the top view must show (None: the model's extent).
        size: The frame size ``(width, height)`` [px] (the top view fits the map into it).
    """
    name = _model_name(model, camera)
    if name is not None and camera not in FREE_CAMERAS:
        return mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    check_camera(camera, model)
    cam = mujoco.MjvCamera()
    if camera == "follow":
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "qbot/base")
        cam.trackbodyid = (
            base if base >= 0 else max(0, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base"))
        )
        cam.distance, cam.elevation, cam.azimuth = 3.2, -55.0, 90.0
        cam.lookat[:] = model.stat.center
        return cam
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.elevation, cam.azimuth = -90.0, 90.0  # straight down, +x to the right, +y up in the image
    if extent is None:
        cam.lookat[:] = model.stat.center
        cam.distance = 1.6 * model.stat.extent
        return cam
    x0, x1, y0, y1 = (float(v) for v in extent)
    cam.lookat[:] = ((x0 + x1) / 2, (y0 + y1) / 2, 0.0)
    # orthographic: the free camera's fovy (the model's) is then the frame's height in metres; the model is
    # the episode's own, and what is seen does not change the physics
    cam.orthographic = 1
    model.vis.global_.fovy = _TOP_MARGIN * max(y1 - y0, (x1 - x0) * size[1] / size[0])
    cam.distance = 2.0 * max(x1 - x0, y1 - y0) + 5.0  # above every obstacle
    return cam
