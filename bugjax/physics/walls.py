"""Arena walls as fixed-size slot arrays (numpy), and the nearest-wall capacity check.

An arena's walls are rows ``(cx, cy, hx, hy)`` (``envgen.arena.Arena.walls``). The MJX backend
stores them as box geoms ``pos = (cx, cy, h/2)``, ``size = (hx, hy, h/2)`` in ``slots`` slots; unused
slots are parked far below the floor (``PARK_Z``) where neither the collider nor a ray reaches them.

MJX steps a small physics model holding only the ``active`` walls nearest to the robot, refreshed
every control tick (see ``bugjax.physics.mjx``). That is exact as long as no point of the free space
lies within :data:`REACH` of more than ``active`` walls: :func:`crowding` bounds that number and
:func:`check_capacity` refuses arenas that exceed it, and :func:`active_for` picks the count
for a batch when none is given.
"""

from __future__ import annotations

import numpy as np

from bugjax import robot
from bugjax.errors import BugjaxError
from bugjax.physics.model import PARK_Z

# Centre-to-wall distance within which a wall can be touched during one control tick: the body
# radius, one tick at the top wheel speed, and 2 cm slack for penetration and rounding.
REACH = robot.BODY_RADIUS + robot.MAX_WHEEL_SPEED * robot.WHEEL_RADIUS * robot.CONTROL_DT + 0.02


def pack(walls, wall_height: float, slots: int, name: str = "arena") -> tuple[np.ndarray, np.ndarray]:
    """(pos, size), each (slots, 3) float64, for ``walls`` (N, 4); unused slots parked."""
    walls = np.asarray(walls, dtype=np.float64).reshape(-1, 4)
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
    ``slots``), and as many as the most crowded point of any of them can touch at once."""
    return max([min(MIN_ACTIVE, slots)] + [needed(a.walls) for a in arenas])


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
