"""Offscreen video of an episode: MuJoCo's renderer to an H.264 mp4 that plays in a browser.

* GL backend: ``MUJOCO_GL`` (``egl`` by default, ``osmesa`` when asked; ``glfw``/``glx`` need a display).
  MuJoCo reads the variable once, when ``mujoco`` is first imported, so it must be set before that: importing
  the package ``sim`` normalises it (:mod:`sim.gl_env`: ``egl`` when unset or empty, lower case), and a mujoco
  imported earlier with another backend is refused with a :class:`RenderError`, not an abort. EGL and
  OSMesa both run on the CPU here (Mesa llvmpipe / softpipe). The GL context is made in the process that
  renders (a context does not survive ``fork``) and every renderer is closed explicitly: one left open at
  exit fails inside the GL library's shutdown.
* A missing or failing backend raises :class:`RenderError` with one line
  (``offscreen rendering unavailable (MUJOCO_GL=egl): ...``); :func:`probe_gl` answers the same question
  without raising, so an episode can decide to run and log without video.
* Video: frames go through the ffmpeg bundled with ``imageio-ffmpeg`` (it has libx264; no system ffmpeg
  needed) as H.264 in yuv420p with ``+faststart`` (the index at the front), which browsers play. The file
  is written under a temporary name and renamed into place when the recorder closes.
* The global path (or any polyline) is drawn into the 3D scene itself, as connector geoms between
  consecutive points (GL lines of a few pixels by default, or capsules of a width in metres), added to
  ``renderer.scene`` after ``update_scene`` and before ``render``, never past ``scene.maxgeom``; so it is
  occluded by the obstacles like a painted line on the floor would be, and needs no image post-processing.
  Overlay geoms cast no shadow. On the CPU, 50 capsules cost about as much as the rest of a 20-box scene
  (31 against 11 ms a 640x480 frame, measured while writing this); 50 lines cost about 2 ms.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from iaco_dwa.errors import IacoDwaError
from sim.gl_env import mujoco_backend

if TYPE_CHECKING:
    import mujoco

__all__ = [
    "GL_BACKENDS",
    "FrameRenderer",
    "GlStatus",
    "Overlay",
    "RenderError",
    "VideoInfo",
    "VideoRecorder",
    "gl_backend",
    "probe_gl",
]

#: The values of MUJOCO_GL this module accepts (egl and osmesa are headless).
GL_BACKENDS = ("egl", "osmesa", "glfw", "glx")

#: A polyline to draw: world points (N, 2) (drawn at ``z = 0.03`` m) or (N, 3) [m], alone (default colour)
#: or with an RGBA colour (4 floats in [0, 1]).
Overlay = np.ndarray | tuple[Any, Sequence[float]]

_PATH_RGBA = (0.1, 0.4, 1.0, 1.0)
_PATH_Z = 0.03  # height of a 2D overlay above the floor [m]


class RenderError(IacoDwaError):
    """Offscreen rendering or video encoding is unavailable or failed."""


def gl_backend() -> str:
    """The GL backend asked for by ``MUJOCO_GL`` (``egl`` when unset).

    Raises:
        RenderError: ``MUJOCO_GL`` names a backend this module cannot use.
    """
    v = os.environ.get("MUJOCO_GL", "").strip().lower() or "egl"
    if v not in GL_BACKENDS:
        raise RenderError(
            f"offscreen rendering unavailable (MUJOCO_GL={v}): unknown backend, use one of {', '.join(GL_BACKENDS)}"
        )
    return v


def _unavailable(backend: str, e: BaseException) -> RenderError:
    first = (str(e).strip().splitlines() or [type(e).__name__])[0]
    return RenderError(f"offscreen rendering unavailable (MUJOCO_GL={backend}): {first}")


def _mujoco() -> Any:
    """Import mujoco after checking the backend (a bad MUJOCO_GL makes the import itself fail)."""
    backend = gl_backend()
    os.environ.setdefault("MUJOCO_GL", backend)
    try:
        import mujoco
    except Exception as e:  # RuntimeError for a bad MUJOCO_GL, ImportError/OSError for a missing library
        raise _unavailable(backend, e) from None
    return mujoco


def _check_imported_backend(backend: str) -> None:
    """Refuse, in one line, a MuJoCo that was imported with another backend than ``MUJOCO_GL`` says now.

    That happens when the caller imported ``mujoco`` before ``sim`` (which sets ``MUJOCO_GL``,
    :mod:`sim.gl_env`): without ``MUJOCO_GL`` MuJoCo chose GLFW, and making a renderer without a display
    aborts the whole process (libc++abi) instead of raising.
    """
    chosen = mujoco_backend()
    if chosen and chosen != backend:
        raise RenderError(
            f"offscreen rendering unavailable (MUJOCO_GL={backend}): mujoco was imported before sim, with the "
            f"{chosen} backend; set MUJOCO_GL={backend} before importing mujoco (or import sim first)"
        )


def _renderer(
    model: Any, width: int, height: int, shadow_size: int | None = None, multisamples: int | None = None
) -> Any:
    """A ``mujoco.Renderer`` (the GL context is created here, in this process) or RenderError.

    The offscreen buffer is grown to the frame size and the shadow map size / multisampling set as asked
    (None keeps the model's) only while the GL context is made, which is when MuJoCo reads them; the model
    is left as it was.
    """
    backend = gl_backend()
    mujoco = _mujoco()
    _check_imported_backend(backend)
    vis, quality = model.vis.global_, model.vis.quality
    saved = (vis.offwidth, vis.offheight, quality.shadowsize, quality.offsamples)
    vis.offwidth, vis.offheight = max(vis.offwidth, width), max(vis.offheight, height)
    if shadow_size is not None:
        quality.shadowsize = shadow_size
    if multisamples is not None:
        quality.offsamples = multisamples
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as e:  # FatalError, RuntimeError, ImportError, OSError from the GL libraries
        raise _unavailable(backend, e) from None
    finally:
        vis.offwidth, vis.offheight, quality.shadowsize, quality.offsamples = saved


@dataclass(frozen=True)
class GlStatus:
    """The answer of :func:`probe_gl`."""

    available: bool
    """True when a frame could be rendered offscreen."""
    backend: str
    """The value of MUJOCO_GL tried."""
    reason: str
    """Empty when available, else the one-line error."""


_PROBE_XML = """
<mujoco>
  <worldbody>
    <light pos="0 0 2"/>
    <geom type="box" size="0.2 0.2 0.2" rgba="1 0 0 1"/>
  </worldbody>
</mujoco>
"""


def probe_gl() -> GlStatus:
    """Try to render one small frame; never raises.

    Makes a GL context in this process and closes it again (a few tens of milliseconds with EGL on the CPU).
    """
    backend = os.environ.get("MUJOCO_GL", "").strip().lower() or "egl"
    try:
        mujoco = _mujoco()
        model = mujoco.MjModel.from_xml_string(_PROBE_XML)
        data = mujoco.MjData(model)
        mujoco.mj_forward(model, data)
        r = _renderer(model, 32, 24)
        try:
            r.update_scene(data)
            img = r.render()
        finally:
            r.close()
        if img.shape != (24, 32, 3) or not img.any():
            return GlStatus(
                False, backend, f"offscreen rendering unavailable (MUJOCO_GL={backend}): blank frame"
            )
    except RenderError as e:
        return GlStatus(False, backend, str(e))
    return GlStatus(True, backend, "")


@dataclass(frozen=True)
class VideoInfo:
    """What a :class:`VideoRecorder` wrote."""

    path: Path
    """The mp4 file."""
    frames: int
    """Frames written."""
    width: int
    """Frame width [px]."""
    height: int
    """Frame height [px]."""
    fps: float
    """Frames per second of the video."""
    overlay_segments_dropped: int
    """Overlay segments not drawn because the scene's geom buffer was full (0 normally)."""


def _overlay(item: Overlay) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(item, tuple):
        pts, rgba = item
    else:
        pts, rgba = item, _PATH_RGBA
    p = np.asarray(pts, dtype=float)
    if p.ndim != 2 or p.shape[1] not in (2, 3) or not np.isfinite(p).all():
        raise RenderError(
            f"an overlay path must be finite (N, 2) or (N, 3) world points [m], got shape {p.shape}"
        )
    if p.shape[1] == 2:
        p = np.column_stack([p, np.full(len(p), _PATH_Z)])
    c = np.asarray(rgba, dtype=np.float32)
    if c.shape != (4,):
        raise RenderError(f"an overlay colour must be 4 floats (RGBA), got {rgba!r}")
    return p, c


class VideoRecorder:
    """Renders frames of a MuJoCo model offscreen into an H.264 mp4 (a context manager).

    Args:
        model: The ``mujoco.MjModel`` to render (its offscreen buffer is grown to the frame size if smaller).
        path: The mp4 file to write.
        camera: A camera name (:mod:`sim.cameras`: ``top``, ``follow``, ``chase``, ``head`` or a camera of the
            model); ``"top"`` is a free camera straight above the scene (above ``extent`` when given).
        width, height: Frame size [px], even numbers (yuv420p halves the chroma resolution).
        fps: Frames per second of the video (the caller decides which physics states become frames).
        path_style: ``"line"`` (GL lines, ``max(2, width // 160)`` pixels wide) or ``"capsule"``.
        path_width: Radius of the capsules of ``path_style="capsule"`` [m].
        shadow_size: Shadow map size [px] (0: no shadows; None: the model's, MuJoCo's default 4096).
        multisamples: Multisample anti-aliasing samples (None: the model's, default 4).
            On the CPU (Mesa llvmpipe) the shadow map dominates: a 20-box scene from above rendered at
            640x480 in about 12 frames/s with 4096 and 4 samples, 36 with 1024 and none, 116 without shadows
            (bench_log); seen from above the difference is slight, hence the defaults.
        extent: ``(x0, x1, y0, y1)`` [m] the ``top`` camera must show (None: the model's extent).

    Raises:
        RenderError: No usable GL backend, an unknown camera, a bad size, or ffmpeg cannot start.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        path: str | Path,
        camera: str = "top",
        width: int = 640,
        height: int = 480,
        fps: float = 30,
        path_style: str = "line",
        path_width: float = 0.03,
        shadow_size: int | None = 1024,
        multisamples: int | None = 0,
        extent: tuple[float, float, float, float] | None = None,
    ) -> None:
        for name, v in (("width", width), ("height", height)):
            if not isinstance(v, int) or v < 16 or v % 2:
                raise RenderError(f"video {name} must be an even number of pixels >= 16, got {v!r}")
        if not (isinstance(fps, int | float) and 0 < fps <= 240):
            raise RenderError(f"video fps must be in (0, 240], got {fps!r}")
        self.path = Path(path)
        folder = self.path.parent if str(self.path.parent) else Path(".")
        if not folder.is_dir():
            raise RenderError(f"{self.path}: the folder {folder} does not exist")
        if self.path.exists() and not self.path.is_file():
            raise RenderError(f"{self.path}: is not a regular file; the video never replaces it")
        self.width, self.height, self.fps = width, height, float(fps)
        if path_style not in ("line", "capsule"):
            raise RenderError(f"path_style must be 'line' or 'capsule', got {path_style!r}")
        self.path_style = path_style
        self.path_width = float(path_width) if path_style == "capsule" else float(max(2, width // 160))
        self._mj = _mujoco()
        self._model = model
        from sim.cameras import resolve_camera

        self._cam = resolve_camera(self._mj, model, camera, extent, (width, height))
        self.frames = 0
        self.dropped = 0
        self._renderer = _renderer(model, width, height, shadow_size, multisamples)
        self._tmp = self.path.with_name(f".{self.path.stem}.partial{self.path.suffix or '.mp4'}")
        try:
            import imageio_ffmpeg

            self._writer = imageio_ffmpeg.write_frames(
                str(self._tmp),
                (width, height),
                pix_fmt_in="rgb24",
                pix_fmt_out="yuv420p",
                fps=self.fps,
                codec="libx264",
                quality=None,
                macro_block_size=2,
                output_params=["-crf", "20", "-preset", "veryfast", "-movflags", "+faststart"],
            )
            self._writer.send(None)  # start ffmpeg now, so a failure shows here and not at the first frame
            # imageio-ffmpeg does not look at ffmpeg's exit status: keep the process to check it in close()
            gen_frame = getattr(self._writer, "gi_frame", None)
            self._proc = gen_frame.f_locals.get("p") if gen_frame is not None else None
        except BaseException as e:  # also Ctrl-C / SIGTERM while ffmpeg starts: no partial file stays
            self._abandon()
            if not isinstance(e, Exception):
                raise
            raise RenderError(f"{self.path}: cannot start the video encoder ({e})") from None
        self._closed = False
        self.info: VideoInfo | None = None

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        self.close()

    def _draw(self, overlays: Sequence[Overlay]) -> None:
        scene = self._renderer.scene
        mj = self._mj
        size = np.zeros(3)
        mat = np.eye(3).ravel()
        kind = mj.mjtGeom.mjGEOM_CAPSULE if self.path_style == "capsule" else mj.mjtGeom.mjGEOM_LINE
        for item in overlays:
            pts, rgba = _overlay(item)
            segments = len(pts) - 1
            fit = max(0, min(segments, scene.maxgeom - scene.ngeom))  # never write past the geom buffer
            self.dropped += max(0, segments - fit)
            for i in range(fit):
                g = scene.geoms[scene.ngeom]
                mj.mjv_initGeom(g, kind, size, pts[i], mat, rgba)
                mj.mjv_connector(g, kind, self.path_width, pts[i], pts[i + 1])
                g.castshadow = 0
                scene.ngeom += 1

    def frame_due(self, t: float) -> bool:
        """Whether the simulated time ``t`` [s] has reached the next frame, ``frames / fps``.

        An episode loop that calls ``if rec.frame_due(data.time): rec.add_frame(data)`` every control tick
        gets a video in simulated real time (as long as ticks are at least as frequent as frames).
        """
        return t >= self.frames / self.fps - 1e-9

    def add_frame(
        self,
        data: mujoco.MjData,
        overlay_paths: Sequence[Overlay] = (),
        scene_hook: Callable[[Any], int] | None = None,
        image_hook: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> np.ndarray:
        """Render the current state of ``data`` with the overlay paths and append it to the video.

        Args:
            data: The state to render.
            overlay_paths: Polylines to draw into the scene.
            scene_hook: Called with the ``mjvScene`` after ``mjv_updateScene`` (and the overlay paths), before
                rendering: it adds its own geoms (never past ``maxgeom``) and returns how many it had to drop.
            image_hook: Called with the rendered RGB frame; returns the frame to write (e.g. with text on it).

        Returns:
            The frame, (height, width, 3) uint8 RGB.
        """
        if self._closed:
            raise RenderError(f"{self.path}: the video recorder is closed already")
        img = self.render_frame(data, overlay_paths, scene_hook, image_hook)
        try:
            self._writer.send(np.ascontiguousarray(img))
        except Exception as e:
            raise RenderError(f"{self.path}: the video encoder failed ({e})") from None
        self.frames += 1
        return img

    def discard(self) -> None:
        """Stop without a video (an interrupted episode): close ffmpeg and the renderer, remove the partial file.

        An earlier file at ``path`` is left as it was.
        """
        if self._closed:
            return
        self._closed = True
        self._abandon()

    def _abandon(self) -> None:
        """Close ffmpeg (if it was started) and the renderer, and remove the partial file."""
        try:
            writer = getattr(self, "_writer", None)
            if writer is not None:
                writer.close()
        except Exception:
            pass
        finally:
            self._renderer.close()
            self._tmp.unlink(missing_ok=True)

    def render_frame(
        self,
        data: mujoco.MjData,
        overlay_paths: Sequence[Overlay] = (),
        scene_hook: Callable[[Any], int] | None = None,
        image_hook: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> np.ndarray:
        """Render a frame as :meth:`add_frame` does, without appending it to the video (for benches)."""
        self._renderer.update_scene(data, camera=self._cam)
        self._draw(overlay_paths)
        if scene_hook is not None:
            self.dropped += int(scene_hook(self._renderer.scene))
        img = self._renderer.render()
        return img if image_hook is None else image_hook(img)

    def close(self) -> VideoInfo:
        """Finish the mp4, close the renderer (always) and rename the file into place.

        Raises:
            RenderError: ffmpeg failed (a full disk: "Error writing trailer"); the partial file is removed and
                an earlier file at ``path`` is left as it was.
        """
        if self._closed:
            if self.info is None:
                raise RenderError(f"{self.path}: the video was discarded or failed; nothing was written")
            return self.info
        self._closed = True
        try:
            self._writer.close()
        except Exception as e:
            self._tmp.unlink(missing_ok=True)
            raise RenderError(f"{self.path}: the video encoder failed ({e})") from None
        finally:
            self._renderer.close()
        code = getattr(self._proc, "returncode", 0)
        if code not in (0, None) or (self.frames and not self._tmp.is_file()):
            self._tmp.unlink(missing_ok=True)  # e.g. "Error writing trailer" on a full disk
            raise RenderError(
                f"{self.path}: the video encoder failed (ffmpeg exit code {code}); no video written"
            )
        if self.frames == 0:
            self._tmp.unlink(missing_ok=True)
        else:
            try:
                os.replace(self._tmp, self.path)
            except OSError as e:
                self._tmp.unlink(missing_ok=True)
                raise RenderError(
                    f"{self.path}: cannot move the video into place ({e.strerror or e})"
                ) from None
        self.info = VideoInfo(self.path, self.frames, self.width, self.height, self.fps, self.dropped)
        return self.info


class FrameRenderer:
    """RGB frames of a model's current state, offscreen (Gymnasium's ``render_mode="rgb_array"``).

    The GL context is made here, in this process (none survives ``fork``), and :meth:`close` releases it:
    close every renderer before the process exits (see the module docstring).

    Args:
        model: The ``mujoco.MjModel``.
        camera: A camera name of the model (``"top"`` falls back to a free camera above the scene).
        width, height: Frame size [px].
        shadow_size, multisamples: As :class:`VideoRecorder`'s.

    Raises:
        RenderError: No usable GL backend or an unknown camera.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        camera: str = "top",
        width: int = 480,
        height: int = 480,
        shadow_size: int | None = 1024,
        multisamples: int | None = 0,
    ) -> None:
        from sim.cameras import resolve_camera

        self._mj = _mujoco()
        self._cam = resolve_camera(self._mj, model, camera, None, (width, height))
        self._renderer: Any = _renderer(model, width, height, shadow_size, multisamples)

    def render(self, data: mujoco.MjData) -> np.ndarray:
        """The frame of ``data`` now, ``(height, width, 3)`` uint8 RGB (a new array)."""
        if self._renderer is None:
            raise RenderError("the frame renderer is closed already")
        self._renderer.update_scene(data, camera=self._cam)
        return np.array(self._renderer.render(), dtype=np.uint8)

    def close(self) -> None:
        """Release the GL context (again: nothing)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
