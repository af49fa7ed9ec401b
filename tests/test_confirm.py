"""Hits confirmed in k of the last n scans before the obstacle memory (sim/agents/confirm.py), and the phantom
returns of fault ``range_spurious`` (sim/spurious.py) that the confirmation is for."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from iaco_dwa.errors import ParameterError
from sim.agents.config import AgentConfig
from sim.agents.confirm import HitConfirmation
from sim.agents.perception import Perception
from sim.scenarios import get_scenario
from sim.sensors import Scan
from sim.spurious import add_spurious

WALL = np.array([[1.025, y] for y in np.arange(-0.475, 0.5, 0.1)])  # one per 5 cm voxel of the memory


def test_off_passes_every_hit() -> None:
    f = HitConfirmation()
    out = f.filter(WALL)
    assert np.array_equal(out, WALL)


def test_a_hit_seen_once_is_dropped_and_a_still_one_passes_on_the_kth_scan() -> None:
    f = HitConfirmation(k=3, n=5, cell=0.1)
    phantom = np.array([[2.3, 1.7]])
    assert len(f.filter(np.vstack([WALL, phantom]))) == 0  # scan 1: nothing confirmed yet
    assert len(f.filter(WALL + 0.01)) == 0  # scan 2: seen twice
    out = f.filter(WALL + 0.02)  # scan 3: the wall (moved 2 cm, the same or a neighbour cell) three times
    assert len(out) == len(WALL)
    assert not np.isin(out[:, 0], [2.3]).any()
    # the phantom, alone once more, is never confirmed: its first sighting falls out of the last 5 scans
    for _ in range(3):
        f.filter(WALL)
    assert len(f.filter(phantom)) == 0


def test_a_neighbouring_cell_counts_a_farther_one_does_not() -> None:
    f = HitConfirmation(k=2, n=2, cell=0.1)
    f.filter(np.array([[0.05, 0.05]]))
    assert len(f.filter(np.array([[0.15, 0.15]]))) == 1  # the diagonal neighbour cell
    f2 = HitConfirmation(k=2, n=2, cell=0.1)
    f2.filter(np.array([[0.05, 0.05]]))
    assert len(f2.filter(np.array([[0.25, 0.05]]))) == 0  # two cells away


@pytest.mark.parametrize(("k", "n"), [(0, 3), (4, 3), (2.5, 3)])
def test_bad_confirmation_is_rejected(k: float, n: int) -> None:
    with pytest.raises(ParameterError, match="confirm_k"):
        AgentConfig(confirm_k=k, confirm_n=n)  # type: ignore[arg-type]


def test_perception_without_confirmation_remembers_every_hit() -> None:
    grid = get_scenario("carton_room").grid
    off = Perception(AgentConfig(), grid)
    on = Perception(AgentConfig(confirm_k=2, confirm_n=3), grid)
    p1 = off.perceive(0.0, WALL, (0.0, 0.0), (3.0, 0.0))
    p2 = on.perceive(0.0, WALL, (0.0, 0.0), (3.0, 0.0))
    assert len(p1.remembered) == len(WALL) and len(p2.remembered) == 0
    assert len(on.perceive(0.1, WALL, (0.0, 0.0), (3.0, 0.0)).remembered) == len(WALL)


def _scan(n: int = 8) -> Scan:
    angles = np.radians(np.arange(n) * 360.0 / n - 180.0)
    ranges = np.full(n, 2.0)
    valid = np.ones(n, dtype=bool)
    valid[3] = False
    ranges[3] = np.inf
    pts = np.stack([2.0 * np.cos(angles[valid]), 2.0 * np.sin(angles[valid])], axis=1)
    return Scan(
        time=1.0, origin=(0.0, 0.0), yaw=0.0, angles=angles, ranges=ranges, valid=valid, points_world=pts
    )


def test_phantom_hits_lie_on_their_ray_short_of_the_truth() -> None:
    scan = _scan(360)
    assert add_spurious(scan, 0.0, 0.5, 6.0, np.random.default_rng(0)) is scan
    out = add_spurious(scan, 0.3, 0.5, 6.0, np.random.default_rng(1))
    changed = np.flatnonzero(out.ranges != scan.ranges)
    assert 60 < len(changed) < 160  # about 30 % of 360
    assert (out.ranges[changed] >= 0.5).all()
    assert (out.ranges[changed[changed != 3]] <= 2.0).all() and out.valid[changed].all()
    # points in ray order: every valid ray's point at its range along its direction
    ang = out.angles[out.valid]
    r = out.ranges[out.valid]
    assert np.allclose(out.points_world, np.stack([r * np.cos(ang), r * np.sin(ang)], axis=1))
    assert len(out.points_world) == int(out.valid.sum())


def test_a_ray_that_saw_nothing_gets_a_phantom_below_the_maximum_range() -> None:
    scan = _scan(8)
    out = add_spurious(scan, 0.999, 0.5, 6.0, np.random.default_rng(2))
    assert out.valid[3] and 0.5 <= out.ranges[3] < 6.0


def test_spurious_parameter_is_checked() -> None:
    from sim.faults import FaultParams

    with pytest.raises(ParameterError, match="range_spurious"):
        FaultParams(range_spurious=1.0)
    assert FaultParams(range_spurious=0.01).any
    assert replace(FaultParams(), range_spurious=0.0) == FaultParams()
    assert math.isclose(FaultParams(range_spurious=0.25).range_spurious, 0.25)


def test_the_block_search_equals_the_neighbour_membership_test() -> None:
    """The confirmation keeps each past scan as its cells' 3 x 3 blocks and searches them once a scan; the
    same hits must pass as with the direct test (any of a hit's 9 neighbour cells in a past scan)."""
    import numpy as np

    from sim.agents.confirm import _DI, _DJ, _ROW, HitConfirmation

    rng = np.random.default_rng(7)
    for k, n in ((2, 3), (3, 5), (4, 4)):
        conf = HitConfirmation(k, n, 0.1)
        past: list[np.ndarray] = []
        for _ in range(40):
            pts = rng.uniform(-1.0, 1.0, size=(int(rng.integers(0, 60)), 2))
            ij = np.floor(pts / 0.1).astype(np.int64)
            around = (ij[:, 0, None] + _DI[None, :]) * _ROW + (ij[:, 1, None] + _DJ[None, :])
            seen = np.ones(len(pts), dtype=np.int64)
            for p in past[max(0, len(past) - (n - 1)) :] if n > 1 else []:
                seen += np.isin(around, p).any(axis=1)
            want = pts[seen >= k]
            assert np.array_equal(conf.filter(pts), want)
            past.append(np.unique(ij[:, 0] * _ROW + ij[:, 1]))
