"""Grid maps: conversions, loaders and their errors, inflation, exact clearance."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from iaco_dwa.benchmarks import classic_20x20
from iaco_dwa.errors import MapError
from iaco_dwa.grid import GridMap, load_map, parse_map_text


def test_cell_world_round_trip_matches_design_convention() -> None:
    g = GridMap(np.zeros((4, 6), bool), resolution=0.5, origin=(-1.0, 2.0))
    # cell (r, c) centre = (ox + (c + .5) res, oy + (H - r - .5) res)
    assert g.cell_to_world((0, 0)) == pytest.approx((-0.75, 3.75))
    assert g.cell_to_world((3, 5)) == pytest.approx((1.75, 2.25))
    cells = np.array([[r, c] for r in range(4) for c in range(6)])
    assert (g.world_to_cell(g.cell_to_world(cells)) == cells).all()


def test_classic_map_start_goal_are_the_papers_points() -> None:
    g = classic_20x20()
    assert g.occupancy.sum() == 118
    assert g.cell_to_world((0, 0)) == pytest.approx((0.5, 19.5))
    assert g.cell_to_world((19, 19)) == pytest.approx((19.5, 0.5))


def test_classic_map_matches_shared_file(benchmarks) -> None:
    g = load_map(benchmarks / "classic_aco_20x20.map")
    assert (g.occupancy == classic_20x20().occupancy).all()


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "empty"),
        ("   \n\n", "empty"),
        ("0 1 0\n0 1\n", "line 2: ragged row"),
        ("..@\n.@\n", "line 2: ragged row of 2 characters"),
        ("..@\n.x@\n", "line 2, column 2: unknown map character 'x'"),
        ("0 1 0\n0 2 0\n", "line 2, entry 2: expected 0 or 1"),
        ("type octile\nheight 2\nwidth 3\nmap\n...\n.x.\n", "line 6, column 2: unknown map character 'x'"),
        ("type octile\nheight 2\nwidth 3\nmap\n...\n..\n", "line 6: expected 3 characters"),
        ("type octile\nheight 3\nwidth 3\nmap\n...\n...\n", "height 3, but 2 map line"),
        ("type octile\nwidth 3\nmap\n...\n", "no 'height' line"),
        ("type octile\nheight 2\nwidth 2\n..\n..\n", "expected 'key value'"),
    ],
)
def test_malformed_maps_name_the_line(text: str, message: str) -> None:
    with pytest.raises(MapError, match="bad.map") as e:
        parse_map_text(text, source="bad.map")
    assert message in str(e.value)


def test_load_map_errors_name_the_file(tmp_path) -> None:
    with pytest.raises(MapError, match="no such map file"):
        load_map(tmp_path / "missing.map")
    binary = tmp_path / "bin.map"
    binary.write_bytes(b"\xff\xfe\x00\x01")
    with pytest.raises(MapError, match="bin.map: not a text file"):
        load_map(binary)
    with pytest.raises(MapError, match="is a directory"):
        load_map(tmp_path)


def test_matrix_formats() -> None:
    a = parse_map_text("0 1\n1 0\n").occupancy
    b = parse_map_text("0,1\n1,0\n").occupancy
    c = parse_map_text("01\n10\n").occupancy
    assert (a == b).all() and (b == c).all()
    assert a.tolist() == [[False, True], [True, False]]


def test_check_cell_messages() -> None:
    g = GridMap.from_strings(["..", ".@"], name="m")
    assert g.check_cell((0, 1)) == (0, 1)
    with pytest.raises(MapError, match=r"m: start \(row 2, col 0\) is outside the 2x2 map"):
        g.check_cell((2, 0), "start")
    with pytest.raises(MapError, match=r"goal \(row 1, col 1\) is inside an obstacle"):
        g.check_cell((1, 1), "goal")
    with pytest.raises(MapError, match="outside the map"):
        g.check_point((5.0, 0.5), "start")


def test_invalid_grid_values() -> None:
    with pytest.raises(MapError, match="empty"):
        GridMap(np.zeros((0, 3), bool))
    with pytest.raises(MapError, match="resolution"):
        GridMap(np.zeros((2, 2), bool), resolution=-1.0)
    with pytest.raises(MapError, match="resolution"):
        GridMap(np.zeros((2, 2), bool), resolution=float("nan"))


def test_inflation_is_exact_for_squares() -> None:
    g = GridMap(np.zeros((9, 9), bool), resolution=1.0).with_occupancy(np.pad(np.ones((1, 1), bool), 4))
    # a radius just over 0.5 blocks the 4 orthogonal neighbours (edge gap 0.5) but not diagonal ones
    # (corner gap hypot(0.5, 0.5) = 0.707)
    inf = g.inflate(0.51, edges=False).occupancy
    assert inf.sum() == 5
    inf = g.inflate(0.71, edges=False).occupancy
    assert inf.sum() == 9
    assert g.inflate(0.0).occupancy.sum() == 1
    edged = GridMap(np.zeros((3, 3), bool)).inflate(0.6)
    assert edged.occupancy.sum() == 8  # only the centre cell is 1.5 m from every edge


def test_segment_clearance_exact_values() -> None:
    g = GridMap.from_strings(["...", ".@.", "..."])  # obstacle square [1, 2] x [1, 2]
    assert g.segment_clearance((0.5, 0.5), (2.5, 0.5), edges=False) == pytest.approx(0.5)
    assert g.segment_clearance((0.2, 0.2), (0.2, 2.8), edges=False) == pytest.approx(0.8)
    assert g.segment_clearance((0.0, 0.0), (1.0, 1.0), edges=False) == pytest.approx(
        0.0
    )  # touches the corner
    assert g.segment_clearance((0.5, 1.5), (2.5, 1.5), edges=False) == 0.0  # crosses
    assert g.segment_clearance((1.6, 3.0), (3.0, 1.6), edges=False) == pytest.approx(0.6 / math.sqrt(2))
    # the map edge is a wall by default
    assert g.segment_clearance((0.2, 0.2), (0.2, 2.8)) == pytest.approx(0.2)
    assert g.line_of_sight((0.5, 0.5), (2.5, 0.5), clearance=0.4, edges=False)
    assert not g.line_of_sight((0.5, 0.5), (2.5, 0.5), clearance=0.6, edges=False)
    assert not g.line_of_sight((0.0, 0.0), (1.0, 1.0), edges=False)


@given(
    st.lists(st.lists(st.booleans(), min_size=6, max_size=6), min_size=6, max_size=6),
    st.tuples(*[st.floats(0.01, 5.99)] * 4),
)
def test_segment_clearance_agrees_with_dense_sampling(rows, pts) -> None:
    g = GridMap(np.array(rows, bool))
    p, q = np.array(pts[:2]), np.array(pts[2:])
    exact = g.segment_clearance(p, q, edges=False)
    t = np.linspace(0, 1, 2001)[:, None]
    samples = p + t * (q - p)
    occ = np.argwhere(g.occupancy)
    if occ.size == 0:
        assert math.isinf(exact)
        return
    lo = g.cell_to_world(occ) - 0.5
    hi = lo + 1.0
    gap = np.maximum(np.maximum(lo[None] - samples[:, None], samples[:, None] - hi[None]), 0)
    sampled = np.hypot(gap[..., 0], gap[..., 1]).min()
    step = np.linalg.norm(q - p) / 2000
    assert exact <= sampled + 1e-9
    assert exact >= sampled - step - 1e-9


def test_compiled_kernel_equals_the_numpy_distance() -> None:
    from iaco_dwa._kernels import _segment_box_min_py, segment_box_min
    from iaco_dwa.grid import _segment_box_distance

    rng = np.random.default_rng(7)
    lo = rng.uniform(0, 10, (300, 2))
    hi = lo + rng.uniform(0.05, 0.5, (300, 2))
    for _ in range(200):
        p, q = rng.uniform(0, 10, 2), rng.uniform(0, 10, 2)
        ref = float(_segment_box_distance(p, q, lo, hi).min())
        assert segment_box_min(p[0], p[1], q[0], q[1], lo, hi, 1e300) == pytest.approx(ref, abs=1e-12)
        assert _segment_box_min_py(p[0], p[1], q[0], q[1], lo, hi, 1e300) == pytest.approx(ref, abs=1e-12)


def test_segment_inside_an_obstacle_block_has_zero_clearance() -> None:
    g = GridMap.from_strings([".....", ".@@@.", ".@@@.", ".@@@.", "....."])
    # both ends inside the block: interior cells are not in the boundary index, the end test catches it
    assert g.segment_clearance((2.4, 2.4), (2.6, 2.6), edges=False) == 0.0


def test_inflation_dilates_exactly_as_scipy() -> None:
    """GridMap.inflate's own dilation (no scipy.ndimage import) marks the cells scipy's binary_dilation does."""
    from scipy import ndimage

    from iaco_dwa.grid import dilate_rows

    rng = np.random.default_rng(3)
    for trial in range(60):
        h, w = (int(v) for v in rng.integers(1, 40, 2))
        occ = rng.uniform(size=(h, w)) < rng.choice([0.01, 0.05, 0.3])
        res = float(rng.choice([0.05, 0.1, 0.5, 1.0]))
        radius = float(rng.uniform(0.01, 6.0)) * res
        k = int(np.ceil(radius / res)) + 1
        gap = np.maximum(np.abs(np.arange(-k, k + 1)) * res - res / 2, 0.0)
        kernel = np.hypot(gap[:, None], gap[None, :]) < radius
        assert np.array_equal(dilate_rows(occ, kernel), ndimage.binary_dilation(occ, structure=kernel)), trial
        g = GridMap(occ, resolution=res)
        out = g.inflate(radius, edges=False).occupancy
        assert np.array_equal(out, ndimage.binary_dilation(occ, structure=kernel) if occ.any() else occ)
    with pytest.raises(ValueError, match="centred run"):
        dilate_rows(np.ones((3, 3), bool), np.eye(3, dtype=bool))
