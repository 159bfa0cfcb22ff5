"""Vectorised ray cast of horizontal rays against axis-aligned wall boxes, in JAX.

Hand-written because it is the sweep's hot loop (DESIGN.md section 8) and the general path is
much heavier: MJX's rangefinder sensor runs ``mjx.ray`` over every geom of a model holding all of
the arena's wall slots, so each read needs that model's kinematics (a 3x3 frame per geom) and a
6-face 3-D box test per ray and geom. Arena walls are axis-aligned boxes spanning the sensor
height and the rays are horizontal, so the same answer is a 2-D slab test on the slot arrays:
rays x walls x 2 axes of multiply-adds, no model, no kinematics. ``bugjax._src.physics.mjx`` keeps
MJX's sensor selectable (``rays="mjx"``), and the tests check both against MuJoCo C's
rangefinder to 1e-4 m; ``bugjax bench physics`` measures both.

Boxes may be turned about z (``yaw``: the arena's free-standing obstacles at any yaw): the ray is
then turned into each box's frame before the same slab test. Round pillars (cylinders standing on
the floor) are a 2-D ray-circle test, :func:`cast_circles`. :func:`box_spans` and
:func:`circle_spans` give the whole stretch of each ray inside each shape (entry and exit), which
the casts reduce to the nearest face and ``bugjax._src.physics.crossings`` merges into walls.

Semantics follow MuJoCo's box ray test: the distance is to the first face crossed at t >= 0, so a
ray starting inside a box reads the distance to the face it leaves through (footbot.xml starts the
rays 2 cm inside the body so that a robot pressed into a wall never puts an origin inside it). Boxes whose z-extent misses the ray height (parked slots) are never hit.
"""

from __future__ import annotations

import jax.numpy as jnp

_BIG = 1e30  # stands in for 1/0 so that slabs of axis-parallel rays stay finite (no NaN)


def _slab(p, inv, half):
    """Entry and exit parameter of the slab ``|p + t v| <= half`` given ``inv = 1 / v``."""
    t1 = (-half - p) * inv
    t2 = (half - p) * inv
    return jnp.minimum(t1, t2), jnp.maximum(t1, t2)


def box_spans(origin, direction, pos, size, yaw=None):
    """Where each ray is inside each box: ``(t_near, t_far, hit)``, each (R, S).

    ``t_near`` and ``t_far`` are the ray parameters (metres along the unit direction) at which the
    ray's line enters and leaves the box's footprint; ``hit`` marks the boxes at the ray's height
    that the line crosses (``t_near <= t_far``) at some t >= 0 (parked slots never). Where ``hit``
    is False the two are finite but meaningless. Arguments as :func:`cast`, which is the nearest face of these spans.
    """
    d = direction[:, None, :2]
    p = origin[:, None, :2] - pos[None, :, :2]  # (R, S, 2) ray origin in box coordinates
    if yaw is not None:  # into each box's own frame: turn by -yaw
        c, s = jnp.cos(yaw)[None, :], jnp.sin(yaw)[None, :]
        d = jnp.stack([c * d[..., 0] + s * d[..., 1], c * d[..., 1] - s * d[..., 0]], axis=-1)
        p = jnp.stack([c * p[..., 0] + s * p[..., 1], c * p[..., 1] - s * p[..., 0]], axis=-1)
    inv = jnp.where(jnp.abs(d) > 1e-12, 1.0 / jnp.where(d == 0, 1.0, d), jnp.where(d >= 0, _BIG, -_BIG))
    lo, hi = _slab(p, inv, size[None, :, :2])
    t_near = jnp.max(lo, axis=-1)
    t_far = jnp.min(hi, axis=-1)
    level = jnp.abs(origin[:, None, 2] - pos[None, :, 2]) <= size[None, :, 2]
    return t_near, t_far, level & (t_near <= t_far) & (t_far >= 0)


def cast(origin, direction, pos, size, yaw=None):
    """Distance along each ray to the nearest box, ``inf`` where none is hit.

    origin, direction: (R, 3) world ray origins and unit directions (direction z is ignored: rays
    are horizontal). pos, size: (S, 3) box centres and half sizes. yaw: (S,) box turns about z
    (rad), or None for axis-aligned boxes (the walls' fast path). Returns (R,).
    """
    t_near, t_far, hit = box_spans(origin, direction, pos, size, yaw)
    t = jnp.where(t_near >= 0, t_near, t_far)
    return jnp.min(jnp.where(hit, t, jnp.inf), axis=-1)


def circle_spans(origin, direction, pos, size):
    """Where each ray is inside each upright cylinder: ``(t_near, t_far, hit)``, each (R, P), as
    :func:`box_spans` (arguments as :func:`cast_circles`)."""
    d = direction[:, None, :2]
    p = origin[:, None, :2] - pos[None, :, :2]  # (R, P, 2)
    b = jnp.sum(p * d, axis=-1)
    c = jnp.sum(p * p, axis=-1) - size[None, :, 0] ** 2
    disc = b * b - c
    root = jnp.sqrt(jnp.maximum(disc, 0.0))
    t_near, t_far = -b - root, -b + root
    level = jnp.abs(origin[:, None, 2] - pos[None, :, 2]) <= size[None, :, 1]
    return t_near, t_far, level & (disc >= 0) & (t_far >= 0)


def cast_circles(origin, direction, pos, size):
    """Distance along each ray to the nearest upright cylinder, ``inf`` where none is hit.

    pos: (P, 3) cylinder centres; size: (P, 3) with the radius in column 0 and the half height in
    column 1 (MuJoCo's cylinder size), the rest unused. As MuJoCo's ray test, a ray starting
    inside a cylinder reads the distance to where it leaves it. Returns (R,).
    """
    t_near, t_far, hit = circle_spans(origin, direction, pos, size)
    t = jnp.where(t_near >= 0, t_near, t_far)
    return jnp.min(jnp.where(hit, t, jnp.inf), axis=-1, initial=jnp.inf)


def rays_world(x, y, yaw, ray_pos, ray_dir):
    """World origins and directions (R, 3) of robot-frame rays for the planar pose (x, y, yaw)."""
    c, s = jnp.cos(yaw), jnp.sin(yaw)
    ox = x + c * ray_pos[:, 0] - s * ray_pos[:, 1]
    oy = y + s * ray_pos[:, 0] + c * ray_pos[:, 1]
    dx = c * ray_dir[:, 0] - s * ray_dir[:, 1]
    dy = s * ray_dir[:, 0] + c * ray_dir[:, 1]
    origin = jnp.stack([ox, oy, jnp.broadcast_to(ray_pos[:, 2], ox.shape)], axis=-1)
    return origin, jnp.stack([dx, dy, jnp.zeros_like(dx)], axis=-1)
