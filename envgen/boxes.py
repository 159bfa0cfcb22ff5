"""Wall boxes <-> occupancy grid: rasterising boxes, merging wall cells into few boxes, clearance.

A box is a row ``(cx, cy, hx, hy)``: centre and half sizes of an axis-aligned rectangle (m).
A grid is ``(H, W)`` bool, True = wall, row 0 at the lowest y, ``origin`` the world xy of its
lower-left corner, ``resolution`` metres per cell.
"""

from __future__ import annotations

import numpy as np

# Box edges closer than this (in cells) to a grid line count as on it: boxes built from cells
# land exactly on grid lines up to float rounding, and must rasterise back to the same cells.
_SNAP = 1e-6
_DECIMALS = 10


def rasterise(walls: np.ndarray, shape: tuple[int, int], origin, resolution: float) -> np.ndarray:
    """Grid of the cells whose interior overlaps any box (True = wall)."""
    grid = np.zeros(shape, dtype=bool)
    walls = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
    if len(walls) == 0:
        return grid
    ox, oy = float(origin[0]), float(origin[1])
    x0 = (walls[:, 0] - walls[:, 2] - ox) / resolution
    x1 = (walls[:, 0] + walls[:, 2] - ox) / resolution
    y0 = (walls[:, 1] - walls[:, 3] - oy) / resolution
    y1 = (walls[:, 1] + walls[:, 3] - oy) / resolution
    c0 = np.clip(np.floor(x0 + _SNAP), 0, shape[1]).astype(int)
    c1 = np.clip(np.ceil(x1 - _SNAP), 0, shape[1]).astype(int)
    r0 = np.clip(np.floor(y0 + _SNAP), 0, shape[0]).astype(int)
    r1 = np.clip(np.ceil(y1 - _SNAP), 0, shape[0]).astype(int)
    for a, b, c, d in zip(r0, r1, c0, c1):
        grid[a:b, c:d] = True
    return grid


def merge_cells(grid: np.ndarray, origin, resolution: float) -> np.ndarray:
    """Few axis-aligned boxes whose union is exactly the grid's wall cells, as (N, 4) rows.

    Greedy rectangle cover, hand-written because no maintained library offers one: take the
    first uncovered wall cell in row-major order, grow a rectangle from it both ways (a full
    horizontal run grown up/down, and a full vertical run grown left/right, both over any wall
    cells, covered or not), keep the one covering more uncovered cells. Boxes may overlap, which
    lets a straight wall stay one box through the junctions it crosses.
    """
    grid = np.asarray(grid, dtype=bool)
    height, width = grid.shape
    covered = ~grid
    rects = []
    rows, cols = np.nonzero(grid)
    for r, c in zip(rows.tolist(), cols.tolist()):
        if covered[r, c]:
            continue
        best = max((_grow_horizontal(grid, r, c), _grow_vertical(grid, r, c)),
                   key=lambda rc: (~covered[rc[0]:rc[1], rc[2]:rc[3]]).sum())
        r0, r1, c0, c1 = best
        covered[r0:r1, c0:c1] = True
        rects.append(best)
    rects = np.array(rects, dtype=np.float64).reshape(-1, 4)
    ox, oy = float(origin[0]), float(origin[1])
    r0, r1, c0, c1 = rects.T
    merged = np.stack([ox + (c0 + c1) * resolution / 2, oy + (r0 + r1) * resolution / 2,
                       (c1 - c0) * resolution / 2, (r1 - r0) * resolution / 2], axis=1)
    # Rounding strips float noise (-0.5499999999999998 -> -0.55) far below the snap tolerance.
    return np.round(merged, _DECIMALS)


def _run(line: np.ndarray, i: int) -> tuple[int, int]:
    """[start, stop) of the run of True in a 1-D array that contains index i."""
    lo = i
    while lo > 0 and line[lo - 1]:
        lo -= 1
    hi = i + 1
    while hi < len(line) and line[hi]:
        hi += 1
    return lo, hi


def _grow_horizontal(grid, r, c):
    c0, c1 = _run(grid[r], c)
    r0, r1 = r, r + 1
    while r0 > 0 and grid[r0 - 1, c0:c1].all():
        r0 -= 1
    while r1 < grid.shape[0] and grid[r1, c0:c1].all():
        r1 += 1
    return r0, r1, c0, c1


def _grow_vertical(grid, r, c):
    r0, r1 = _run(grid[:, c], r)
    c0, c1 = c, c + 1
    while c0 > 0 and grid[r0:r1, c0 - 1].all():
        c0 -= 1
    while c1 < grid.shape[1] and grid[r0:r1, c1].all():
        c1 += 1
    return r0, r1, c0, c1


def clearance(walls: np.ndarray, point) -> float:
    """Euclidean distance from a world point to the nearest box (0 inside a box, inf if none)."""
    walls = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
    if len(walls) == 0:
        return float("inf")
    dx = np.maximum(np.abs(point[0] - walls[:, 0]) - walls[:, 2], 0.0)
    dy = np.maximum(np.abs(point[1] - walls[:, 1]) - walls[:, 3], 0.0)
    return float(np.hypot(dx, dy).min())
