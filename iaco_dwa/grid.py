"""Occupancy grid maps: the one place where grid cells and world metres meet.

Conventions (``docs/DESIGN.md``):

* World frame: x east, y north, metres.
* Grid: ``(row, col)``, row 0 at the top (north), as printed matrices and MovingAI maps are.
* Cell ``(r, c)`` has its centre at ``(origin_x + (c + 0.5) * res, origin_y + (H - r - 0.5) * res)``;
  ``origin`` is therefore the world position of the map's south-west corner.
* A world point maps to ``col = floor((x - origin_x) / res)``, ``row = H - 1 - floor((y - origin_y) / res)``.
* Occupied cells are solid squares of side ``res``. Outside the map counts as an obstacle (the map edge acts
  as a wall) wherever a clearance is measured, unless ``edges=False`` is passed.

Loaders read the MovingAI ``.map`` format (``type octile`` header; ``.``, ``G``, ``S`` free; ``@``, ``O``,
``T``, ``W`` blocked), the same characters without the header, and plain 0/1 text matrices (1 = occupied; digits separated by spaces, commas or
nothing). Malformed input raises :class:`~iaco_dwa.errors.MapError` naming the file, the line or the cell.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from iaco_dwa._kernels import HAVE_NUMBA, segment_box_min
from iaco_dwa.errors import MapError

__all__ = [
    "Cell",
    "GridMap",
    "load_map",
    "parse_map_text",
    "segment_box_distances",
]

Cell = tuple[int, int]
"""A grid cell as ``(row, col)``, 0-based, row 0 at the top."""

_FREE_CHARS = frozenset(".GS")
_BLOCKED_CHARS = frozenset("@OTW")


@dataclass(frozen=True, eq=False)
class GridMap:
    """A boolean occupancy grid placed in the world.

    Attributes:
        occupancy: ``(H, W)`` bool array, True where a cell is occupied. Stored as a read-only copy.
        resolution: Side of one square cell [m].
        origin: World ``(x, y)`` of the map's south-west corner [m].
        name: Where the map came from (a file name or a scenario), for messages.
    """

    occupancy: np.ndarray
    resolution: float = 1.0
    origin: tuple[float, float] = (0.0, 0.0)
    name: str = field(default="grid")

    def __post_init__(self) -> None:
        occ = np.array(self.occupancy, copy=True)
        if occ.ndim != 2:
            raise MapError(f"{self.name}: occupancy must be a 2-D array, got {occ.ndim} dimension(s)")
        if occ.size == 0:
            raise MapError(f"{self.name}: the map is empty")
        if occ.dtype != np.bool_:
            if not np.issubdtype(occ.dtype, np.number) or not np.isin(occ, (0, 1)).all():
                raise MapError(f"{self.name}: occupancy must be boolean or 0/1")
            occ = occ.astype(bool)
        occ.setflags(write=False)
        object.__setattr__(self, "occupancy", occ)
        res = float(self.resolution)
        if not math.isfinite(res) or res <= 0.0:
            raise MapError(
                f"{self.name}: resolution must be a positive number of metres, got {self.resolution!r}"
            )
        object.__setattr__(self, "resolution", res)
        ox, oy = (float(v) for v in self.origin)
        if not (math.isfinite(ox) and math.isfinite(oy)):
            raise MapError(f"{self.name}: origin must be finite, got {self.origin!r}")
        object.__setattr__(self, "origin", (ox, oy))

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_strings(
        cls,
        rows: Sequence[str],
        resolution: float = 1.0,
        origin: tuple[float, float] = (0.0, 0.0),
        name: str = "grid",
    ) -> GridMap:
        """Build a map from rows of MovingAI characters (``.`` free, ``@`` blocked), top row first."""
        width = len(rows[0]) if rows else 0
        text = "\n".join(["type octile", f"height {len(rows)}", f"width {width}", "map", *rows])
        return parse_map_text(text, source=name, resolution=resolution, origin=origin)

    # ------------------------------------------------------------------ geometry
    @property
    def height(self) -> int:
        """Number of rows H."""
        return int(self.occupancy.shape[0])

    @property
    def width(self) -> int:
        """Number of columns W."""
        return int(self.occupancy.shape[1])

    @property
    def shape(self) -> tuple[int, int]:
        """``(H, W)``."""
        return (self.height, self.width)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x_min, x_max, y_min, y_max)`` of the map in the world [m]."""
        ox, oy = self.origin
        return (ox, ox + self.width * self.resolution, oy, oy + self.height * self.resolution)

    def cell_to_world(self, cells: np.ndarray | Sequence[int] | Sequence[Sequence[int]]) -> np.ndarray:
        """Centres of cells in the world frame.

        Args:
            cells: ``(2,)`` or ``(N, 2)`` of ``(row, col)``.

        Returns:
            ``(2,)`` or ``(N, 2)`` float array of ``(x, y)`` [m].
        """
        rc = np.asarray(cells, dtype=float)
        x = self.origin[0] + (rc[..., 1] + 0.5) * self.resolution
        y = self.origin[1] + (self.height - rc[..., 0] - 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def world_to_cell(self, xy: np.ndarray | Sequence[float] | Sequence[Sequence[float]]) -> np.ndarray:
        """The cells that contain world points (``floor`` rule; may lie outside the map).

        Args:
            xy: ``(2,)`` or ``(N, 2)`` world ``(x, y)`` [m].

        Returns:
            ``(2,)`` or ``(N, 2)`` int array of ``(row, col)``.
        """
        p = np.asarray(xy, dtype=float)
        col = np.floor((p[..., 0] - self.origin[0]) / self.resolution)
        row = self.height - 1 - np.floor((p[..., 1] - self.origin[1]) / self.resolution)
        return np.stack([row, col], axis=-1).astype(np.int64)

    def in_bounds(self, cell: Sequence[int]) -> bool:
        """True if ``(row, col)`` lies inside the map."""
        r, c = int(cell[0]), int(cell[1])
        return 0 <= r < self.height and 0 <= c < self.width

    def is_free(self, cell: Sequence[int]) -> bool:
        """True if ``(row, col)`` is inside the map and not occupied."""
        return self.in_bounds(cell) and not bool(self.occupancy[int(cell[0]), int(cell[1])])

    def check_cell(self, cell: Sequence[int], what: str = "cell") -> Cell:
        """Validate a start or goal cell and return it as a tuple.

        Raises:
            MapError: naming the cell, if it is outside the map or inside an obstacle.
        """
        try:
            r, c = int(cell[0]), int(cell[1])
        except (TypeError, ValueError, IndexError):
            raise MapError(f"{self.name}: {what} {cell!r} is not a (row, col) pair") from None
        if len(cell) != 2:
            raise MapError(f"{self.name}: {what} {tuple(cell)!r} is not a (row, col) pair")
        if not self.in_bounds((r, c)):
            raise MapError(
                f"{self.name}: {what} (row {r}, col {c}) is outside the {self.height}x{self.width} map"
            )
        if self.occupancy[r, c]:
            raise MapError(f"{self.name}: {what} (row {r}, col {c}) is inside an obstacle")
        return (r, c)

    def check_point(self, xy: Sequence[float], what: str = "point") -> Cell:
        """Validate a world point as a start or goal and return its cell (see :meth:`check_cell`)."""
        x, y = float(xy[0]), float(xy[1])
        if not (math.isfinite(x) and math.isfinite(y)):
            raise MapError(f"{self.name}: {what} ({x}, {y}) is not a finite point")
        x0, x1, y0, y1 = self.extent
        if not (x0 <= x < x1 and y0 <= y < y1):
            raise MapError(
                f"{self.name}: {what} ({x:.3f}, {y:.3f}) m is outside the map [{x0:g}, {x1:g}] x [{y0:g}, {y1:g}] m"
            )
        rc = self.world_to_cell((x, y))
        r, c = int(rc[0]), int(rc[1])
        if self.occupancy[r, c]:
            raise MapError(f"{self.name}: {what} ({x:.3f}, {y:.3f}) m lies in an obstacle (cell {r}, {c})")
        return (r, c)

    # ------------------------------------------------------------------ derived maps
    def with_occupancy(self, occupancy: np.ndarray, name: str | None = None) -> GridMap:
        """A map with the same placement and another occupancy."""
        return GridMap(occupancy, self.resolution, self.origin, self.name if name is None else name)

    def inflate(self, radius: float, edges: bool = True) -> GridMap:
        """Occupy every cell whose centre lies closer than ``radius`` [m] to an occupied square.

        The test is exact for square cells: the distance from a centre to a square ``k`` cells away is
        ``hypot(max(|dc|*res - res/2, 0), max(|dr|*res - res/2, 0))``. With ``edges`` the map boundary
        counts as a wall too. ``radius <= 0`` returns an unchanged copy.
        """
        if not math.isfinite(radius):
            raise MapError(f"{self.name}: inflation radius must be finite, got {radius!r}")
        occ = self.occupancy
        if radius <= 0.0:
            return self.with_occupancy(occ.copy())
        res, h = self.resolution, self.resolution / 2.0
        k = int(math.ceil(radius / res)) + 1
        d = np.arange(-k, k + 1)
        gap = np.maximum(np.abs(d) * res - h, 0.0)
        kernel = np.hypot(gap[:, None], gap[None, :]) < radius
        out = dilate_rows(occ, kernel) if occ.any() else occ.copy()
        if edges:
            rows = (np.arange(self.height) + 0.5) * res
            cols = (np.arange(self.width) + 0.5) * res
            near_r = np.minimum(rows, self.height * res - rows) < radius
            near_c = np.minimum(cols, self.width * res - cols) < radius
            out = out | near_r[:, None] | near_c[None, :]
        return self.with_occupancy(out, name=self.name)

    def distance_field(self) -> np.ndarray:
        """Distance [m] from every cell centre to the centre of the nearest occupied cell.

        ``(H, W)`` float, 0 on occupied cells, ``inf`` everywhere if no cell is occupied. Centre to centre:
        subtract ``res/2`` for a (slightly optimistic on diagonals) distance to the obstacle's edge; use
        :meth:`segment_clearance` where an exact figure matters.
        """
        if not self.occupancy.any():
            return np.full(self.shape, np.inf)
        from scipy import ndimage

        return ndimage.distance_transform_edt(~self.occupancy) * self.resolution

    # ------------------------------------------------------------------ clearance and line of sight
    def segment_clearance(
        self,
        p: Sequence[float] | np.ndarray,
        q: Sequence[float] | np.ndarray,
        limit: float = math.inf,
        edges: bool = True,
    ) -> float:
        """Exact shortest distance [m] between the segment ``p``-``q`` (world) and any occupied square.

        Args:
            p: ``(2,)`` world start point [m].
            q: ``(2,)`` world end point [m].
            limit: Only obstacles within this distance are looked at; the result is capped at ``limit``.
            edges: Count the map boundary as a wall (a point outside the map has clearance 0).

        Returns:
            The clearance; 0 if the segment touches or crosses an obstacle.
        """
        ends = ((float(p[0]), float(p[1])), (float(q[0]), float(q[1])))  # the same doubles as numpy's
        best = limit
        if edges:
            x0, x1, y0, y1 = self.extent
            for ax, ay in ends:  # the rectangle is convex: the segment is nearest its boundary at an end
                best = min(best, max(0.0, min(ax - x0, x1 - ax, ay - y0, y1 - ay)))
            if best <= 0.0:
                return 0.0
        lo_b, hi_b, _ = self.boundary_boxes()
        if lo_b.shape[0] == 0:
            return float(best)
        # An endpoint inside an obstacle touches it (interior cells are not in the index).
        (ox, oy), res, height = self.origin, self.resolution, self.height
        for ax, ay in ends:
            c = math.floor((ax - ox) / res)
            r = height - 1 - math.floor((ay - oy) / res)
            if 0 <= r < height and 0 <= c < self.width and self.occupancy[r, c]:
                return 0.0
        (px, py), (qx, qy) = ends
        if not HAVE_NUMBA:
            return float(
                min(best, _segment_box_distance(np.array([px, py]), np.array([qx, qy]), lo_b, hi_b).min())
            )
        cap = best if math.isfinite(best) else 1e300
        return float(min(best, segment_box_min(px, py, qx, qy, lo_b, hi_b, cap)))

    def boundary_boxes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(lo, hi, centre)`` ``(K, 2)`` of the occupied cells that touch a free cell or the map edge (cached).

        Only these can be nearest to a segment whose ends lie outside the obstacles.
        """
        cache = self.__dict__.get("_boundary_cache")
        if cache is None:
            occ = self.occupancy
            padded = np.pad(occ, 1, constant_values=False)
            inner = (
                padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:]
            )  # all four neighbours occupied (outside the map counts as free)
            cells = np.argwhere(occ & ~inner)
            centres = self.cell_to_world(cells).reshape(-1, 2)
            h = self.resolution / 2.0
            cache = (np.ascontiguousarray(centres - h), np.ascontiguousarray(centres + h), centres)
            object.__setattr__(self, "_boundary_cache", cache)
        return cache

    def line_of_sight(
        self,
        p: Sequence[float] | np.ndarray,
        q: Sequence[float] | np.ndarray,
        clearance: float = 0.0,
        edges: bool = True,
    ) -> bool:
        """True if a disc of radius ``clearance`` [m] can slide from ``p`` to ``q`` (world) touching nothing.

        With ``clearance = 0`` the segment must not touch an occupied square (grazing a corner counts as
        touching).
        """
        margin = max(clearance, 0.0)
        d = self.segment_clearance(p, q, limit=margin + 1e-6, edges=edges)
        return d > 0.0 if margin == 0.0 else d >= margin

    def path_clearance(self, points: np.ndarray | Sequence[Sequence[float]], edges: bool = True) -> float:
        """Smallest :meth:`segment_clearance` [m] along a polyline ``(N, 2)`` of world points."""
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[0] == 0:
            raise MapError(f"{self.name}: a path needs at least one point")
        if pts.shape[0] == 1:
            return self.segment_clearance(pts[0], pts[0], edges=edges)
        return min(self.segment_clearance(a, b, edges=edges) for a, b in itertools.pairwise(pts))

    # ------------------------------------------------------------------ output
    def to_map_text(self) -> str:
        """The map in MovingAI ``.map`` format (``.`` free, ``@`` occupied)."""
        lines = ["type octile", f"height {self.height}", f"width {self.width}", "map"]
        lines += ["".join("@" if v else "." for v in row) for row in self.occupancy]
        return "\n".join(lines) + "\n"


def dilate_rows(occ: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """``scipy.ndimage.binary_dilation(occ, structure=kernel)`` (outside the map free) for a symmetric kernel
    ``(2k+1, 2k+1)`` whose every row is one run of cells centred on the middle column (a disc, as in
    :meth:`GridMap.inflate`): the map is dilated along its rows by each run's half-width, and every kernel row
    ORs its row-dilated map shifted by its offset. The same cells as scipy's, in ``O(cells x k)``, without
    importing ``scipy.ndimage`` (0.05-0.3 s)."""
    k = kernel.shape[0] // 2
    half = kernel.sum(axis=1) // 2
    if kernel.shape != (2 * k + 1, 2 * k + 1) or any(
        kernel[i].any() and not (kernel[i].sum() == 2 * r + 1 and kernel[i, k - r : k + r + 1].all())
        for i, r in enumerate(half)
    ):
        raise ValueError("dilate_rows: every kernel row must be one centred run of cells")
    h, w = occ.shape
    pad = np.zeros((h + 2 * k, w + 2 * k), dtype=bool)
    pad[k : k + h, k : k + w] = occ
    grown, by_half = pad.copy(), {0: pad}
    for r in range(1, int(half.max()) + 1):  # grown: pad dilated along its rows by r cells either way
        grown[:, r:] |= pad[:, :-r]
        grown[:, :-r] |= pad[:, r:]
        by_half[r] = grown.copy()
    out = np.zeros((h, w), dtype=bool)
    for i, r in enumerate(half):
        if kernel[i].any():
            out |= by_half[int(r)][i : i + h, k : k + w]
    return out


def segment_box_distances(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Distance between segment ``a[i]``-``b[i]`` and box ``[lo[i], hi[i]]``, ``(P,)`` (0 where they meet).

    Zero where the segment meets the box (slab test); otherwise the smaller of the distances from the
    segment's ends to the box and from the box's corners to the segment, which is exact for convex polygons
    in 2-D. All arguments ``(P, 2)``.
    """
    d = b - a
    with np.errstate(divide="ignore", invalid="ignore"):
        small = np.abs(d) <= 1e-15
        inv = np.where(small, np.inf, 1.0 / np.where(small, 1.0, d))
        t1 = (lo - a) * inv
        t2 = (hi - a) * inv
    tmin = np.minimum(t1, t2)
    tmax = np.maximum(t1, t2)
    inside = (a >= lo) & (a <= hi)
    tmin = np.where(small, np.where(inside, -np.inf, np.inf), tmin)
    tmax = np.where(small, np.where(inside, np.inf, -np.inf), tmax)
    enter = np.maximum(np.maximum(tmin[:, 0], tmin[:, 1]), 0.0)
    leave = np.minimum(np.minimum(tmax[:, 0], tmax[:, 1]), 1.0)
    hit = enter <= leave

    def point_box(pt: np.ndarray) -> np.ndarray:
        gap = np.maximum(np.maximum(lo - pt, pt - hi), 0.0)
        return np.hypot(gap[:, 0], gap[:, 1])

    ends = np.minimum(point_box(a), point_box(b))
    corners = np.stack([lo, hi, np.stack([lo[:, 0], hi[:, 1]], 1), np.stack([hi[:, 0], lo[:, 1]], 1)], 1)
    rel = corners - a[:, None, :]  # (P, 4, 2)
    dd = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip((rel[..., 0] * d[:, None, 0] + rel[..., 1] * d[:, None, 1]) / dd[:, None], 0.0, 1.0)
    t = np.where(dd[:, None] > 0, t, 0.0)
    foot = t[..., None] * d[:, None, :]
    cd = np.hypot(rel[..., 0] - foot[..., 0], rel[..., 1] - foot[..., 1]).min(axis=1)
    dist = np.minimum(ends, cd)
    dist[hit] = 0.0
    return dist


def _segment_box_distance(p: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Distances from one segment ``p``-``q`` to ``K`` boxes (``(K, 2)`` each)."""
    k = lo.shape[0]
    return segment_box_distances(np.broadcast_to(p, (k, 2)), np.broadcast_to(q, (k, 2)), lo, hi)


# ---------------------------------------------------------------------- loaders
def parse_map_text(
    text: str,
    source: str = "<string>",
    resolution: float = 1.0,
    origin: tuple[float, float] = (0.0, 0.0),
) -> GridMap:
    """Parse a MovingAI ``.map`` text or a plain 0/1 matrix into a :class:`GridMap`.

    Args:
        text: The file's content.
        source: Name used in error messages (usually the file's path).
        resolution: Cell side [m].
        origin: World ``(x, y)`` of the south-west corner [m].

    Raises:
        MapError: naming ``source`` and the line (1-based) of the first problem.
    """
    lines = text.splitlines()
    numbered = [(i + 1, ln.rstrip("\r")) for i, ln in enumerate(lines)]
    content = [(n, ln) for n, ln in numbered if ln.strip()]
    if not content:
        raise MapError(f"{source}: the map file is empty")
    first = content[0][1].strip()
    if first.lower().startswith("type"):
        occ = _parse_movingai(numbered, source)
    elif set(first) <= _FREE_CHARS | _BLOCKED_CHARS:
        occ = _parse_chars(content, source)
    else:
        occ = _parse_matrix(content, source)
    return GridMap(occ, resolution=resolution, origin=origin, name=source)


def _parse_movingai(numbered: list[tuple[int, str]], source: str) -> np.ndarray:
    header: dict[str, str] = {}
    idx = 0
    while idx < len(numbered):
        n, ln = numbered[idx]
        idx += 1
        s = ln.strip()
        if not s:
            continue
        if s.lower() == "map":
            break
        parts = s.split()
        if len(parts) != 2:
            raise MapError(f"{source}: line {n}: expected 'key value' in the header, got {s!r}")
        header[parts[0].lower()] = parts[1]
    else:
        raise MapError(f"{source}: no 'map' line after the header")
    try:
        h = int(header["height"])
        w = int(header["width"])
    except KeyError as e:
        raise MapError(f"{source}: the header has no '{e.args[0]}' line") from None
    except ValueError:
        raise MapError(f"{source}: height and width must be whole numbers") from None
    if h <= 0 or w <= 0:
        raise MapError(f"{source}: the map is empty (height {h}, width {w})")
    rows = numbered[idx:]
    while rows and not rows[-1][1].strip():
        rows.pop()
    if len(rows) != h:
        raise MapError(f"{source}: the header says height {h}, but {len(rows)} map line(s) follow")
    occ = np.zeros((h, w), dtype=bool)
    for r, (n, ln) in enumerate(rows):
        if len(ln) != w:
            raise MapError(f"{source}: line {n}: expected {w} characters (the header's width), got {len(ln)}")
        for c, ch in enumerate(ln):
            if ch in _BLOCKED_CHARS:
                occ[r, c] = True
            elif ch not in _FREE_CHARS:
                raise MapError(f"{source}: line {n}, column {c + 1}: unknown map character {ch!r}")
    return occ


def _parse_chars(content: list[tuple[int, str]], source: str) -> np.ndarray:
    """A headerless map of MovingAI characters, one row per line."""
    width = len(content[0][1].strip())
    occ = np.zeros((len(content), width), dtype=bool)
    for r, (n, ln) in enumerate(content):
        s = ln.strip()
        if len(s) != width:
            raise MapError(
                f"{source}: line {n}: ragged row of {len(s)} characters (line {content[0][0]} has {width})"
            )
        for c, ch in enumerate(s):
            if ch in _BLOCKED_CHARS:
                occ[r, c] = True
            elif ch not in _FREE_CHARS:
                raise MapError(f"{source}: line {n}, column {c + 1}: unknown map character {ch!r}")
    return occ


_SEP = re.compile(r"[,\s;]+")


def _parse_matrix(content: list[tuple[int, str]], source: str) -> np.ndarray:
    rows: list[list[bool]] = []
    width = -1
    first_line = content[0][0]
    for n, ln in content:
        s = ln.strip().strip("[]").strip()
        tokens = [t for t in _SEP.split(s) if t]
        if len(tokens) == 1 and len(tokens[0]) > 1:
            tokens = list(tokens[0])  # "0101" rows
        row: list[bool] = []
        for k, t in enumerate(tokens):
            if t not in ("0", "1"):
                raise MapError(f"{source}: line {n}, entry {k + 1}: expected 0 or 1, got {t!r}")
            row.append(t == "1")
        if width < 0:
            width = len(row)
        elif len(row) != width:
            raise MapError(
                f"{source}: line {n}: ragged row of {len(row)} entries (line {first_line} has {width})"
            )
        rows.append(row)
    if width <= 0:
        raise MapError(f"{source}: the map file is empty")
    return np.array(rows, dtype=bool)


def load_map(
    path: str | Path,
    resolution: float = 1.0,
    origin: tuple[float, float] = (0.0, 0.0),
) -> GridMap:
    """Read a map file (MovingAI ``.map`` or a 0/1 matrix) into a :class:`GridMap`.

    Raises:
        MapError: if the file is missing, unreadable, not text, or malformed (naming the file and line).
    """
    p = Path(path)
    try:
        raw = _read_bounded(p)
    except FileNotFoundError:
        raise MapError(f"{p}: no such map file") from None
    except IsADirectoryError:
        raise MapError(f"{p}: is a directory, not a map file") from None
    except OSError as e:
        raise MapError(f"{p}: cannot read the map file ({e.strerror})") from None
    try:
        text = raw.decode("utf-8-sig")  # a UTF-8 BOM (Windows editors) is dropped, not an unknown character
    except UnicodeDecodeError as e:
        raise MapError(f"{p}: not a text file (byte {e.start} is not UTF-8)") from None
    if "\x00" in text:
        raise MapError(f"{p}: not a text file (contains NUL bytes)")
    return parse_map_text(text, source=str(p), resolution=resolution, origin=origin)


def _read_bounded(p: Path) -> bytes:
    """The bytes of the map file ``p``, refusing one larger than :data:`iaco_dwa.work.MAP_FILE_BYTES` (a
    device such as ``/dev/zero`` would be read until memory runs out) and a FIFO (opening it would wait for
    a writer)."""
    from iaco_dwa.work import MAP_FILE_BYTES

    if p.is_fifo():
        raise MapError(f"{p}: is a FIFO, not a map file")
    with p.open("rb") as f:
        raw = f.read(MAP_FILE_BYTES + 1)
    if len(raw) > MAP_FILE_BYTES:
        raise MapError(f"{p}: larger than {MAP_FILE_BYTES // 2**20} MiB, too large for a map file")
    return raw


def cells_array(cells: Iterable[Sequence[int]]) -> np.ndarray:
    """``(N, 2)`` int64 array of ``(row, col)`` cells."""
    arr = np.asarray(list(cells), dtype=np.int64)
    return arr.reshape(-1, 2)
