"""The corridor-agent arena generator of McGuire et al. 2019, Appendix B (Fig. B.17).

``generate(spec, seed)`` lays out an indoor arena in six steps, all drawn from one
``numpy.random.Generator(PCG64(seed))`` stream, so a seed gives a byte-identical arena on any
machine:

1. Two corridor agents start in the coarse cells (``spec.cell_size``) holding the start and the
   target, with uniform random headings. Each tick each agent goes straight, turns left or turns
   right (``p_straight``, ``p_left``, ``p_right``), moves one cell and marks it as corridor, until
   more than ``corridor_fraction`` of the cells are corridor.
2. The start and target cells must be 4-connected through corridor cells; otherwise the walk is
   drawn again from the same stream.
3. Corridors are widened to ``corridor_width`` and a ``clear_size`` square is cleared around the
   start and the target; the cells just outside this free space (its outline) become walls.
4. The remaining blocks become rooms, halved by interior walls while wider or taller than
   ``room_max``.
5. About ``door_fraction`` of the corridor-outline cells become the centre of a
   ``door_width`` opening cut along the outline wall there (the border wall stays).
6. A border wall closes the arena; the wall cells are merged into boxes, and the arena must give
   the robot its clearance and a collision-free start-target path (else redraw from step 1).
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from envgen import boxes, paths
from envgen.arena import Arena, from_grid
from envgen.errors import ArenaError
from envgen.spec import ArenaSpec

# Headings as (d_row, d_col) on the coarse grid (row = y); index + 1 is a left (CCW) turn.
_HEADINGS = ((0, 1), (1, 0), (0, -1), (-1, 0))


def generate(spec: ArenaSpec | None = None, seed: int = 0) -> Arena:
    """A checked arena for ``seed`` (a non-negative integer); pure and deterministic."""
    spec = spec or ArenaSpec()
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ArenaError(f"seed must be a non-negative integer, got {seed!r}")
    seed = int(seed)
    spec.check_generator()
    rng = np.random.Generator(np.random.PCG64(seed))
    origin = np.array([-spec.size / 2, -spec.size / 2])
    for _ in range(spec.max_attempts):
        corridors = walk_corridors(spec, rng)
        if corridors is None or not _connected(corridors, *_coarse_cells(spec)):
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
        return from_grid(grid, origin, spec.resolution, spec.start, spec.target, spec.heading,
                         spec=spec, seed=seed, source="generated", walls=walls)
    raise ArenaError(f"seed {seed}: no valid arena in max_attempts={spec.max_attempts} draws; "
                     "raise max_attempts or corridor_fraction")


def _coarse_cells(spec: ArenaSpec) -> tuple[tuple[int, int], tuple[int, int]]:
    """(row, col) of the coarse cells holding the start and the target."""
    def cell(point):
        col = int(np.floor((point[0] + spec.size / 2) / spec.cell_size))
        row = int(np.floor((point[1] + spec.size / 2) / spec.cell_size))
        return min(row, spec.cells - 1), min(col, spec.cells - 1)
    return cell(spec.start), cell(spec.target)


def walk_corridors(spec: ArenaSpec, rng: np.random.Generator) -> np.ndarray | None:
    """Coarse (cells, cells) bool corridor mask from the two agents' walk; None if it stalls."""
    n = spec.cells
    corridors = np.zeros((n, n), dtype=bool)
    agents = [list(cell) for cell in _coarse_cells(spec)]
    headings = [int(h) for h in rng.integers(0, 4, size=2)]
    for r, c in agents:
        corridors[r, c] = True
    goal = spec.corridor_fraction * n * n
    inside = lambda r, c: 0 <= r < n and 0 <= c < n  # noqa: E731
    for _ in range(spec.max_agent_ticks):
        for i, (r, c) in enumerate(agents):
            if corridors.sum() > goal:
                return corridors
            u = rng.random()
            turn = 0 if u < spec.p_straight else (1 if u < spec.p_straight + spec.p_left else -1)
            h = (headings[i] + turn) % 4
            if not inside(r + _HEADINGS[h][0], c + _HEADINGS[h][1]):
                side = 1 if rng.random() < 0.5 else -1
                for option in ((h + side) % 4, (h - side) % 4, (h + 2) % 4):
                    if inside(r + _HEADINGS[option][0], c + _HEADINGS[option][1]):
                        h = option
                        break
            headings[i] = h
            agents[i] = [r + _HEADINGS[h][0], c + _HEADINGS[h][1]]
            corridors[agents[i][0], agents[i][1]] = True
    return corridors if corridors.sum() > goal else None


