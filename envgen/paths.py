"""Shortest collision-free paths for a disc robot on an occupancy grid (scikit-image MCP).

The disc's centre may occupy a cell when the disc of ``radius`` around the cell centre overlaps
no wall cell; ``pad`` marks the others. The optimal length is the 8-connected geometric shortest
path (``skimage.graph.MCP_Geometric``) between the cells holding the start and the target on
the padded grid, plus the straight offsets from the two points to their cell centres, so it is
never below the straight-line distance. It is the normaliser of path lengths in the metrics.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage
from skimage.graph import MCP_Geometric


def footprint(radius: float, resolution: float) -> np.ndarray:
    """Cell offsets whose square is closer than ``radius`` to a cell centre, as a bool stencil."""
    k = int(np.ceil(radius / resolution + 0.5))
    offs = np.abs(np.arange(-k, k + 1, dtype=np.float64))
    gap = np.maximum(offs - 0.5, 0.0) * resolution
    return np.hypot(gap[:, None], gap[None, :]) < radius


def pad(grid: np.ndarray, radius: float, resolution: float) -> np.ndarray:
    """Cells the disc's centre may not occupy: walls dilated by the disc (True = blocked)."""
    return ndimage.binary_dilation(grid, structure=footprint(radius, resolution))


def cell_of(point, origin, resolution: float, shape) -> tuple[int, int] | None:
    """(row, col) of the cell holding a world point, or None outside the grid."""
    col = int(np.floor((float(point[0]) - float(origin[0])) / resolution))
    row = int(np.floor((float(point[1]) - float(origin[1])) / resolution))
    if 0 <= row < shape[0] and 0 <= col < shape[1]:
        return row, col
    return None


def shortest_path(grid: np.ndarray, origin, resolution: float, start, target,
                  radius: float) -> tuple[float, np.ndarray]:
    """(length in m, (K, 2) world points from start to target) of the shortest disc path.

    The points are the start, the centres of the path's cells and the target; with no path the
    length is inf and the points are empty.
    """
    none = (float("inf"), np.zeros((0, 2)))
    blocked = pad(grid, radius, resolution)
    a = cell_of(start, origin, resolution, grid.shape)
    b = cell_of(target, origin, resolution, grid.shape)
    if a is None or b is None or blocked[a] or blocked[b]:
        return none
    mcp = MCP_Geometric(np.where(blocked, np.inf, 1.0), fully_connected=True)
    cumulative, _ = mcp.find_costs([a], [b])
    steps = float(cumulative[b])
    if not np.isfinite(steps):
        return none
    cells = np.array(mcp.traceback(b), dtype=np.float64)
    centres = np.asarray(origin, float) + (cells[:, ::-1] + 0.5) * resolution
    points = np.vstack([np.asarray(start, float), centres, np.asarray(target, float)])
    offsets = np.linalg.norm(points[1] - points[0]) + np.linalg.norm(points[-1] - points[-2])
    return steps * resolution + float(offsets), points


def optimal_length(grid: np.ndarray, origin, resolution: float, start, target, radius: float) -> float:
    """Shortest start-target path length (m) for a disc of ``radius``; inf when there is none."""
    return shortest_path(grid, origin, resolution, start, target, radius)[0]


# The study's A* normaliser (knmcguire/bug_algorithms, matlab/astar_on_environment.m lines 6-11,
# called as astar_on_environment(img, [2 2], [11 11]) by every bug_performance_plots*.m): the
# 140 x 140 environment.png at 10 pixels per metre, 255 pixels blocked, no padding (the imdilate
# is commented out), 8 neighbours at cost 1 and sqrt 2 (ASTARPATH.m line 113, Connecting_Distance
# 1), from pixel (110, 110) to pixel (floor(2 * 10), floor(2 * 10)) = (20, 20), 1-based, i.e.
# cells 109 and 19 counted from 0; the length is the summed steps / 10 m. The two cells are fixed
# pixels of the map, not the robot's start and the target.
STUDY_GRID_SHAPE = (140, 140)
STUDY_RESOLUTION = 0.1  # m per pixel
STUDY_ASTAR_CELLS = ((109, 109), (19, 19))  # (row, col) from 0: start pixel, goal pixel


def study_astar_length(grid: np.ndarray, resolution: float) -> float:
    """The study's A* length (m) on a raw grid; NaN for a grid that is not the study's 140 x 140
    pixels of 0.1 m, inf when the goal pixel is a wall or unreachable (the study's A* then fails)."""
    if tuple(grid.shape) != STUDY_GRID_SHAPE or abs(float(resolution) - STUDY_RESOLUTION) > 1e-9:
        return float("nan")
    a, b = STUDY_ASTAR_CELLS
    if grid[b]:
        return float("inf")
    cost = np.where(grid, np.inf, 1.0)
    cost[a] = 1.0  # ASTARPATH opens its start cell even when the map blocks it
    cumulative, _ = MCP_Geometric(cost, fully_connected=True).find_costs([a], [b])
    return float(cumulative[b]) * float(resolution)
