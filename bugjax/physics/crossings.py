"""How many wall boxes the straight segment from the robot to the target crosses (NLOS ranging).

A UWB-like distance measurement (``bugjax.noise.nlos_error``) is biased by every wall between the
robot and the target. The count uses the sensor's own ray cast (``bugjax.physics.rays.cast``), one
ray from the robot's true position toward the target cast against each wall box alone: a box
counts when the ray enters it before the target. Wall boxes are the arena's rows (both backends
hold them as ``(S, 3)`` centre and half-size slots, ``bugjax.physics.walls.pack``; parked slots
lie below the floor, out of the ray's height, and never count), so a wall made of two touching boxes counts twice, as two walls.
The target lies in free space, never inside a box.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from bugjax.physics import rays


def walls_crossed(xy, target_xy, pos, size, height, yaw=None, pillar_pos=None, pillar_size=None):
    """Number of boxes (int32) that the segment from ``xy`` (2,) to ``target_xy`` (2,) at height
    ``height`` crosses; ``pos``, ``size`` (S, 3) box centres and half sizes, ``yaw`` (S,) their
    turns (None: axis-aligned); ``pillar_pos``/``pillar_size`` (P, 3) cylinder slots (pillars count
    too). Zero at the target."""
    xy = jnp.asarray(xy, jnp.float32)
    delta = jnp.asarray(target_xy, jnp.float32) - xy
    length = jnp.sqrt(delta @ delta)
    unit = delta / jnp.maximum(length, 1e-9)
    origin = jnp.concatenate([xy, jnp.asarray(height, jnp.float32)[None]])[None]
    direction = jnp.concatenate([unit, jnp.zeros(1, jnp.float32)])[None]
    pos, size = jnp.asarray(pos, jnp.float32), jnp.asarray(size, jnp.float32)
    if yaw is None:
        entry = jax.vmap(lambda p, s: rays.cast(origin, direction, p[None], s[None])[0])(pos, size)
    else:
        entry = jax.vmap(lambda p, s, y: rays.cast(origin, direction, p[None], s[None], y[None])[0])(
            pos, size, jnp.asarray(yaw, jnp.float32))
    count = jnp.sum(entry < length)
    if pillar_pos is not None:
        one = lambda p, s: rays.cast_circles(origin, direction, p[None], s[None])[0]  # noqa: E731
        count += jnp.sum(jax.vmap(one)(jnp.asarray(pillar_pos, jnp.float32), jnp.asarray(pillar_size, jnp.float32)) < length)
    return count.astype(jnp.int32)

