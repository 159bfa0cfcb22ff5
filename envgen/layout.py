"""From the coarse corridor mask to the fine wall grid: widen, clear, outline, rooms, doors, border.

Each step follows the study generator's image operations (``makeBoundariesCorridors``,
``makeRooms``, ``makeRandomOpenings`` and the border rectangle of argos_bridge's
``random_environment_generator.cpp``) on the (H, W) grid, row 0 at the lowest y. The
``ArenaSpec`` string fields select bugjax's earlier rule for a step instead.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from envgen.spec import ArenaSpec

_SQUARE = np.ones((3, 3), dtype=bool)


def layout(spec: ArenaSpec, corridors: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Fine (H, W) bool wall grid from the coarse corridor mask, drawing the doors from ``rng``."""
    res = spec.resolution
    free = corridor_space(spec, corridors)

    if spec.outline == "inner":
        outline = inner_outline(free)
    else:
        outline = ndimage.binary_dilation(free, structure=_SQUARE) & ~free
    walls = outline.copy()
    if spec.room_split == "once":
        split_rooms_once(walls, ~free, spec.room_max / res)
    else:
        split_rooms_halving(walls, ~free, spec.room_max / res)

    n = walls.shape[0]
    half = round(spec.door_width / res) // 2
    if spec.door_shape == "square":
        candidates = outline.copy()
        candidates[:, 0] = False
    else:
        candidates = outline.copy()
        candidates[[0, -1], :] = False
        candidates[:, [0, -1]] = False
    rows, cols = np.nonzero(candidates)
    chosen = rng.random(len(rows)) < spec.door_fraction
    for r, c in zip(rows[chosen].tolist(), cols[chosen].tolist()):
        if spec.door_shape == "square":
            walls[max(r - half, 0):r + half + 1, max(c - half, 0):c + half + 1] = False
        else:
            _cut_line(walls, outline, r, c, half)

    thick = round(spec.wall_thickness / res)
    grown = walls.copy()
    for i in range(thick):
        for j in range(thick):
            grown[:n - i, :n - j] |= walls[i:, j:]
    b = round(spec.border_width / res)
    grown[:b, :] = grown[-b:, :] = True
    grown[:, :b] = grown[:, -b:] = True
    return grown


def inner_outline(free: np.ndarray) -> np.ndarray:
    """The free region's own edge cells, as the study's 4-connected contour drawing has them.

    These are the free cells with a blocked cell (or the grid's edge) among their 8 neighbours,
    except at a concave corner whose blocked diagonal lies toward higher columns: there the
    contour passes through that blocked diagonal cell instead of the free corner cell (OpenCV's
    ``drawContours`` with ``LINE_4``, checked pixel for pixel on generated layouts).
    """
    outline = free & ~ndimage.binary_erosion(free, structure=_SQUARE, border_value=0)
    cross = np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]], dtype=bool)
    corner = outline & ndimage.binary_erosion(free, structure=cross, border_value=0)
    blocked = np.pad(~free, 1, constant_values=True)
    n_rows, n_cols = free.shape
    diagonal = {(dr, dc): blocked[1 + dr:1 + dr + n_rows, 1 + dc:1 + dc + n_cols]
                for dr in (-1, 1) for dc in (-1, 1)}
    moved = corner & ~(diagonal[-1, -1] | diagonal[1, -1]) & (diagonal[-1, 1] | diagonal[1, 1])
    outline &= ~moved
    for dr in (-1, 1):
        rows, cols = np.nonzero(moved & diagonal[dr, 1])
        outline[rows + dr, cols + 1] = True
    return outline


def corridor_space(spec: ArenaSpec, corridors: np.ndarray) -> np.ndarray:
    """Fine (H, W) mask of the widened corridors and the two clear squares."""
    k = round(spec.cell_size / spec.resolution)
    free = np.kron(corridors, np.ones((k, k), dtype=bool))
    grow = round((spec.corridor_width - spec.cell_size) / 2 / spec.resolution)
    if grow > 0:
        free = ndimage.binary_dilation(free, structure=np.ones((2 * grow + 1, 2 * grow + 1), bool))
    for point in (spec.start, spec.target):
        free |= clear_square(spec, point, free.shape[0])
    return free