def _connected(corridors: np.ndarray, a, b) -> bool:
    labels, _ = ndimage.label(corridors)  # 4-connected by default
    return labels[a] != 0 and labels[a] == labels[b]


def layout(spec: ArenaSpec, corridors: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Fine (H, W) wall grid from the coarse corridor mask: widen, clear, outline, rooms, doors."""
    res = spec.resolution
    k = round(spec.cell_size / res)
    n = corridors.shape[0] * k
    free = np.kron(corridors, np.ones((k, k), dtype=bool))
    grow = round((spec.corridor_width - spec.cell_size) / 2 / res)
    if grow > 0:
        free = ndimage.binary_dilation(free, structure=np.ones((2 * grow + 1, 2 * grow + 1), bool))
    centres = -spec.size / 2 + (np.arange(n) + 0.5) * res
    for point in (spec.start, spec.target):
        near_x = np.abs(centres - point[0]) < spec.clear_size / 2
        near_y = np.abs(centres - point[1]) < spec.clear_size / 2
        free |= near_y[:, None] & near_x[None, :]

    outline = ndimage.binary_dilation(free, structure=np.ones((3, 3), bool)) & ~free
    border = np.zeros((n, n), dtype=bool)
    border[[0, -1], :] = True
    border[:, [0, -1]] = True
    walls = outline | border
    _split_rooms(walls, ~free, spec.room_max, res)

    doors = outline & ~border
    rows, cols = np.nonzero(doors)
    chosen = rng.random(len(rows)) < spec.door_fraction
    half = round(spec.door_width / res) // 2
    for r, c in zip(rows[chosen].tolist(), cols[chosen].tolist()):
        _cut_door(walls, outline, r, c, half)
    return walls


def _cut_door(walls: np.ndarray, outline: np.ndarray, r: int, c: int, half: int) -> None:
    """Open ``2 half + 1`` cells of wall centred on (r, c), along the outline's longer run there.

    Only that one line of cells is removed, so walls meeting the door's wall keep their ends;
    the border row and column stay closed.
    """
    n_rows, n_cols = walls.shape
    across = _run_length(outline[r, :], c)
    along = _run_length(outline[:, c], r)
    if across >= along:
        walls[r, max(c - half, 1):min(c + half + 1, n_cols - 1)] = False
    else:
        walls[max(r - half, 1):min(r + half + 1, n_rows - 1), c] = False


def _run_length(line: np.ndarray, i: int) -> int:
    """Length of the run of True in a 1-D array through index i."""
    breaks = np.flatnonzero(~line)
    lo = breaks[breaks < i].max(initial=-1)
    hi = breaks[breaks > i].min(initial=len(line))
    return int(hi - lo - 1)


def _split_rooms(walls: np.ndarray, blocked: np.ndarray, room_max: float, res: float) -> None:
    """Halve each block (connected non-free region) by interior walls while it exceeds room_max."""
    labels, _ = ndimage.label(blocked)
    for index, box in enumerate(ndimage.find_objects(labels), start=1):
        region = labels == index
        stack = [(box[0].start, box[0].stop, box[1].start, box[1].stop)]
        while stack:
            r0, r1, c0, c1 = stack.pop()
            height, width = (r1 - r0) * res, (c1 - c0) * res
            if max(height, width) <= room_max + 1e-9:
                continue
            if width >= height:
                m = (c0 + c1) // 2
                walls[r0:r1, m] |= region[r0:r1, m]
                stack += [(r0, r1, c0, m), (r0, r1, m + 1, c1)]
            else:
                m = (r0 + r1) // 2
                walls[m, c0:c1] |= region[m, c0:c1]
                stack += [(r0, m, c0, c1), (m + 1, r1, c0, c1)]
