"""Layout statistics of generated arenas, for comparing a generator with the study's maps.

Per arena (all on the raw occupancy grid, no robot padding):

- ``raw_path``: the 8-connected geometric shortest path (``skimage.graph.MCP_Geometric``, steps
  of 1 and sqrt 2 cells) between the cells holding the start and the target, centre to centre,
  in metres; inf without one. The study's A* on its maps measures the same.
- ``wall_fraction``: wall cells over all cells of the grid, border included.
- ``rooms``: 4-connected free regions of the door-free layout (the same seed and spec with
  ``door_fraction = 0``) that lie outside the widened corridors and clear squares and cover at
  least ``ROOM_MIN_AREA``; smaller ones are slivers left between split lines.
- ``doors``: 8-connected groups of wall cells that the door-free layout has and the arena lacks
  (overlapping openings count once).
- ``dead_ends``: coarse corridor cells with exactly one 4-neighbouring corridor cell (no
  wrapping: the arena has none).
- ``optimal_length``: bugjax's padded optimal path (``Arena.optimal_length``).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy import ndimage
from skimage.graph import MCP_Geometric

from envgen import paths
from envgen.generate import generate_with_corridors
from envgen.layout import corridor_space
from envgen.spec import ArenaSpec

ROOM_MIN_AREA = 1.0  # m^2
FIELDS = ("raw_path", "wall_fraction", "rooms", "doors", "dead_ends", "optimal_length", "walls")


def raw_path(grid: np.ndarray, origin, resolution: float, start, target) -> float:
    """Unpadded 8-connected shortest path (m) between the start and target cells; inf if none."""
    a = paths.cell_of(start, origin, resolution, grid.shape)
    b = paths.cell_of(target, origin, resolution, grid.shape)
    if a is None or b is None or grid[a] or grid[b]:
        return float("inf")
    mcp = MCP_Geometric(np.where(grid, np.inf, 1.0), fully_connected=True)
    cumulative, _ = mcp.find_costs([a], [b])
    return float(cumulative[b]) * resolution


def dead_ends(corridors: np.ndarray) -> int:
    """Corridor cells with exactly one 4-neighbouring corridor cell."""
    cross = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]])
    neighbours = ndimage.convolve(corridors.astype(int), cross, mode="constant", cval=0)
    return int((corridors & (neighbours == 1)).sum())


def arena_stats(spec: ArenaSpec, seed: int) -> dict:
    """The statistics above for the arena ``generate(spec, seed)``."""
    arena, corridors = generate_with_corridors(spec, seed)
    closed, closed_corridors = generate_with_corridors(dataclasses.replace(spec, door_fraction=0.0), seed)
    if not np.array_equal(closed_corridors, corridors):
        raise ValueError(f"seed {seed}: the door-free layout took another walk")
    space = corridor_space(spec, corridors)
    labels, _ = ndimage.label(~closed.grid)
    sizes = ndimage.sum_labels(np.ones_like(labels), labels, index=np.arange(labels.max() + 1))
    in_corridor = np.unique(labels[space & ~closed.grid])
    room_ids = [i for i in range(1, labels.max() + 1)
                if i not in set(in_corridor.tolist()) and sizes[i] * arena.resolution ** 2 >= ROOM_MIN_AREA]
    _, doors = ndimage.label(closed.grid & ~arena.grid, structure=np.ones((3, 3)))
    return {
        "seed": seed,
        "raw_path": raw_path(arena.grid, arena.origin, arena.resolution, arena.start, arena.target),
        "wall_fraction": float(arena.grid.mean()),
        "rooms": len(room_ids),
        "doors": int(doors),
        "dead_ends": dead_ends(corridors),
        "optimal_length": arena.optimal_length,
        "walls": len(arena.walls),
    }


def summary(rows: list[dict]) -> dict:
    """Median, quartiles, min, max and mean of each statistic over arenas."""
    out = {}
    for name in FIELDS:
        values = np.array([r[name] for r in rows], dtype=float)
        q1, med, q3 = np.percentile(values, [25, 50, 75])
        out[name] = {"median": float(med), "q1": float(q1), "q3": float(q3), "min": float(values.min()),
                     "max": float(values.max()), "mean": float(values.mean())}
    return out
