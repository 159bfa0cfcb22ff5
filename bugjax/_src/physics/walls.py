"""Arena walls as fixed-size slot arrays (numpy), and the nearest-wall capacity check.

An arena's walls are rows ``(cx, cy, hx, hy)`` (``envgen.arena.Arena.walls``). The MJX backend
stores them as box geoms ``pos = (cx, cy, h/2)``, ``size = (hx, hy, h/2)`` in ``slots`` slots; unused
slots are parked far below the floor (``PARK_Z``) where neither the collider nor a ray reaches them.

MJX steps a small physics model holding only the ``active`` walls nearest to the robot, refreshed
every control tick (see ``bugjax._src.physics.mjx``). That is exact as long as no point of the free space
lies within :data:`REACH` of more than ``active`` walls: :func:`crowding` bounds that number and
:func:`check_capacity` refuses arenas that exceed it, and :func:`active_for` picks the count
for a batch when none is given.

Free-standing obstacles (``Arena.obstacles``, boxes turned by a yaw, and ``Arena.pillars``, round
pillars) ride along: :func:`boxes` lists the walls then the turned boxes as ``(cx, cy, hx, hy,
yaw)`` rows for the box slots, :func:`pack_pillars` fills cylinder slots. The capacity bounds run
on axis-aligned bounding boxes (:func:`bounds`), which contain the shapes, so a gap between two
bounds is never more than the gap between the shapes and the counts stay upper bounds: the proof
that no contact is dropped holds for them too (pillars count apart, in their own slots).
"""

from __future__ import annotations

import numpy as np

from bugjax._src import robot
from bugjax._src.errors import BugjaxError
from bugjax._src.physics.model import PARK_Z

# Centre-to-wall distance within which a wall can be touched during one control tick: the body
# radius, one tick at the top wheel speed, and 2 cm slack for penetration and rounding.
REACH = robot.BODY_RADIUS + robot.MAX_WHEEL_SPEED * robot.WHEEL_RADIUS * robot.CONTROL_DT + 0.02


def boxes(arena) -> np.ndarray:
    """(N + M, 5) rows ``(cx, cy, hx, hy, yaw)``: the arena's walls (yaw 0), then its turned boxes."""
    walls = np.asarray(arena.walls, np.float64).reshape(-1, 4)
    turned = np.asarray(getattr(arena, "obstacles", np.zeros((0, 5))), np.float64).reshape(-1, 5)
    return np.concatenate([np.column_stack([walls, np.zeros(len(walls))]), turned])


def pillars(arena) -> np.ndarray:
    """(P, 3) rows ``(cx, cy, r)`` of the arena's round pillars (none for the study's arenas)."""
    return np.asarray(getattr(arena, "pillars", np.zeros((0, 3))), np.float64).reshape(-1, 3)


def bounds(arena) -> np.ndarray:
    """(N + M, 4) axis-aligned bounding boxes of the arena's box slots (walls and turned boxes)."""
    rows = boxes(arena)
    c, s = np.abs(np.cos(rows[:, 4])), np.abs(np.sin(rows[:, 4]))
    return np.column_stack([rows[:, 0], rows[:, 1], c * rows[:, 2] + s * rows[:, 3],
                            s * rows[:, 2] + c * rows[:, 3]])


def pillar_bounds(arena) -> np.ndarray:
    """(P, 4) bounding squares of the arena's pillars."""
    p = pillars(arena)
    return np.column_stack([p[:, 0], p[:, 1], p[:, 2], p[:, 2]])


def pack_yaw(walls, slots: int) -> np.ndarray:
    """(slots,) yaw of each box slot: column 4 of (N, 5) rows, 0 for (N, 4) rows and unused slots."""
    walls = np.asarray(walls, dtype=np.float64)
    yaw = np.zeros(slots)
    if walls.size and walls.shape[-1] == 5:
        yaw[:len(walls)] = walls[:, 4]
    return yaw


def pack_pillars(rows, wall_height: float, slots: int, name: str = "arena") -> tuple[np.ndarray, np.ndarray]:
    """(pos, size), each (slots, 3), of cylinder slots for pillars (P, 3); size = (r, h/2, 0) as
    MuJoCo's cylinder; unused slots parked below the floor."""
    rows = np.asarray(rows, dtype=np.float64).reshape(-1, 3)
    if len(rows) > slots:
        raise BugjaxError(f"{name} has {len(rows)} pillars but the model has {slots} pillar slots; "
                          f"raise pillar_slots to at least {len(rows)}")
    if not np.all(np.isfinite(rows)) or np.any(rows[:, 2] <= 0):
        raise BugjaxError(f"{name} has a pillar with a non-finite centre or a non-positive radius")
    pos = np.zeros((slots, 3))
    size = np.full((slots, 3), 0.05)
    size[:, 2] = 0.0
    pos[:, 2] = PARK_Z - np.arange(slots)
    n = len(rows)
    pos[:n, :2] = rows[:, :2]
    pos[:n, 2] = wall_height / 2
    size[:n, 0] = rows[:, 2]
    size[:n, 1] = wall_height / 2
    return pos, size


