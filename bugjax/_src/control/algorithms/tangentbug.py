"""TangentBug (Kamon, Rivlin and Rimon, ICRA 1996, the paper's [20]; section 2.3, Fig. 5(b, c)).

Motion to goal (FORWARD): head for the node n of the local tangent graph that minimises the
heuristic distance d(x, n) + d(n, T). The nodes are the ends of the obstacle segments the rays
see: a ray discontinuity (adjacent front rays whose ranges differ by more than
``tangent_jump``) or a range end (a hit beside a ray that sees nothing), each moved off the
obstacle by the robot's clearance ``d_ref``, perpendicular to its ray, toward the free side.
T itself is the node when the way to it is free (no hit within ``tangent_clear`` of the line to
it, up to d(x, T)). Boundary following (WALL_FOLLOWING) starts when that heuristic distance
stops decreasing: it rises ``tangent_margin`` above its least value since the node was chosen
(a new node, the chosen point moving more than ``tangent_jump``, restarts it: with a 2 m range
an obstacle coming into view raises the sum at once, which is no local minimum), in the
direction that passes the last node chosen; also at a wall ahead closer
than ``d_ref + hit_margin`` (the nearest front reading: the study's line-fit hit also fires for
a wall passed beside, which heading for a node does by design). Along the boundary it tracks
d_followed, the least distance to T of the robot's own path and every boundary point sensed,
and leaves when d_reach, the least distance to T of a visible point the robot can reach (on a
ray, ``d_ref`` short of its hit), drops ``tangent_margin`` below it, at least ``leave_min_dist``
(box) from the hit point. After a leave it turns in place to the target and moves to goal again.

Sensing: our robot sees a 20-ray wedge of +-0.52 rad plus two side rays (``bugjax._src.robot``),
range 2 m, not TangentBug's 360-degree scan, so this is WedgeBug-like (Laubach and Burdick,
the paper's [22]): the wedge's own edges are not nodes (the obstacle goes on out of view), and
it scans by turning: with the target outside the wedge and no node known, it turns in place
toward it; the turn to the target after a leave is the same scan. A node that
leaves the wedge is held (in the estimated world frame) until reached within
``tangent_clear``; in view, the readings supersede it. Another node replaces a held one only
when shorter by ``tangent_margin``. T is placed by the measured distance and the bearing from the
estimate, so distance noise and odometry drift reach every rule.
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from bugjax._src import robot
from bugjax._src.control import state as S
from bugjax._src.control.obs import LOST
from bugjax._src.control.spec import AlgorithmSpec

NAME = "tangentbug"
LEAVE_EVENT = "a reachable point closer to the target than d_followed"
_U = np.stack([np.cos(robot.RAY_ANGLES), np.sin(robot.RAY_ANGLES)], -1).astype(np.float32)  # (22, 2)
_UF = _U[robot.FRONT]
_LEFT = np.stack([-_UF[:, 1], _UF[:, 0]], -1)  # each front ray's direction turned +90 degrees


def _target(obs):
    """T in the robot frame (2,) and its measured distance."""
    d = jnp.maximum(obs.distance, 0.0)
    return d * jnp.stack([jnp.cos(obs.bearing), jnp.sin(obs.bearing)]), d


def _rotate(yaw, v):
    c, s = jnp.cos(yaw), jnp.sin(yaw)
    return jnp.stack([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _ends(p, ranges):
    """Ranges from the centre (22,), whether each ray hit (22,), ray ends in the robot frame (22, 2)."""
    hit = ranges < LOST
    rc = jnp.minimum(ranges, robot.RANGE_MAX) + p.ray_offset
    return rc, hit, rc[:, None] * _U


def _nodes(p, rc, hit):
    """Tangent-graph nodes of the front wedge: points (38, 2), valid (38,), wall side (38,) int32.

    Pair (i, i + 1) of front rays (right to left): a left node where ray i hit and ray i + 1
    sees past it (the obstacle stays on the robot's right: side +1), a right node the mirror."""
    f, h = rc[robot.FRONT], hit[robot.FRONT]
    ends = f[:, None] * _UF
    far = lambda a, b, hb: ~hb | (b - a > p.tangent_jump)  # noqa: E731
    left = h[:-1] & far(f[:-1], f[1:], h[1:])
    right = h[1:] & far(f[1:], f[:-1], h[:-1])
    points = jnp.concatenate([ends[:-1] + p.d_ref * _LEFT[:-1], ends[1:] - p.d_ref * _LEFT[1:]])
    side = np.concatenate([np.ones(robot.N_FRONT - 1), -np.ones(robot.N_FRONT - 1)]).astype(np.int32)
    return points, jnp.concatenate([left, right]), jnp.asarray(side)


def plan(p, st, obs):
    """This tick's motion-to-goal choice: ``(aim, h, goal, held, side, new)``.

    aim      () the chosen point's direction, robot frame (rad)
    h        () its heuristic distance d(x, n) + d(n, T) (d(x, T) when heading for T)
    goal     (2,) the chosen point (node or T) in the estimated world frame
    held     () bool: a node is chosen (it is held until reached)
    side     () int32 the wall side that passes it (0 when heading for T)
    new      () bool: the chosen point moved more than ``tangent_jump`` since the last tick
    """
    x = st.extra[NAME]
    t, dist = _target(obs)
    rc, hit, ends = _ends(p, obs.ranges)
    ut = t / jnp.maximum(dist, 1e-6)
    along = ends @ ut
    perp = jnp.abs(ends[:, 0] * ut[1] - ends[:, 1] * ut[0])
    blocked = jnp.any(hit & (along > 0) & (along < dist + p.tangent_clear) & (perp < p.tangent_clear))
    in_wedge = jnp.abs(obs.bearing) <= robot.FRONT_HALF_ANGLE
    t_free = in_wedge & ~blocked

    sub_rel = _rotate(-obs.yaw, x["sub"] - obs.xy)
    # A node is held only out of the wedge's view (the readings in view supersede it).
    out_of_view = jnp.abs(jnp.arctan2(sub_rel[1], sub_rel[0])) > robot.FRONT_HALF_ANGLE
    held = x["held"] & out_of_view & (jnp.sqrt(sub_rel @ sub_rel) > p.tangent_clear)
    points, valid, sides = _nodes(p, rc, hit)
    points = jnp.concatenate([points, sub_rel[None]])
    valid = jnp.concatenate([valid, held[None]])
    sides = jnp.concatenate([sides, x["side"][None]])
    gap = t[None] - points
    sums = jnp.sqrt(jnp.sum(points**2, -1)) + jnp.sqrt(jnp.sum(gap**2, -1))
    sums = jnp.where(valid, sums, jnp.inf)
    # Hysteresis: another node replaces the held one only when shorter by ``tangent_margin`` (the
    # ray ends that place a node shift as the wedge turns; without it two nodes on either side
    # can take turns, each turning the robot in place away from the other).
    best = jnp.argmin(sums - jnp.where(jnp.arange(sums.shape[0]) == sums.shape[0] - 1, p.tangent_margin, 0.0))
    # Head for T when the way is free or no node is known (out of the wedge: turn to look, the scan).
    use_t = t_free | ~jnp.any(valid)
    point = jnp.where(use_t, t, points[best])
    aim = jnp.arctan2(point[1], point[0])
    h = jnp.where(use_t, dist, sums[best])
    goal = obs.xy + _rotate(obs.yaw, point)
    side = jnp.where(use_t, 0, sides[best]).astype(jnp.int32)
    moved = goal - x["goal"]
    return aim, h, goal, ~use_t, side, moved @ moved > p.tangent_jump**2


def _seen(p, obs):
    """Least distance to T of the robot and every boundary point it senses now."""
    t, dist = _target(obs)
    rc, hit, ends = _ends(p, obs.ranges)
    d = jnp.sqrt(jnp.sum((ends - t[None]) ** 2, -1))
    return jnp.minimum(dist, jnp.min(jnp.where(hit, d, jnp.inf)))


def d_reach(p, obs):
    """Least distance to T of a visible point the robot can reach: on each ray, up to ``d_ref``
    short of its hit (or of its range)."""
    t, _ = _target(obs)
    rc, _, _ = _ends(p, obs.ranges)
    s = jnp.clip(_U @ t, 0.0, jnp.maximum(rc - p.d_ref, 0.0))
    return jnp.min(jnp.sqrt(jnp.sum((t[None] - s[:, None] * _U) ** 2, -1)))


def d_followed(p, st, obs):
    """d_followed after this tick's readings (the tracked value is up to the previous tick)."""
    return jnp.minimum(st.extra[NAME]["dfol"], _seen(p, obs))


def leave(p, st, obs, ctx):
    return ctx.away_h & (d_reach(p, obs) < d_followed(p, st, obs) - p.tangent_margin)


def hit(p, f):
    return f.front_min < p.d_ref + p.hit_margin


def follow_boundary(p, st, obs, f):
    """The heuristic distance stopped decreasing: ``tangent_margin`` above its least value since
    the node was chosen."""
    _, h, _, _, _, new = plan(p, st, obs)
    return ~new & (h > st.extra[NAME]["best"] + p.tangent_margin)


def hit_side(p, st, obs, known):
    """Follow the boundary the way that passes the last node chosen (else the default side)."""
    s = st.extra[NAME]["side"]
    return jnp.where(s != 0, s, st.side)


def motion_to_goal(p, st, obs):
    """Steer toward the chosen point (full turn rate at the wedge's edge); turn in place while
    it is outside the wedge (the scan)."""
    aim = st.extra[NAME]["aim"]
    w = jnp.clip(aim * p.c_omega / robot.FRONT_HALF_ANGLE, -p.c_omega, p.c_omega)
    v = jnp.where(jnp.abs(aim) > robot.FRONT_HALF_ANGLE, 0.0, p.c_v)
    return v, w


def init_extra(start, target):
    return {"sub": jnp.zeros(2, jnp.float32), "held": jnp.asarray(False), "goal": jnp.asarray(target, jnp.float32),
            "best": jnp.float32(jnp.inf),
            "side": jnp.int32(0), "aim": jnp.float32(0.0), "dfol": jnp.float32(jnp.inf)}


def track(p, st, obs, f):
    """After this tick's mode change: the plan and its minimum while moving to goal, d_followed
    while following (each reset outside its mode)."""
    x = st.extra[NAME]
    aim, h, goal, held, side, new = plan(p, st, obs)
    fwd = st.mode == S.FORWARD
    wall = st.mode == S.WALL_FOLLOWING
    inf = jnp.float32(jnp.inf)
    return {
        "sub": jnp.where(fwd & held, goal, x["sub"]),
        "held": fwd & held,
        "goal": jnp.where(fwd, goal, x["goal"]),
        "best": jnp.where(fwd, jnp.where(new, h, jnp.minimum(x["best"], h)), inf),
        "side": jnp.where(fwd, jnp.where(held, side, x["side"]), 0).astype(jnp.int32),
        "aim": jnp.where(fwd, aim, 0.0).astype(jnp.float32),
        "dfol": jnp.where(wall, d_followed(p, st, obs), inf),
    }


SPEC = AlgorithmSpec(
    name=NAME, label="TangentBug", color="#0b7a75", leave=leave, hit=hit, follow_boundary=follow_boundary,
    hit_side=hit_side, motion_to_goal=motion_to_goal, watch_turn=lambda p: jnp.asarray(False),
    extra={"sub": ((2,), "float32"), "held": ((), "bool"), "goal": ((2,), "float32"), "best": ((), "float32"),
           "side": ((), "int32"), "aim": ((), "float32"), "dfol": ((), "float32")},
    init_extra=init_extra, track=track, events=(LEAVE_EVENT,), leave_event=LEAVE_EVENT,
    description="head for the tangent node minimising d(x, n) + d(n, T); leave when d_reach < d_followed",
)
