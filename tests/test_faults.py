"""Faults during a run (sim/faults.py): each ends the episode cleanly within its limit and is logged."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from sim.episode import OUTCOMES, run_episode
from sim.faults import FaultParams, FaultSchedule
from sim.log import read_log
from sim.scenarios import get_scenario
from sim.sensors import RangeRingParams, Scan

CLEAN = set(OUTCOMES) - {"no_path"}


def _run(
    params: dict[str, object], tmp_path: Path, outcome: str, limit: float = 40.0, profile: str | None = None
):  # type: ignore[no-untyped-def]
    """One carton-room episode with faults; its outcome must be exactly ``outcome`` (seed 0)."""
    s = get_scenario("carton_room")
    s = s.with_(params=params, time_limit=limit)
    if profile is not None:
        s = s.with_(profile=profile)
    log = tmp_path / "f.mcap"
    r = run_episode(s, log=log)
    assert r.outcome in CLEAN and r.time <= limit + 1e-6
    assert r.outcome == outcome
    return r, read_log(log).events


def test_fault_params_are_validated() -> None:
    for bad in (
        {"range_dropout": 1.0},
        {"push_force": -1.0},
        {"torque_cut_factor": 1.5},
        {"stall_wheel": "middle"},
        {"slip_patches": ((1.0, 0.0, 0.0, 1.0),)},
        {"push_at": math.nan},
    ):
        with pytest.raises(ParameterError, match="FaultParams"):
            FaultParams(**bad)  # type: ignore[arg-type]
    assert not FaultParams().any and FaultParams(push_force=1.0, push_at=2.0).any


def test_noise_and_dropout_combine_with_the_ring() -> None:
    ring = RangeRingParams(noise_std=0.03, dropout=0.5)
    got = FaultParams(range_noise=0.04, range_dropout=0.5).scan_params(ring)
    assert got.noise_std == pytest.approx(0.05) and got.dropout == pytest.approx(0.75)
    assert FaultParams().scan_params(ring) is ring


def test_dead_sector_blanks_exactly_its_rays() -> None:
    angles = np.radians(np.arange(-180, 180, 45.0))  # 8 rays
    ranges = np.arange(1.0, 9.0)
    valid = np.ones(8, dtype=bool)
    valid[7] = False  # ray at 135 deg saw nothing
    pts = np.stack([ranges[valid], np.zeros(7)], axis=1)
    scan = Scan(time=1.0, origin=(0.0, 0.0), yaw=0.0, angles=angles, ranges=np.where(valid, ranges, np.inf),
                valid=valid, points_world=pts)  # fmt: skip
    f = FaultSchedule(FaultParams(dead_centre=math.pi, dead_width=math.radians(100)))
    out = f.filter_scan(scan)
    # rays at -180 and -135 deg are within 50 deg of 180 deg; 135 deg too, but it was invalid already
    assert out.valid.tolist() == [False, False, True, True, True, True, True, False]
    assert out.points_world[:, 0].tolist() == [3.0, 4.0, 5.0, 6.0, 7.0]
    late = FaultSchedule(FaultParams(dead_width=1.0, dead_from=2.0)).filter_scan(scan)
    assert late is scan


def test_range_noise_and_dropout_episode(tmp_path: Path) -> None:
    # light noise: still reached
    _run({"fault.range_noise": 0.02, "fault.range_dropout": 0.1}, tmp_path, "reached")
    # heavy noise (5 cm, 30 % of the beams lost): still reached, and the logged scans show the dropout
    (tmp_path / "heavy").mkdir()
    _run({"fault.range_noise": 0.05, "fault.range_dropout": 0.3}, tmp_path / "heavy", "reached")
    scans = [np.asarray(m.ranges) for _, m in read_log(tmp_path / "heavy" / "f.mcap").messages("/scan")]
    lost = np.mean([np.mean(~np.isfinite(s)) for s in scans])
    assert lost > 0.25


def test_dead_sector_episode(tmp_path: Path) -> None:
    _, events = _run({"fault.dead_width": 1.5, "fault.dead_from": 2.0}, tmp_path, "reached")
    (ev,) = [e for e in events if e.name == "fault_dead_sector"]
    assert ev.t == pytest.approx(2.0) and "86 deg" in ev.text


def test_wheel_slip_episode(tmp_path: Path) -> None:
    # skidding on friction 0.05 it gets through (seed 0; another seed may hit a carton: a clean collision)
    _, events = _run({"fault.slip_patches": [[0.3, -0.5, 1.2, 1.5]], "fault.slip_friction": 0.05}, tmp_path,
                     "reached")  # fmt: skip
    slips = [e for e in events if e.name == "fault_slip"]
    assert slips and slips[0].text.startswith("wheel slip on")  # the log says when it drove onto the patch
    assert len(slips) >= 2 and not slips[1].text.startswith("wheel slip on")  # and when it left it


def test_torque_cut_episode(tmp_path: Path) -> None:
    _, events = _run({"fault.torque_cut_at": 3.0, "fault.torque_cut_factor": 0.2}, tmp_path, "reached")
    (ev,) = [e for e in events if e.name == "fault_torque_cut"]
    assert ev.t == pytest.approx(3.0) and "0.070 N m" in ev.text  # 20 % of 0.35 N m


def test_push_episode(tmp_path: Path) -> None:
    quiet, _ = _run({}, tmp_path, "reached")
    r, events = _run({"fault.push_at": 5.0, "fault.push_force": 30.0, "fault.push_direction": -math.pi / 2},
                     tmp_path, "reached")  # fmt: skip
    start = [e.t for e in events if e.name == "fault_push"]
    end = [e.t for e in events if e.name == "fault_push_end"]
    assert start == [pytest.approx(5.0)] and end == [pytest.approx(5.3)]
    k = int(np.searchsorted(r.trajectory[:, 0], 5.6))
    # pushed towards -y: half a second later the robot is well south of where it was without the push
    assert r.trajectory[k, 2] < quiet.trajectory[k, 2] - 0.05


def test_stalled_wheel_episode(tmp_path: Path) -> None:
    stall = {"fault.stall_wheel": "left", "fault.stall_at": 2.0}
    r, events = _run(stall, tmp_path, "stuck", limit=40.0, profile="paper")
    # the paper's IDWA, pivoting about the stalled wheel, never stands still, but never leaves a 0.3 m disc
    # either: the second stuck rule ends it 30 s after it last left a 0.3 m disc (it had barely moved before the
    # stall) (the first rule would have ended it at about 17 s)
    assert r.outcome == "stuck" and 30.0 < r.time == r.trajectory[-1, 0] < 36.0
    assert (
        np.abs(r.trajectory[-50:, 5]).mean() > 0.1
    )  # still turning in its last 5 s (columns t, x, y, yaw, v, w)
    assert [e.name for e in events].count("fault_stall") == 1
    assert r.outcome in [e.name for e in events]  # the end is logged
    # the default profile turns on the spot towards its aim, which a stalled wheel turns into a pivot too tight
    # to leave the 0.1 m disc: the first rule ends it 15 s after it last left that disc
    d, _ = _run(stall, tmp_path, "stuck", limit=40.0)
    assert 15.0 < d.time < 18.0 and d.behaviours.get("turn_on_spot", 0) > 0
