"""What the video shows besides the scene: the planner's state drawn into the 3D scene, and a HUD of text.

Layers (``--overlay`` takes a comma-separated subset, ``all`` or ``none``; :data:`DEFAULT_LAYERS` without it):

============== ================================================================================================
layer          drawn as
============== ================================================================================================
``trail``      the driven path so far, an orange line on the floor
``path``       the global path (blue line) and its key nodes (blue spheres); redrawn after a re-plan
``goal``       the current sub-goal (magenta sphere) and the goal (green sphere) with its tolerance circle
``scan``       the scan's hits, small red cubes
``rays``       the scan's rays, thin red lines from the robot to each hit (off by default: busy)
``candidates`` the DWA's admissible candidate trajectories (thin, pale cyan, 8 segments each; only kept
               while a video or log is written, at most ``agent.max_candidates_logged``)
``chosen``     the chosen trajectory (bright green, thick)
``movers``     the tracked moving obstacles: a yellow sphere at each tracked hit and its predicted straight path
               over the next :data:`PREDICT_S` seconds
``hud``        text in the top-left corner: simulated time, v, w, the fuzzy weights, the behaviour that drives
               and the DWA's reason; at the end, the outcome, held for one second
============== ================================================================================================

The scene layers are MuJoCo user geoms (``mjv_initGeom`` / ``mjv_connector``) appended to ``mjvScene.geoms``
after ``mjv_updateScene`` and before rendering, never past ``maxgeom`` (the rest are counted as dropped);
lines are GL lines a few pixels wide, so they cost little (``python -m experiments.bench render``). The HUD is
OpenCV text on the rendered frame. :class:`OverlayState` holds what the agent reported at the last control
tick; the video hook (several frames per tick) draws it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from iaco_dwa.errors import ParameterError
from sim.overlay_layers import DEFAULT_LAYERS, LAYERS

__all__ = ["DEFAULT_LAYERS", "LAYERS", "PREDICT_S", "OverlayState", "parse_layers"]

PREDICT_S = 2.0  # how far ahead the movers' predicted paths are drawn [s]

_Z = 0.035  # height of the floor overlays [m] (above the global-path line of sim.render at 0.03 m)
TRAIL_RGBA = (1.0, 0.5, 0.0, 1.0)
PATH_RGBA = (0.1, 0.4, 1.0, 1.0)
SUBGOAL_RGBA = (1.0, 0.0, 1.0, 1.0)
GOAL_RGBA = (0.0, 0.8, 0.1, 1.0)
SCAN_RGBA = (1.0, 0.1, 0.1, 1.0)
RAY_RGBA = (1.0, 0.55, 0.55, 1.0)
CANDIDATE_RGBA = (
    0.55,
    0.88,
    1.0,
    1.0,
)  # pale and thin rather than transparent: MuJoCo sorts transparent geoms
CHOSEN_RGBA = (0.0, 1.0, 0.2, 1.0)
MOVER_RGBA = (1.0, 0.9, 0.0, 1.0)
_OUTCOME_RGB = {"reached": (30, 150, 40)}  # the outcome banner; anything else is red


def parse_layers(text: str | None) -> frozenset[str]:
    """``"trail,scan"`` -> the layers; ``all``, ``none`` or None (the defaults) too.

    Raises:
        ParameterError: an unknown layer (one line naming the layers).
    """
    if text is None:
        return DEFAULT_LAYERS
    words = [w.strip() for w in text.split(",") if w.strip()]
    if words == ["all"]:
        return frozenset(LAYERS)
    if words in (["none"], []):
        return frozenset()
    bad = [w for w in words if w not in LAYERS]
    if bad:
        raise ParameterError(
            f"unknown overlay layer {bad[0]!r}: use all, none or some of {', '.join(LAYERS)}"
        )
    return frozenset(words)


def _circle(c: tuple[float, float], r: float, n: int = 48) -> np.ndarray:
    a = np.linspace(0.0, 2 * math.pi, n + 1)
    return np.column_stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a)])


def _thin(pts: np.ndarray, most: int = 8) -> np.ndarray:
    """At most ``most`` + 1 points of a smooth rollout (its ends kept): a few lines draw it as well as 30."""
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    if len(pts) <= most + 1:
        return pts
    return pts[np.unique(np.linspace(0, len(pts) - 1, most + 1).round().astype(int))]


class _Painter:
    """Appends user geoms to one mjvScene, never past its ``maxgeom``; counts what did not fit."""

    def __init__(self, mj: Any, scene: Any, line_px: float) -> None:
        self.mj, self.scene, self.line_px = mj, scene, line_px
        self.dropped = 0
        self._mat = np.eye(3).ravel()
        self._size = np.zeros(3)

    def _next(self) -> Any:
        s = self.scene
        if s.ngeom >= s.maxgeom:
            self.dropped += 1
            return None
        g = s.geoms[s.ngeom]
        s.ngeom += 1
        return g

    def segments(self, a: np.ndarray, b: np.ndarray, rgba: tuple[float, ...], px: float = 1.0) -> None:
        """Lines from ``a[i]`` to ``b[i]``, (N, 2) world [m] at the overlay height; ``px`` times the base width."""
        mj, kind = self.mj, self.mj.mjtGeom.mjGEOM_LINE
        color = np.asarray(rgba, dtype=np.float32)
        width = self.line_px * px
        pa = np.column_stack([a, np.full(len(a), _Z)])
        pb = np.column_stack([b, np.full(len(b), _Z)])
        for p, q in zip(pa, pb, strict=True):
            g = self._next()
            if g is None:
                self.dropped += len(pa) - 1  # the rest cannot fit either
                return
            mj.mjv_initGeom(g, kind, self._size, p, self._mat, color)
            mj.mjv_connector(g, kind, width, p, q)
            g.castshadow = 0

    def polyline(self, pts: np.ndarray, rgba: tuple[float, ...], px: float = 1.0) -> None:
        pts = np.asarray(pts, dtype=float).reshape(-1, 2)
        if len(pts) > 1:
            self.segments(pts[:-1], pts[1:], rgba, px)

    def spheres(self, pts: np.ndarray, radius: float, rgba: tuple[float, ...], z: float = _Z, box: bool = False
                ) -> None:  # fmt: skip
        """Spheres (or, with ``box``, cubes: 12 triangles instead of hundreds, for the many scan hits)."""
        mj = self.mj
        color = np.asarray(rgba, dtype=np.float32)
        size = np.array([radius, radius, radius])
        kind = mj.mjtGeom.mjGEOM_BOX if box else mj.mjtGeom.mjGEOM_SPHERE
        for x, y in np.asarray(pts, dtype=float).reshape(-1, 2):
            g = self._next()
            if g is None:
                return
            mj.mjv_initGeom(g, kind, size, np.array([x, y, z]), self._mat, color)
            g.castshadow = 0


@dataclass
class OverlayState:
    """What the overlays draw: updated once a control tick (:meth:`update`), drawn on every frame.

    Args:
        layers: The layers to draw (:func:`parse_layers`).
        goal: The goal ``(x, y)`` [m].
        tolerance: The goal tolerance [m] (the circle's radius).
        plan: The global path's key nodes ``(N, 2)`` [m], or None.
        planner: The planner's name (shown in the HUD).
        line_px: Base line width [px].
    """

    layers: frozenset[str]
    goal: tuple[float, float]
    tolerance: float
    plan: np.ndarray | None = None
    planner: str = ""
    line_px: float = 2.0
    t: float = 0.0
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    velocity: tuple[float, float] = (0.0, 0.0)
    action: Any = None
    scan: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    outcome: str = ""
    trail: list[tuple[float, float]] = field(default_factory=list)

    def update(self, t: float, pose: tuple[float, ...], velocity: tuple[float, ...], action: Any,
               scan_points: np.ndarray, plan: np.ndarray | None = None) -> None:  # fmt: skip
        """Take the state of one control tick (``plan``: a new global path after a re-plan)."""
        self.t, self.action = float(t), action
        self.pose = (float(pose[0]), float(pose[1]), float(pose[2]))
        self.velocity = (float(velocity[0]), float(velocity[1]))
        self.scan = np.asarray(scan_points, dtype=float).reshape(-1, 2)
        if plan is not None:
            self.plan = np.asarray(plan, dtype=float).reshape(-1, 2)
        self.add_trail(self.pose[0], self.pose[1])

    def add_trail(self, x: float, y: float) -> None:
        """Extend the driven trail (points closer than 1 cm to the last one are skipped)."""
        if not self.trail or math.hypot(x - self.trail[-1][0], y - self.trail[-1][1]) >= 0.01:
            self.trail.append((x, y))

    def finish(self, t: float, pose: tuple[float, ...], outcome: str) -> None:
        """The episode ended: its last pose and its outcome (the HUD shows it)."""
        self.t, self.outcome = float(t), outcome
        self.pose = (float(pose[0]), float(pose[1]), float(pose[2]))
        self.add_trail(self.pose[0], self.pose[1])

    # --- the scene layers

    def draw_scene(self, mj: Any, scene: Any) -> int:
        """Append this state's geoms to ``scene``; return how many did not fit."""
        p, on, act = _Painter(mj, scene, self.line_px), self.layers, self.action
        if "path" in on and self.plan is not None and len(self.plan) > 1:
            p.polyline(self.plan, PATH_RGBA, 1.5)
            p.spheres(self.plan[1:-1], 0.05, PATH_RGBA)
        if "trail" in on:
            p.polyline(np.array(self.trail), TRAIL_RGBA, 2.0)
        if "goal" in on:
            p.polyline(_circle(self.goal, self.tolerance), GOAL_RGBA, 1.5)
            p.spheres(np.array([self.goal]), 0.07, GOAL_RGBA)
            if act is not None and tuple(act.subgoal) != tuple(self.goal):
                p.spheres(np.array([act.subgoal]), 0.06, SUBGOAL_RGBA)
        if act is not None:
            self._draw_planner(p, act)
        if len(self.scan):
            xy = np.array([self.pose[:2]])
            if "rays" in on:
                p.segments(np.repeat(xy, len(self.scan), axis=0), self.scan, RAY_RGBA, 0.5)
            if "scan" in on:
                p.spheres(self.scan, 0.022, SCAN_RGBA, z=0.1, box=True)
        return p.dropped

    def _draw_planner(self, p: _Painter, act: Any) -> None:
        on = self.layers
        if "candidates" in on and act.candidates is not None:
            for c in act.candidates:
                p.polyline(_thin(c), CANDIDATE_RGBA, 0.5)
        if "chosen" in on and act.chosen is not None:
            p.polyline(act.chosen, CHOSEN_RGBA, 2.5)
        if "movers" in on and act.movers is not None and len(act.movers[0]):
            pts, vel = act.movers
            p.segments(pts, pts + PREDICT_S * vel, MOVER_RGBA, 1.5)
            p.spheres(pts, 0.04, MOVER_RGBA, z=0.1)

    # --- the HUD

    def hud_lines(self) -> list[str]:
        """The HUD's text, one string a line."""
        v, w = self.velocity
        lines = [f"{self.planner}   t {self.t:6.1f} s", f"v {v:+.2f} m/s   w {w:+.2f} rad/s"]
        act = self.action
        if act is not None:
            if act.weights is not None:
                a, b, g = act.weights
                lines.append(f"alpha {a:.2f}  beta {b:.2f}  gamma {g:.2f}")
            lines.append(act.behaviour.replace("_", " "))
            if act.reason and act.reason != "ok":
                lines.append(act.reason[:60])
        return lines

    def draw_hud(self, img: np.ndarray) -> np.ndarray:
        """The frame with the HUD (and, once the episode ended, the outcome banner); ``img`` is RGB."""
        if "hud" not in self.layers:
            return img
        import cv2

        out = np.ascontiguousarray(img).copy()
        h = out.shape[0]
        scale = max(0.35, min(0.7, h / 900))
        thick = 1 if scale < 0.55 else 2
        step = int(26 * scale / 0.6)
        lines = self.hud_lines()
        width = max(cv2.getTextSize(s, cv2.FONT_HERSHEY_SIMPLEX, scale, thick)[0][0] for s in lines)
        x0, y0 = 6, 6
        box = out[y0 : y0 + step * len(lines) + step // 2, x0 : x0 + width + 16]
        box[:] = (box * 0.35).astype(np.uint8)  # a dark, see-through panel behind the text
        for k, s in enumerate(lines):
            cv2.putText(out, s, (x0 + 8, y0 + step * (k + 1)), cv2.FONT_HERSHEY_SIMPLEX, scale,
                        (255, 255, 255), thick, cv2.LINE_AA)  # fmt: skip
        if self.outcome:
            self._banner(cv2, out, scale * 1.6, thick + 1)
        return out

    def _banner(self, cv2: Any, out: np.ndarray, scale: float, thick: int) -> None:
        text = self.outcome.replace("_", " ").upper()
        (tw, th), _ = cv2.getTextSize(text, cv2.FONT_HERSHEY_SIMPLEX, scale, thick)
        h, w = out.shape[:2]
        x, y = (w - tw) // 2, (h + th) // 2
        color = _OUTCOME_RGB.get(self.outcome, (200, 40, 40))
        out[y - th - 12 : y + 12, max(0, x - 16) : x + tw + 16] = color
        cv2.putText(out, text, (x, y), cv2.FONT_HERSHEY_SIMPLEX, scale, (255, 255, 255), thick, cv2.LINE_AA)
