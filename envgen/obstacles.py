"""Free-standing obstacles: furniture boxes at any yaw and round pillars, placed inside the rooms.

Shapes (world metres): a box is a row ``(cx, cy, hx, hy, yaw)``, its centre, half sizes in its own
frame and its turn about z (rad, counter-clockwise); a pillar is a row ``(cx, cy, r)``, an upright
cylinder from the floor to the wall height. ``Arena.obstacles`` and ``Arena.pillars`` hold them.

The grid marks a cell blocked when a shape comes within half a cell diagonal of its centre (the
cell's circumscribed disc touches the shape), so the disc-robot path search on the grid never runs
through an obstacle. ``furnish`` draws the obstacles of one arena from the generator's stream:
positions uniform over the room cells (free cells outside the corridors and the clear squares),
sizes and yaws uniform, each kept only if it lies ``obstacle_gap`` clear of every wall cell and
every obstacle kept before it.
"""

from __future__ import annotations

import math

import numpy as np

from envgen.spec import ArenaSpec

NO_BOXES = np.zeros((0, 5))
NO_PILLARS = np.zeros((0, 3))
_TRIES = 50  # position draws per obstacle before it is left out


def box_distance(boxes: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(P, N) Euclidean distance from points (P, 2) to turned boxes (N, 5); 0 inside."""
    boxes = np.asarray(boxes, np.float64).reshape(-1, 5)
    d = np.asarray(points, np.float64).reshape(-1, 2)[:, None, :] - boxes[None, :, :2]
    c, s = np.cos(boxes[:, 4]), np.sin(boxes[:, 4])
    local = np.stack([c * d[..., 0] + s * d[..., 1], c * d[..., 1] - s * d[..., 0]], axis=-1)
    gap = np.maximum(np.abs(local) - boxes[None, :, 2:4], 0.0)
    return np.hypot(gap[..., 0], gap[..., 1])


def pillar_distance(pillars: np.ndarray, points: np.ndarray) -> np.ndarray:
    """(P, N) distance from points (P, 2) to the pillars' circles (N, 3); 0 inside."""
    pillars = np.asarray(pillars, np.float64).reshape(-1, 3)
    d = np.asarray(points, np.float64).reshape(-1, 2)[:, None, :] - pillars[None, :, :2]
    return np.maximum(np.hypot(d[..., 0], d[..., 1]) - pillars[None, :, 2], 0.0)


def clearance(boxes, pillars, point) -> float:
    """Distance from a point to the nearest obstacle (inf without obstacles)."""
    dist = np.concatenate([box_distance(boxes, point).ravel(), pillar_distance(pillars, point).ravel()])
    return float(dist.min()) if dist.size else float("inf")


def aabb(boxes, pillars) -> np.ndarray:
    """(N + M, 4) axis-aligned bounding boxes ``(cx, cy, hx, hy)`` of the boxes, then the pillars."""
    boxes = np.asarray(boxes, np.float64).reshape(-1, 5)
    pillars = np.asarray(pillars, np.float64).reshape(-1, 3)
    c, s = np.abs(np.cos(boxes[:, 4])), np.abs(np.sin(boxes[:, 4]))
    hx = c * boxes[:, 2] + s * boxes[:, 3]
    hy = s * boxes[:, 2] + c * boxes[:, 3]
    return np.concatenate([np.stack([boxes[:, 0], boxes[:, 1], hx, hy], axis=1),
                           np.stack([pillars[:, 0], pillars[:, 1], pillars[:, 2], pillars[:, 2]], axis=1)])


def rasterise(boxes, pillars, shape, origin, resolution: float, grow: float = 0.0) -> np.ndarray:
    """(H, W) cells whose circumscribed disc comes within ``grow`` of a shape (True = blocked)."""
    grid = np.zeros(shape, dtype=bool)
    reach = resolution / math.sqrt(2) + grow
    shapes = [("box", b) for b in np.asarray(boxes, np.float64).reshape(-1, 5)]
    shapes += [("pillar", p) for p in np.asarray(pillars, np.float64).reshape(-1, 3)]
    for (kind, row), (cx, cy, hx, hy) in zip(shapes, aabb(boxes, pillars)):
        c0 = max(int(np.floor((cx - hx - reach - origin[0]) / resolution)), 0)
        c1 = min(int(np.ceil((cx + hx + reach - origin[0]) / resolution)), shape[1])
        r0 = max(int(np.floor((cy - hy - reach - origin[1]) / resolution)), 0)
        r1 = min(int(np.ceil((cy + hy + reach - origin[1]) / resolution)), shape[0])
        if c0 >= c1 or r0 >= r1:
            continue
        xs = origin[0] + (np.arange(c0, c1) + 0.5) * resolution
        ys = origin[1] + (np.arange(r0, r1) + 0.5) * resolution
        points = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
        dist = box_distance(row, points) if kind == "box" else pillar_distance(row, points)
        grid[r0:r1, c0:c1] |= (dist[:, 0] < reach).reshape(r1 - r0, c1 - c0)
    return grid


def furnish(spec: ArenaSpec, walls: np.ndarray, rooms: np.ndarray, origin,
            rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(boxes (N, 5), pillars (M, 3)) for one arena: ``spec.boxes`` and ``spec.pillars`` drawn in
    the ``rooms`` cells (H, W) bool, clear of the ``walls`` grid by ``spec.obstacle_gap``; an
    obstacle with no clear position in a few draws is left out."""
    res = spec.resolution
    rows, cols = np.nonzero(rooms)
    blocked = walls.copy()
    kept_boxes, kept_pillars = [], []
    if len(rows) == 0:
        return NO_BOXES.copy(), NO_PILLARS.copy()
    for kind in ["box"] * spec.boxes + ["pillar"] * spec.pillars:
        for _ in range(_TRIES):
            i = int(rng.integers(len(rows)))
            cx = float(origin[0] + (cols[i] + 0.5) * res)
            cy = float(origin[1] + (rows[i] + 0.5) * res)
            if kind == "box":
                hx, hy = rng.uniform(spec.box_min, spec.box_max, size=2) / 2
                yaw = float(rng.uniform(0.0, math.pi)) if spec.obstacle_yaw == "any" else 0.0
                shape = (np.array([[cx, cy, hx, hy, yaw]]), NO_PILLARS)
            else:
                r = float(rng.uniform(spec.pillar_min, spec.pillar_max))
                shape = (NO_BOXES, np.array([[cx, cy, r]]))
            own = rasterise(*shape, walls.shape, origin, res)
            near = rasterise(*shape, walls.shape, origin, res, grow=spec.obstacle_gap)
            if not (own & ~rooms).any() and not (near & blocked).any():
                blocked |= own
                (kept_boxes if kind == "box" else kept_pillars).append(shape[0 if kind == "box" else 1][0])
                break
    return (np.array(kept_boxes).reshape(-1, 5), np.array(kept_pillars).reshape(-1, 3))
