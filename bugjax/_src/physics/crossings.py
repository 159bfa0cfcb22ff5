"""How many walls the straight segment from the robot to the target crosses (NLOS ranging).

A UWB-like distance measurement (``bugjax._src.noise.nlos_error``) is biased by every wall between the
robot and the target. A wall here is a solid stretch of the segment: the segment from the
robot's true position to the target, at the sensor height, is cut by the union of all the
arena's solid shapes (wall boxes, turned boxes, pillars), and the count is the number of disjoint
stretches of that union along it. Generated arenas build one physical wall from several boxes
that touch or overlap (collinear pieces, T and L junctions, a pillar against a wall), so counting
boxes would count such a wall once per box; the union counts it once.

Each shape gives the interval of the segment inside it, from the ray test of the sensor's own
cast (``bugjax._src.physics.rays.box_spans``, ``rays.circle_spans``), clipped to [0, length]. Ordered
by entry (ties by slot), an interval starts a new wall when it enters more than :data:`TOUCH`
beyond the furthest exit of every interval before it; touching or overlapping intervals merge.
That is the sort-and-running-maximum count (sort by entry, ``lax.cummax`` of the exits), done as
an all-pairs test instead: "no earlier interval reaches my entry" over the (N, N) pairs of the
slots. Both are branch-free and fixed-shape (the count runs inside the jitted, vmapped episode
step of both backends); the pairs cost a third to a half of the sort on the CPU (XLA's CPU sort
calls a comparator per comparison) at the 128 box slots of the study's models. Shapes are the
backends' ``(S, 3)`` centre and half-size box slots and ``(P, 3)`` cylinder slots
(``bugjax._src.physics.walls.pack``, ``pack_pillars``); parked slots lie below the floor, out of the
ray's height, and neither count nor join two walls. The target lies in free space; a shape
holding the robot's position (never, for a robot whose body keeps it off the walls) counts as
the stretch the segment leaves it through.
"""

from __future__ import annotations

import jax.numpy as jnp

from bugjax._src.physics import rays

# Intervals whose gap along the segment is at most this (m) are one wall. Boxes that touch share a
# face exactly in float64, but their float32 entry and exit parameters differ by rounding (~1e-6 m
# at the arenas' 10 m scale, more at grazing angles): with no tolerance 0.2 % of the segments of
# the fig11 arenas split a wall at such a seam. It must also sit well below the narrowest real gap
# between two walls, one 0.1 m occupancy cell (envgen's resolution); a segment passes closer than
# 1 mm to two separate shapes only near a point where they (nearly) touch, and a 1 mm air gap is
# no second wall for a radio signal. On those arenas 0.1 mm or 1 cm change the count of 0.01 % and
# 0.14 % of the segments.
TOUCH = 1e-3


def walls_crossed(xy, target_xy, pos, size, height, yaw=None, pillar_pos=None, pillar_size=None):
    """Number of walls (int32): disjoint solid stretches of the segment from ``xy`` (2,) to
    ``target_xy`` (2,) at height ``height`` through the union of the boxes ``pos``, ``size``
    (S, 3) centres and half sizes, ``yaw`` (S,) their turns (None: axis-aligned), and the
    cylinders ``pillar_pos``/``pillar_size`` (P, 3); stretches less than :data:`TOUCH` apart are
    one. Zero at the target."""
    xy = jnp.asarray(xy, jnp.float32)
    delta = jnp.asarray(target_xy, jnp.float32) - xy
    length = jnp.sqrt(delta @ delta)
    unit = delta / jnp.maximum(length, 1e-9)
    origin = jnp.concatenate([xy, jnp.asarray(height, jnp.float32)[None]])[None]
    direction = jnp.concatenate([unit, jnp.zeros(1, jnp.float32)])[None]
    pos, size = jnp.asarray(pos, jnp.float32), jnp.asarray(size, jnp.float32)
    yaw = None if yaw is None else jnp.asarray(yaw, jnp.float32)
    near, far, hit = rays.box_spans(origin, direction, pos, size, yaw)
    if pillar_pos is not None:
        spans = rays.circle_spans(origin, direction, jnp.asarray(pillar_pos, jnp.float32),
                                  jnp.asarray(pillar_size, jnp.float32))
        near, far, hit = (jnp.concatenate([a, b], axis=-1) for a, b in zip((near, far, hit), spans))
    return stretches(near[0], far[0], hit[0], length)


def stretches(near, far, hit, length, touch: float = TOUCH):
    """Disjoint stretches (int32) of the union of the intervals ``[near, far]`` (N,) where ``hit``
    on the segment [0, ``length``], intervals at most ``touch`` apart merged."""
    enter = jnp.maximum(near, 0.0)
    live = hit & (enter < length)  # missed, parked and past-the-target shapes never count
    reach = jnp.where(live, jnp.minimum(far, length) + touch, -jnp.inf)  # and never join two walls
    slot = jnp.arange(enter.shape[0])
    earlier = slot[:, None] < slot[None, :]  # [j, i]: slot j comes before slot i at equal entries
    before = jnp.where(earlier, enter[:, None] <= enter[None, :], enter[:, None] < enter[None, :])
    joined = jnp.any(before & (reach[:, None] >= enter[None, :]), axis=0)  # an earlier one reaches i
    return jnp.sum(live & ~joined).astype(jnp.int32)
