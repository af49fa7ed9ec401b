"""Evade's ramped ranking (``Evade(ramped=True)``, off by default): a candidate's first contact along the path the
robot takes by holding the acceleration its command starts, rather than along a constant arc (issue 19,
DynaBARN world 54 as published)."""

from __future__ import annotations

import math

import numpy as np

from iaco_dwa.dwa.moving import Evade, moving_clearance, ramped_first_contact
from iaco_dwa.dwa.obstacles import MovingPoints
from iaco_dwa.dwa.params import DWAParams, RobotState

# the QBot's limits (sim.dynabarn.QBOT_LIMITS), without reverse
PARAMS = DWAParams(v_max=0.7, v_min=0.0, accel_v=0.5, w_max=math.pi, accel_w=3.5, dt=0.1, horizon=3.0)
STATE = RobotState(0.0, 0.0, 0.0, 0.5, 0.0)  # heading +x at 0.5 m/s
# a cylinder (radius 0.5 m) ahead on the right, crossing to the left and towards the robot
MOVER = MovingPoints(np.array([[2.5, -1.5]]), np.array([[-1.0, 1.0]]), radius=0.5)


def _window() -> tuple[np.ndarray, np.ndarray]:
    vs = np.linspace(STATE.v - PARAMS.accel_v * PARAMS.dt, STATE.v + PARAMS.accel_v * PARAMS.dt, 3)
    ws = np.linspace(STATE.w - PARAMS.accel_w * PARAMS.dt, STATE.w + PARAMS.accel_w * PARAMS.dt, 15)
    v, w = np.meshgrid(vs, ws)
    return v.ravel(), w.ravel()


def _held_min_gap(v1: float, w1: float, t_end: float = 3.0, h: float = 1e-3) -> float:
    """Smallest robot-to-cylinder surface gap [m] when the robot holds the acceleration that takes it from STATE
    to ``(v1, w1)`` in one tick (clipped at the limits), integrated finely, against the cylinder's true motion."""
    a_v, a_w = (v1 - STATE.v) / PARAMS.dt, (w1 - STATE.w) / PARAMS.dt
    x, y, yaw, v, w = STATE.x, STATE.y, STATE.yaw, STATE.v, STATE.w
    gap = math.inf
    for k in range(round(t_end / h) + 1):
        t = k * h
        c = MOVER.points[0] + MOVER.velocities[0] * t
        gap = min(gap, math.hypot(x - c[0], y - c[1]) - MOVER.radius - PARAMS.robot_radius)
        v = min(max(v + a_v * h, 0.0), PARAMS.v_max)
        w = min(max(w + a_w * h, -PARAMS.w_max), PARAMS.w_max)
        yaw += w * h
        x, y = x + v * h * math.cos(yaw), y + v * h * math.sin(yaw)
    return gap


def test_ramped_ranking_turns_the_way_out_where_constant_arcs_point_the_wrong_way() -> None:
    v, w = _window()
    clearance, first = moving_clearance(STATE, v, w, PARAMS, MOVER)
    assert np.isfinite(first).all()  # every constant arc of the window meets the cylinder: Evade applies
    arc_key = np.where(first <= 3.0 + 1e-9, first, math.inf)
    # the constant arcs' ranking (Evade's without the ramp): the latest first contact, then the clearance
    best = np.flatnonzero(arc_key == arc_key.max())
    i_arc = int(best[np.argmax(clearance[best])])
    ramp, _ = ramped_first_contact(STATE, v, w, PARAMS, MOVER)
    key = np.where(ramp == ramp.max(), arc_key, -np.inf)
    best = np.flatnonzero(key == key.max())
    i_ramp = int(best[np.argmax(clearance[best])])
    # the arcs say turn left; held, that turn still meets the cylinder
    assert w[i_arc] > 0.0
    assert _held_min_gap(float(v[i_arc]), float(w[i_arc])) < 0.0
    # the ramp says turn right, and a right turn that keeps tightening clears the cylinder's true motion
    assert w[i_ramp] < 0.0 and math.isinf(ramp[i_ramp])
    assert _held_min_gap(float(v[i_ramp]), float(w[i_ramp])) > 0.0


def test_ramped_first_contact_matches_constant_arcs_when_the_command_holds() -> None:
    # a command equal to the state asks no acceleration: its ramp is the constant arc
    st = RobotState(0.0, 0.0, 0.0, 0.5, 0.2)
    _, first = moving_clearance(st, np.array([0.5]), np.array([0.2]), PARAMS, MOVER)
    ramp, _ = ramped_first_contact(st, np.array([0.5]), np.array([0.2]), PARAMS, MOVER)
    assert abs(float(ramp[0]) - float(first[0])) <= PARAMS.moving_step + 1e-9


def test_ramped_ranking_is_off_by_default() -> None:
    assert Evade().ramped is False
