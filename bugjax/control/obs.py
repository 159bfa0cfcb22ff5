"""What the controller perceives in one tick, and the range features it derives from it.

The controller never sees the arena or the true pose: only the 22 ranges, the (noisy) position
estimate, the exact heading, the (noisy) distance to the target and the bearing to the target
computed from the estimate (DESIGN.md sections 4 and 5).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from bugjax import robot
from bugjax.control.params import ControlParams

# Readings at or above this count as "nothing within range" (no-hit reads exactly RANGE_MAX).
LOST = robot.RANGE_MAX - 1e-3


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Obs:
    """One tick's perception.

    ranges   (22,) float  rangefinder readings from the body perimeter, ``robot.RAY_ANGLES`` order
    xy       (2,)  float  estimated position (odometry)
    yaw      ()    float  heading, counter-clockwise from +x (exact, as the study)
    distance ()    float  measured distance to the target (noisy estimate)
    bearing  ()    float  direction of the target from the estimate, robot frame, CCW positive
    """

    ranges: jax.Array
    xy: jax.Array
    yaw: jax.Array
    distance: jax.Array
    bearing: jax.Array


def wrap(angle):
    """Angle wrapped to [-pi, pi)."""
    return (angle + jnp.pi) % (2 * jnp.pi) - jnp.pi


def make_obs(ranges, est_xy, yaw, target_xy, distance) -> Obs:
    """Obs from raw readings; the bearing is computed from the position estimate."""
    delta = jnp.asarray(target_xy) - est_xy
    bearing = wrap(jnp.arctan2(delta[1], delta[0]) - yaw)
    return Obs(
        ranges=jnp.asarray(ranges, jnp.float32),
        xy=jnp.asarray(est_xy, jnp.float32),
        yaw=jnp.asarray(yaw, jnp.float32),
        distance=jnp.asarray(distance, jnp.float32),
        bearing=jnp.asarray(bearing, jnp.float32),
    )


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Features:
    """Range features for wall following on side ``s`` (+1 wall on the right, -1 on the left).

    r_s, r_f     side ray and wall-side front ray, measured from the robot's centre
    f_lost       the wall-side front ray sees nothing within range (outer corner)
    h            distance to the wall from the triangle of r_s, r_f (paper Eq. C.5)
    aligned      ``|r_s - r_f cos(beta)| < align_tol`` with r_f in range
    front_min    nearest front-wedge reading, from the centre (hit and inner-corner tests)
    """

    r_s: jax.Array
    r_f: jax.Array
    f_lost: jax.Array
    h: jax.Array
    aligned: jax.Array
    front_min: jax.Array


def features(params: ControlParams, ranges, side) -> Features:
    """Range features for wall-following side ``side`` (int32, +1 right / -1 left)."""
    right = side > 0
    raw_s = jnp.where(right, ranges[robot.RIGHT], ranges[robot.LEFT])
    raw_f = jnp.where(right, ranges[robot.FRONT_RIGHT], ranges[robot.FRONT_LEFT])
    r_s = raw_s + params.ray_offset
    r_f = raw_f + params.ray_offset
    f_lost = raw_f >= LOST
    cos_b = jnp.cos(params.beta)
    # Eq. C.5; a, b >= ray_offset > 0 and beta < pi keep the root strictly positive.
    denom = jnp.sqrt(jnp.maximum(r_s**2 + r_f**2 - 2 * r_s * r_f * cos_b, 1e-12))
    h = r_s * r_f * jnp.sin(params.beta) / denom
    aligned = (~f_lost) & (jnp.abs(r_s - r_f * cos_b) < params.align_tol)
    front_min = jnp.min(ranges[robot.FRONT]) + params.ray_offset
    return Features(r_s=r_s, r_f=r_f, f_lost=f_lost, h=h, aligned=aligned, front_min=front_min)
