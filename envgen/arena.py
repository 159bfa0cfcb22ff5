"""The Arena: occupancy grid, merged wall boxes, start, heading, target and optimal path length.

Every arena, generated, hand-made (``from_boxes``) or imported (``from_grid``, used by the ROS
map importer), passes the same checks on construction: at most ``spec.max_walls`` boxes, start
and target inside the grid with at least ``spec.robot_radius`` of clearance from every wall,
and a collision-free start-target path for a disc of that radius.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np

from envgen import boxes, paths
from envgen import obstacles as obstacles_mod
from envgen.errors import ArenaError
from envgen.spec import MAX_GRID_CELLS, ArenaSpec


@dataclass(frozen=True, eq=False)
class Arena:
    """One arena. Arrays are read-only; equality compares every field exactly.

    seed: generator seed, None for hand-made or imported arenas.
    spec: the parameters it was made with (for hand-made/imported ones the generator fields are
        unused; ``robot_radius``, ``max_walls`` and ``wall_height`` still apply).
    grid: (H, W) bool, True = wall, row 0 at the lowest y.
    resolution: metres per grid cell.
    origin: (2,) world xy of the grid's lower-left corner.
    walls: (N, 4) float64 rows (cx, cy, hx, hy), axis-aligned wall boxes (m).
    wall_height: height of the wall boxes (m).
    start: (2,) robot start xy; heading: start yaw (rad); target: (2,) target xy.
    optimal_length: shortest collision-free start-target path for the robot disc (m).
    source: where it came from: "generated", "boxes" or "map:<image name>".
    obstacles: (M, 5) float64 rows (cx, cy, hx, hy, yaw), free-standing boxes turned by yaw
        about z (``envgen.obstacles``); empty for the study's arenas.
    pillars: (P, 3) float64 rows (cx, cy, r), round pillars (upright cylinders); empty likewise.
    The grid holds the walls and the rasterised obstacles and pillars; ``walls`` stays the
    axis-aligned boxes only, so code that reads walls alone sees the study's arenas unchanged.
    """

    seed: int | None
    spec: ArenaSpec
    grid: np.ndarray
    resolution: float
    origin: np.ndarray
    walls: np.ndarray
    wall_height: float
    start: np.ndarray
    heading: float
    target: np.ndarray
    optimal_length: float
    source: str = "generated"
    obstacles: np.ndarray = dataclasses.field(default_factory=lambda: obstacles_mod.NO_BOXES)
    pillars: np.ndarray = dataclasses.field(default_factory=lambda: obstacles_mod.NO_PILLARS)

    def __post_init__(self):
        for name, dtype in (("grid", bool), ("origin", np.float64), ("walls", np.float64),
                            ("start", np.float64), ("target", np.float64), ("obstacles", np.float64),
                            ("pillars", np.float64)):
            array = np.array(getattr(self, name), dtype=dtype)
            if name in ("obstacles", "pillars"):
                array = array.reshape(-1, 5 if name == "obstacles" else 3)
            array.setflags(write=False)
            object.__setattr__(self, name, array)

    @functools.cached_property
    def study_optimal_length(self) -> float:
        """The study's A* normaliser of this arena's grid (``paths.study_astar_length``; m, NaN for
        a grid that is not the study's 140 x 140 pixels of 0.1 m)."""
        return paths.study_astar_length(self.grid, self.resolution)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the grid in world metres."""
        h, w = self.grid.shape
        x0, y0 = float(self.origin[0]), float(self.origin[1])
        return x0, x0 + w * self.resolution, y0, y0 + h * self.resolution

    def __eq__(self, other):
        if not isinstance(other, Arena):
            return NotImplemented
        return all(_same(getattr(self, f.name), getattr(other, f.name)) for f in dataclasses.fields(self))

    __hash__ = None


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        return a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    return type(a) is type(b) and a == b


def from_grid(grid, origin, resolution: float, start, target, heading: float = 0.0, *,
              spec: ArenaSpec | None = None, seed: int | None = None, source: str = "grid",
              walls=None, obstacles=None, pillars=None) -> Arena:
    """Checked arena from an occupancy grid; walls are merged from its cells unless given.

    ``obstacles`` (M, 5) turned boxes and ``pillars`` (P, 3) are added to the grid
    (``envgen.obstacles.rasterise``) and count in the clearance and path checks."""
    spec = spec or ArenaSpec()
    grid = np.asarray(grid, dtype=bool)
    if grid.ndim != 2 or min(grid.shape) < 1:
        raise ArenaError(f"occupancy grid must be 2-D and non-empty, got shape {grid.shape}")
    if max(grid.shape) > MAX_GRID_CELLS:
        raise ArenaError(f"occupancy grid {grid.shape[0]} x {grid.shape[1]} has more than "
                         f"{MAX_GRID_CELLS} cells per side; use a coarser resolution")
    origin = np.asarray(origin, dtype=np.float64)
    start = np.asarray(start, dtype=np.float64)
    target = np.asarray(target, dtype=np.float64)
    if walls is None:
        walls = boxes.merge_cells(grid, origin, resolution)
    walls = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
    obstacles = _shape_array(obstacles, 5, "obstacles", "(cx, cy, hx, hy, yaw)")
    pillars = _shape_array(pillars, 3, "pillars", "(cx, cy, r)")
    if len(walls) + len(obstacles) > spec.max_walls:
        raise ArenaError(f"arena needs {len(walls) + len(obstacles)} wall and obstacle boxes, more than "
                         f"max_walls={spec.max_walls}; raise max_walls (--max-walls; the backend needs as "
                         "many wall slots) or simplify the walls")
    if len(pillars) > spec.max_walls:
        raise ArenaError(f"arena has {len(pillars)} pillars, more than max_walls={spec.max_walls}")
    if len(obstacles) or len(pillars):
        grid = grid | obstacles_mod.rasterise(obstacles, pillars, grid.shape, origin, resolution)
    x0, y0 = origin
    x1, y1 = origin + np.array(grid.shape[::-1]) * resolution
    r = spec.robot_radius
    for name, point in (("start", start), ("target", target)):
        if not (x0 + r <= point[0] <= x1 - r and y0 + r <= point[1] <= y1 - r):
            raise ArenaError(f"{name} ({point[0]:g}, {point[1]:g}) lies outside the arena "
                             f"[{x0:g}, {x1:g}] x [{y0:g}, {y1:g}] (less the robot radius {r:g})")
        gap = min(boxes.clearance(walls, point), obstacles_mod.clearance(obstacles, pillars, point))
        if gap < r:
            raise ArenaError(f"{name} ({point[0]:g}, {point[1]:g}) is {gap:.3f} m from a wall, "
                             f"less than the robot radius {r:g} m; move it into free space")
    length = paths.optimal_length(grid, origin, resolution, start, target, r)
    if not np.isfinite(length):
        raise ArenaError(f"no collision-free path from start ({start[0]:g}, {start[1]:g}) to target "
                         f"({target[0]:g}, {target[1]:g}) for a robot of radius {r:g} m; "
                         "open a passage or move start/target")
    return Arena(seed=seed, spec=spec, grid=grid, resolution=float(resolution), origin=origin,
                 walls=walls, wall_height=spec.wall_height, start=start, heading=float(heading),
                 target=target, optimal_length=float(length), source=source, obstacles=obstacles,
                 pillars=pillars)


def from_boxes(walls, start, target, heading: float = 0.0, size: float = 14.0, *,
               spec: ArenaSpec | None = None, resolution: float | None = None,
               obstacles=None, pillars=None) -> Arena:
    """Hand-made arena of side ``size`` centred on the origin, from wall boxes (cx, cy, hx, hy).

    The boxes are kept as given; the grid marks the cells whose interior they overlap, and the
    optimal length is computed on it. ``spec`` (default ``ArenaSpec()`` resized) supplies the
    robot radius, wall height and wall limit; ``resolution`` defaults to the spec's.
    ``obstacles`` (M, 5) turned boxes and ``pillars`` (P, 3), as ``from_grid`` takes them.
    """
    walls = _wall_array(walls)
    spec = spec or ArenaSpec()
    if spec.size != size:
        spec = dataclasses.replace(spec, size=float(size))
    spec = dataclasses.replace(spec, start=tuple(map(float, start)), target=tuple(map(float, target)),
                               heading=float(heading))
    res = float(resolution or spec.resolution)
    n = round(float(size) / res)
    if n < 1 or abs(n * res - float(size)) > 1e-6:
        raise ArenaError(f"arena size {size:g} must be a whole number of resolution {res:g}")
    origin = np.array([-size / 2, -size / 2], dtype=np.float64)
    grid = boxes.rasterise(walls, (n, n), origin, res)
    return from_grid(grid, origin, res, start, target, heading, spec=spec, seed=None,
                     source="boxes", walls=walls, obstacles=obstacles, pillars=pillars)


def _shape_array(rows, width: int, name: str, form: str) -> np.ndarray:
    """(N, width) float64 of obstacle rows, checked finite with positive sizes."""
    if rows is None:
        return np.zeros((0, width))
    try:
        array = np.asarray(rows, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArenaError(f"{name} must be rows of {width} numbers {form}") from None
    if array.size == 0:
        return np.zeros((0, width))
    if array.ndim != 2 or array.shape[1] != width:
        raise ArenaError(f"{name} must be an (N, {width}) array of {form}, got shape {array.shape}")
    if not np.isfinite(array).all():
        raise ArenaError(f"{name} must be finite numbers")
    sizes = array[:, 2:4] if width == 5 else array[:, 2:3]
    if (sizes <= 0).any():
        i = int(np.nonzero((sizes <= 0).any(axis=1))[0][0])
        raise ArenaError(f"{name} {i} has a size <= 0: {array[i].tolist()}; sizes must be > 0")
    return array


def _wall_array(walls) -> np.ndarray:
    try:
        array = np.asarray(walls, dtype=np.float64)
    except (TypeError, ValueError):
        raise ArenaError("walls must be rows of 4 numbers (cx, cy, hx, hy)") from None
    if array.size == 0:
        return np.zeros((0, 4))
    if array.ndim != 2 or array.shape[1] != 4:
        raise ArenaError(f"walls must be an (N, 4) array of (cx, cy, hx, hy), got shape {array.shape}")
    if not np.isfinite(array).all():
        raise ArenaError("walls must be finite numbers")
    if (array[:, 2:] <= 0).any():
        i = int(np.nonzero((array[:, 2:] <= 0).any(axis=1))[0][0])
        raise ArenaError(f"wall {i} has a half size <= 0: {array[i].tolist()}; half sizes must be > 0")
    return array
