"""The corridor-agent arena generator of McGuire et al. 2019, Appendix B (Fig. B.17).

``generate(spec, seed)`` lays out an indoor arena in six steps, all drawn from one
``numpy.random.Generator(PCG64(seed))`` stream, so a seed gives a byte-identical arena on any
machine. With the default spec each step is the study generator's (argos_bridge
``random_environment_generator.cpp``):

1. Two corridor agents walk the coarse grid from the start and target cells, wrapping around its
   edges, until more than ``corridor_fraction`` of the cells are corridor (``envgen.walk``).
2. The start and target cells must be 4-connected through corridor cells; otherwise the walk is
   drawn again from the same stream.
3. Corridors are widened to ``corridor_width``, a ``clear_size`` square is cleared around the
   start and target cells, and the free region's edge cells become walls (``envgen.layout``).
4. Each remaining block at least ``room_max`` wide (tall) is split once down its middle.
5. About ``door_fraction`` of the corridor-outline cells become the centre of a
   ``door_width`` square in which every wall is removed.
6. A ``border_width`` border wall closes the arena; the wall cells are merged into boxes, and the
   arena must give the robot its clearance and a collision-free start-target path (else redraw
   from step 1).
7. Only when the spec asks for them (not the study's): ``boxes`` furniture boxes and ``pillars``
   round pillars are placed in the rooms (``envgen.obstacles.furnish``); a set that blocks the
   start-target path is drawn again, up to ``max_attempts`` times, before the arena is redrawn.
"""

from __future__ import annotations

import numpy as np

from envgen import boxes, obstacles, paths
from envgen.arena import Arena, from_grid
from envgen.errors import ArenaError
from envgen.layout import corridor_space, layout
from envgen.spec import ArenaSpec
from envgen.walk import connected, start_cells, walk_corridors

__all__ = ["generate", "generate_with_corridors", "layout", "walk_corridors"]


def generate(spec: ArenaSpec | None = None, seed: int = 0) -> Arena:
    """A checked arena for ``seed`` (a non-negative integer); pure and deterministic."""
    return generate_with_corridors(spec, seed)[0]


def generate_with_corridors(spec: ArenaSpec | None = None, seed: int = 0) -> tuple[Arena, np.ndarray]:
    """``generate``'s arena and the coarse (cells, cells) corridor mask it was laid out from."""
    spec = spec or ArenaSpec()
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ArenaError(f"seed must be a non-negative integer, got {seed!r}")
    seed = int(seed)
    spec.check_generator()
    rng = np.random.Generator(np.random.PCG64(seed))
    origin = np.array([-spec.size / 2, -spec.size / 2])
    for _ in range(spec.max_attempts):
        corridors = walk_corridors(spec, rng)
        if corridors is None or not connected(corridors, *start_cells(spec)):
            continue
        grid = layout(spec, corridors, rng)
        walls = boxes.merge_cells(grid, origin, spec.resolution)
        if len(walls) > spec.max_walls:
            raise ArenaError(f"seed {seed}: arena needs {len(walls)} wall boxes, more than "
                             f"max_walls={spec.max_walls}; raise max_walls or lower door_fraction")
        if min(boxes.clearance(walls, spec.start), boxes.clearance(walls, spec.target)) < spec.robot_radius:
            continue
        if not np.isfinite(paths.optimal_length(grid, origin, spec.resolution, spec.start,
                                                spec.target, spec.robot_radius)):
            continue
        shapes = (None, None)
        if spec.obstacles:
            shapes = _furnish(spec, grid, corridors, origin, rng)
            if shapes is None:
                continue
        return from_grid(grid, origin, spec.resolution, spec.start, spec.target, spec.heading,
                         spec=spec, seed=seed, source="generated", walls=walls, obstacles=shapes[0],
                         pillars=shapes[1]), corridors
    raise ArenaError(f"seed {seed}: no valid arena in max_attempts={spec.max_attempts} draws; "
                     "raise max_attempts or corridor_fraction")


def _furnish(spec: ArenaSpec, grid: np.ndarray, corridors: np.ndarray, origin, rng):
    """(boxes, pillars) in the rooms that keep the start and target clear and connected, or None."""
    rooms = ~grid & ~corridor_space(spec, corridors)
    for _ in range(spec.max_attempts):
        found = obstacles.furnish(spec, grid, rooms, origin, rng)
        full = grid | obstacles.rasterise(*found, grid.shape, origin, spec.resolution)
        gap = min(obstacles.clearance(*found, spec.start), obstacles.clearance(*found, spec.target))
        if gap >= spec.robot_radius and np.isfinite(paths.optimal_length(
                full, origin, spec.resolution, spec.start, spec.target, spec.robot_radius)):
            return found
    return None