def clear_square(spec: ArenaSpec, point, n: int) -> np.ndarray:
    """(n, n) mask of the wall-free square around a start or target point.

    "cell": the cells within ``clear_size / 2`` (ends included) of the centre cell of the coarse
    cell holding the point; "point": the cells whose centres lie within ``clear_size / 2`` of it.
    """
    res = spec.resolution
    if spec.clear_centre == "cell":
        k = round(spec.cell_size / res)
        half = round(spec.clear_size / 2 / res)
        index = np.arange(n)
        near = []
        for coordinate in point:
            coarse = min(int(np.floor((coordinate + spec.size / 2) / spec.cell_size)), spec.cells - 1)
            near.append(np.abs(index - (coarse * k + k // 2)) <= half)
        near_x, near_y = near
    else:
        centres = -spec.size / 2 + (np.arange(n) + 0.5) * res
        near_x = np.abs(centres - point[0]) < spec.clear_size / 2
        near_y = np.abs(centres - point[1]) < spec.clear_size / 2
    return near_y[:, None] & near_x[None, :]


def split_rooms_once(walls: np.ndarray, blocked: np.ndarray, most: float) -> None:
    """Split every block's bounding box once across each side at least ``most`` cells long.

    The boxes are those of the blocks (8-connected non-free regions) and of the free islands
    inside them (grown by one cell, the box of the block cells around the island). Across a side
    of s cells the wall goes at offsets 0, s // 2 and, when s is odd, s - 1, on blocked cells only.
    """
    labels, _ = ndimage.label(blocked, structure=_SQUARE)
    boxes = [(b[0].start, b[0].stop, b[1].start, b[1].stop) for b in ndimage.find_objects(labels)]
    islands, _ = ndimage.label(~blocked)
    n_rows, n_cols = blocked.shape
    edge = set(np.unique(np.concatenate([islands[0], islands[-1], islands[:, 0], islands[:, -1]])).tolist())
    for index, b in enumerate(ndimage.find_objects(islands), start=1):
        if b is not None and index not in edge:
            boxes.append((max(b[0].start - 1, 0), min(b[0].stop + 1, n_rows),
                          max(b[1].start - 1, 0), min(b[1].stop + 1, n_cols)))
    for r0, r1, c0, c1 in boxes:
        height, width = r1 - r0, c1 - c0
        if width >= most - 1e-9:
            for c in range(c0, c1, width // 2):
                walls[r0:r1, c] |= blocked[r0:r1, c]
        if height >= most - 1e-9:
            for r in range(r0, r1, height // 2):
                walls[r, c0:c1] |= blocked[r, c0:c1]


def split_rooms_halving(walls: np.ndarray, blocked: np.ndarray, most: float) -> None:
    """Halve each block (4-connected non-free region) by interior walls while it exceeds ``most`` cells."""
    labels, _ = ndimage.label(blocked)
    for index, box in enumerate(ndimage.find_objects(labels), start=1):
        region = labels == index
        stack = [(box[0].start, box[0].stop, box[1].start, box[1].stop)]
        while stack:
            r0, r1, c0, c1 = stack.pop()
            if max(r1 - r0, c1 - c0) <= most + 1e-9:
                continue
            if c1 - c0 >= r1 - r0:
                m = (c0 + c1) // 2
                walls[r0:r1, m] |= region[r0:r1, m]
                stack += [(r0, r1, c0, m), (r0, r1, m + 1, c1)]
            else:
                m = (r0 + r1) // 2
                walls[m, c0:c1] |= region[m, c0:c1]
                stack += [(r0, m, c0, c1), (m + 1, r1, c0, c1)]


def _cut_line(walls: np.ndarray, outline: np.ndarray, r: int, c: int, half: int) -> None:
    """Open ``2 half + 1`` cells of wall centred on (r, c), along the outline's longer run there.

    Only that one line of cells is removed, so walls meeting the door's wall keep their ends;
    the outermost row and column stay closed.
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
