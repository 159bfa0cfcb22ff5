"""What the controller perceives in one tick, and the range features it derives from it.

The controller never sees the arena or the true pose: only the 22 ranges, the (noisy) position
estimate, the exact heading, the (noisy) distance to the target and the bearing to the target
computed from the estimate (DESIGN.md sections 4 and 5), and a beacon's intensity at the target
(I-Bug's sensor, ``bugjax._src.noise.measured_intensity``: from the true distance, not the estimate).

The hit test's wall distance is the study's (``receive_rostopics.py``): a robust straight-line fit
of range against lateral offset over the front wedge's in-range rays, the wall's angle from its
slope, and the mean range projected on that direction. The study drew random RANSAC trials;
``wall_distance`` tries every pair of rays instead (190 lines, cheap next to the physics), so
the same readings always give the same distance.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from bugjax._src import robot
from bugjax._src.control.params import ControlParams
from bugjax._src.noise import NoiseParams, beacon_intensity, make_noise

# Readings at or above this count as "nothing within range" (no-hit reads exactly RANGE_MAX).
LOST = robot.RANGE_MAX - 1e-3
FAR = 1e3  # wall distance when the wedge sees too little wall for a line (study: 1000)
MIN_FIT_RAYS = 6  # the study fits a line only to more than 5 in-range rays
_FRONT_ANGLES = robot.RAY_ANGLES[robot.FRONT]
_PAIRS = np.array([(i, j) for i in range(robot.N_FRONT) for j in range(i + 1, robot.N_FRONT)])


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Obs:
    """One tick's perception.

    ranges   (22,) float  rangefinder readings from the body perimeter, ``robot.RAY_ANGLES`` order
    xy       (2,)  float  estimated position (odometry)
    yaw      ()    float  heading, counter-clockwise from +x (exact, as the study)
    distance ()    float  measured distance to the target (noisy estimate)
    bearing  ()    float  direction of the target from the estimate, robot frame, CCW positive
    intensity ()   float  beacon intensity read at the true position, in (0, 1] (noisy)
    noise    NoiseParams  the episode's noise levels: the controller draws the hit-point
                          recognition errors itself (``p_fp``, ``p_fn``, ``fp_model``,
                          ``alias_scale``), so it reads them here, as passed, never copied
    """

    ranges: jax.Array
    xy: jax.Array
    yaw: jax.Array
    distance: jax.Array
    bearing: jax.Array
    intensity: jax.Array
    noise: NoiseParams


def wrap(angle):
    """Angle wrapped to [-pi, pi)."""
    return (angle + jnp.pi) % (2 * jnp.pi) - jnp.pi


def make_obs(ranges, est_xy, yaw, target_xy, distance, intensity=None, noise: NoiseParams | None = None) -> Obs:
    """Obs from raw readings; the bearing is computed from the position estimate. The rollout
    passes the beacon's ``intensity`` and the episode's ``noise``; without them (synthetic
    readings) the intensity is the one at ``distance`` and the noise none (``make_noise()``)."""
    delta = jnp.asarray(target_xy) - est_xy
    bearing = wrap(jnp.arctan2(delta[1], delta[0]) - yaw)
    return Obs(
        ranges=jnp.asarray(ranges, jnp.float32),
        xy=jnp.asarray(est_xy, jnp.float32),
        yaw=jnp.asarray(yaw, jnp.float32),
        distance=jnp.asarray(distance, jnp.float32),
        bearing=jnp.asarray(bearing, jnp.float32),
        intensity=jnp.asarray(beacon_intensity(jnp.asarray(distance, jnp.float32)) if intensity is None
                              else intensity, jnp.float32),
        noise=make_noise() if noise is None else noise,
    )


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Features:
    """Range features for wall following on side ``s`` (+1 wall on the right, -1 on the left).

    r_s, r_f     side ray and wall-side front ray, measured from the robot's centre
    raw_f        the wall-side front ray's reading (from the perimeter)
    f_lost       the wall-side front ray sees nothing within range (outer corner)
    h            distance to the wall from the triangle of r_s, r_f (paper Eq. C.5)
    aligned      ``|r_s - r_f cos(beta)| < align_tol`` with r_f in range
    front_min    nearest front-wedge reading, from the centre (inner-corner test, ``wf``'s hit)
    wall_dist    the study's wall distance from the front wedge (``wall_distance``), from the centre
    """

    r_s: jax.Array
    r_f: jax.Array
    raw_f: jax.Array
    f_lost: jax.Array
    h: jax.Array
    aligned: jax.Array
    front_min: jax.Array
    wall_dist: jax.Array


def _median(x, valid, n):
    """Median of the ``valid`` entries of ``x`` (``n`` of them, n >= 1), as numpy's."""
    s = jnp.sort(jnp.where(valid, x, jnp.inf))
    lo, hi = (n - 1) // 2, n // 2
    return 0.5 * (s[lo] + s[hi])


def wall_distance(front, ray_offset):
    """The study's perpendicular wall distance from the 20 front readings (perimeter, ``front``).

    With r the ranges from the centre and x = r sin(angle) their lateral offsets, fit r = a x + b
    to the in-range rays robustly: of the lines through every pair of rays, take the one with the
    most rays within the median absolute deviation of r (sklearn's RANSAC threshold; first on
    ties), refit it by least squares to those rays, and read the wall angle as atan(a). The
    distance is the mean over all in-range rays of r cos(atan(a) + angle). ``FAR`` when fewer
    than ``MIN_FIT_RAYS`` rays are in range.
    """
    valid = front < LOST
    n = jnp.sum(valid)
    r = front + ray_offset
    ang = jnp.asarray(_FRONT_ANGLES, jnp.float32)
    x = r * jnp.sin(ang)
    n1 = jnp.maximum(n, 1)
    thresh = _median(jnp.abs(r - _median(r, valid, n1)), valid, n1)
    i, j = _PAIRS[:, 0], _PAIRS[:, 1]
    dx = x[j] - x[i]
    ok = valid[i] & valid[j] & (jnp.abs(dx) > 1e-6)
    a = (r[j] - r[i]) / jnp.where(ok, dx, 1.0)
    b = r[i] - a * x[i]
    inl = valid[None, :] & (jnp.abs(r[None, :] - (a[:, None] * x[None, :] + b[:, None])) <= thresh)
    count = jnp.where(ok, jnp.sum(inl, axis=1), -1)
    best = inl[jnp.argmax(count)]
    m = jnp.maximum(jnp.sum(best), 1)
    mx = jnp.sum(jnp.where(best, x, 0.0)) / m
    my = jnp.sum(jnp.where(best, r, 0.0)) / m
    sxx = jnp.sum(jnp.where(best, (x - mx) ** 2, 0.0))
    sxy = jnp.sum(jnp.where(best, (x - mx) * (r - my), 0.0))
    slope = sxy / jnp.where(sxx > 1e-12, sxx, 1.0)
    wall = jnp.arctan(slope)
    dist = jnp.sum(jnp.where(valid, r * jnp.cos(wall + ang), 0.0)) / n1
    return jnp.where(n >= MIN_FIT_RAYS, dist, FAR)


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
    wall_dist = wall_distance(ranges[robot.FRONT], params.ray_offset)
    return Features(r_s=r_s, r_f=r_f, raw_f=raw_f, f_lost=f_lost, h=h, aligned=aligned,
                    front_min=front_min, wall_dist=wall_dist)


_FRONT_SPACING = float(_FRONT_ANGLES[1] - _FRONT_ANGLES[0])


def free_range(params: ControlParams, ranges, bearing):
    """F: the free range toward the target, from the robot's centre: the front ray nearest the
    target bearing (``RANGE_MAX`` + offset when it sees nothing), 0 when the bearing is outside the
    front wedge (the rays see nothing there). DistBug's leave rule and Bug1's blocked test."""
    ang = jnp.asarray(_FRONT_ANGLES, jnp.float32)
    nearest = jnp.argmin(jnp.abs(ang - bearing))
    inside = jnp.abs(bearing) <= robot.FRONT_HALF_ANGLE + _FRONT_SPACING / 2
    return jnp.where(inside, ranges[robot.FRONT][nearest] + params.ray_offset, 0.0)
