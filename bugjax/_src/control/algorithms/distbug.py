"""DistBug (Kamon and Rivlin 1997, extended; paper section 2.1): leave on guaranteed progress.

While following, d_min is the smallest measured distance to the target so far on this obstacle
(reset at each hit point) and F the free range toward the target from the range sensor
(``obs.free_range``: the front ray nearest the target bearing; 0 when the bearing is outside
the front wedge, where the rays see nothing). It leaves when d(x, T) - F <= d_min - Step (the
free space lets it get Step closer than it ever was on this obstacle) or when the target is
visible (F >= d(x, T)); Step is ``distbug_step``. The leave turns in place toward the target,
ignoring walls (F says that way is free), as Bug2. The extended DistBug's local direction comes
from the obstacle's slope at the hit point: a least-squares line through the front wedge's
in-range readings (range against lateral offset); it turns toward the side where the wall
recedes, the smaller turn (tie or too few rays: the run's direction). Kamon and Rivlin's DistBug
keeps no hit-point list (paper section 2.1): no reversal memory here.
"""

import jax.numpy as jnp
import numpy as np

from bugjax._src import robot
from bugjax._src.control import state as S
from bugjax._src.control.obs import LOST, free_range
from bugjax._src.control.spec import AlgorithmSpec, never

NAME = "distbug"
_FRONT_ANGLES = np.asarray(robot.RAY_ANGLES[robot.FRONT], np.float32)


def leave(p, st, obs, ctx):
    d_min = st.extra[NAME]["d_min"]
    f = free_range(p, obs.ranges, obs.bearing)
    return (obs.distance - f <= d_min - p.distbug_step) | (f >= obs.distance)


def wall_slope(p, ranges):
    """(slope dr/dx of the wall seen by the front wedge, enough rays): x lateral offset (left +)."""
    front = ranges[robot.FRONT]
    valid = front < LOST
    n = jnp.sum(valid)
    r = front + p.ray_offset
    x = r * jnp.sin(jnp.asarray(_FRONT_ANGLES))
    m = jnp.maximum(n, 1)
    mx = jnp.sum(jnp.where(valid, x, 0.0)) / m
    mr = jnp.sum(jnp.where(valid, r, 0.0)) / m
    sxx = jnp.sum(jnp.where(valid, (x - mx) ** 2, 0.0))
    sxr = jnp.sum(jnp.where(valid, (x - mx) * (r - mr), 0.0))
    return sxr / jnp.where(sxx > 1e-9, sxx, 1.0), (n >= 2) & (sxx > 1e-9)


def hit_side(p, st, obs, known):
    """Wall farther to the left (slope > 0): turn left, the wall on the right (+1); and mirrored."""
    slope, ok = wall_slope(p, obs.ranges)
    return jnp.where(ok & (slope != 0), jnp.sign(slope), st.side).astype(jnp.int32)


def track(p, st, obs, f):
    d_min = st.extra[NAME]["d_min"]
    hit = (st.event == S.EV_HIT) | (st.event == S.EV_HIT_KNOWN)
    following = (st.mode == S.WALL_FOLLOWING) | (st.mode == S.ROTATE_180)
    return {"d_min": jnp.where(hit, obs.distance, jnp.where(following, jnp.minimum(d_min, obs.distance), d_min))}


SPEC = AlgorithmSpec(
    name=NAME, label="DistBug", color="#e377c2", leave=leave, hit_side=hit_side, watch_turn=never,
    events=("d(x,T) - F <= d_min - Step, or target visible",),
    leave_event="d(x,T) - F <= d_min - Step, or target visible",
    extra={"d_min": ((), "float32")}, init_extra=lambda start, target: {"d_min": jnp.float32(jnp.inf)},
    track=track, description="leave when the free range guarantees Step of progress",
)