def pack(walls, wall_height: float, slots: int, name: str = "arena") -> tuple[np.ndarray, np.ndarray]:
    """(pos, size), each (slots, 3) float64, for ``walls`` (N, 4), or (N, 5) rows with a yaw
    (:func:`pack_yaw` holds it); unused slots parked."""
    walls = np.asarray(walls, dtype=np.float64)
    walls = walls.reshape(-1, walls.shape[-1] if walls.size else 4)[:, :4]
    if len(walls) > slots:
        raise BugjaxError(
            f"{name} has {len(walls)} walls but the model has {slots} wall slots; "
            f"raise wall_slots to at least {len(walls)}"
        )
    if not np.all(np.isfinite(walls)) or np.any(walls[:, 2:] <= 0):
        raise BugjaxError(f"{name} has a wall with a non-finite centre or a non-positive half size")
    if not wall_height > 0:
        raise BugjaxError(f"{name} has wall height {wall_height}; it must be > 0")
    pos = np.zeros((slots, 3))
    size = np.full((slots, 3), 0.05)
    pos[:, 2] = PARK_Z - np.arange(slots)
    n = len(walls)
    pos[:n, :2] = walls[:, :2]
    pos[:n, 2] = wall_height / 2
    size[:n, :2] = walls[:, 2:]
    size[:n, 2] = wall_height / 2
    return pos, size


def _gaps(walls: np.ndarray) -> np.ndarray:
    """(N, N) Chebyshev gap between the boxes (0 where they touch or overlap)."""
    lo, hi = walls[:, :2] - walls[:, 2:], walls[:, :2] + walls[:, 2:]
    gap = np.maximum(lo[:, None, :] - hi[None, :, :], lo[None, :, :] - hi[:, None, :])
    return np.maximum(gap, 0.0).max(axis=-1)


def crowding(walls, reach: float = REACH) -> int:
    """Upper bound on how many walls lie within ``reach`` of any single point.

    Walls within ``reach`` of one point are pairwise at most ``2 reach`` apart, so 1 + the most
    such neighbours of any wall bounds the count (a cheap O(N^2) test).
    """
    walls = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
    if len(walls) == 0:
        return 0
    near = _gaps(walls) <= 2 * reach
    return int(near.sum(axis=1).max())


def dense_count(walls, reach: float, step: float) -> int:
    """Most walls within ``reach + step / sqrt 2`` of a lattice point (spacing ``step``).

    Every point is within ``step / sqrt 2`` of a lattice point, so this never undercounts; it is
    the fallback where :func:`crowding`'s bound is loose. Each wall adds 1 to the lattice points
    of its own window (its box grown by the reach), so the cost is the walls' area, not N x grid.
    """
    walls = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
    if len(walls) == 0:
        return 0
    grow = reach + step / np.sqrt(2)
    lo = (walls[:, :2] - walls[:, 2:]).min(axis=0) - grow
    hi = (walls[:, :2] + walls[:, 2:]).max(axis=0) + grow
    shape = np.floor((hi - lo) / step).astype(int) + 1
    count = np.zeros(shape, dtype=np.int32)
    for cx, cy, hx, hy in walls:
        i0, j0 = np.maximum(np.ceil((np.array([cx - hx, cy - hy]) - grow - lo) / step).astype(int), 0)
        i1, j1 = np.minimum(np.floor((np.array([cx + hx, cy + hy]) + grow - lo) / step).astype(int), shape - 1)
        xs = lo[0] + step * np.arange(i0, i1 + 1)
        ys = lo[1] + step * np.arange(j0, j1 + 1)
        px = np.maximum(np.abs(xs - cx) - hx, 0.0)
        py = np.maximum(np.abs(ys - cy) - hy, 0.0)
        count[i0:i1 + 1, j0:j1 + 1] += np.hypot(px[:, None], py[None, :]) <= grow
    return int(count.max())


MIN_ACTIVE = 4  # fewest nearest walls ``mjx_backend.build`` picks by itself (one program for most arenas)


def needed(walls, reach: float = REACH) -> int:
    """Most walls within ``reach`` of one point: :func:`crowding`, tightened by
    :func:`dense_count` where that bound exceeds :data:`MIN_ACTIVE`."""
    bound = crowding(walls, reach)
    if bound <= MIN_ACTIVE:
        return bound
    return min(bound, dense_count(walls, reach, 0.05))


def active_for(arenas, slots: int) -> int:
    """Nearest walls to step for every arena of ``arenas``: at least :data:`MIN_ACTIVE` (capped by
    ``slots``), and as many as the most crowded point of any of them can touch at once (counted
    on the bounding boxes of walls and turned boxes)."""
    return max([min(MIN_ACTIVE, slots)] + [needed(bounds(a)) for a in arenas])


def pillars_for(arenas, slots: int) -> int:
    """Nearest pillars to step (0 when no arena has one), as :func:`active_for` for the pillars."""
    if slots == 0:
        return 0
    return max([min(MIN_ACTIVE, slots)] + [needed(pillar_bounds(a)) for a in arenas])


def check_capacity(walls, active: int, name: str = "arena") -> None:
    """Raise a BugjaxError if more than ``active`` walls can be in reach of the robot at once."""
    if crowding(walls) <= active:
        return
    count = dense_count(walls, REACH, 0.05)
    if count > active:
        raise BugjaxError(
            f"{name} has {count} walls within {REACH:.3f} m of one point but the physics model "
            f"steps {active} nearest walls; raise active_walls to at least {count}"
        )
