"""Bug1 (Lumelsky and Stepanov 1987, paper section 2.1): explore the whole obstacle, leave at Q.

At a hit point H it follows the entire boundary, keeping the point Q where the measured distance
to the target was smallest and the arc length from H to it. Back at H (inside the ``match_box``
box around it, after leaving the ``leave_min_dist`` box) it knows the loop's length and goes to Q
the shorter way: on along the boundary, or back (the reversal turn of ``ROTATE_180``) when the
arc length still to go is longer than the one back. It leaves at Q (its arc length reached, or
within ``bug1_q_tol`` of it): turns in place toward the target and drives off. When the line to
the target is blocked at Q (the next hit comes before it moved ``leave_min_dist`` from Q: a wall
ahead toward T) the target is unreachable (Lumelsky and Stepanov's test) and it stops (mode
``STOPPED``): the episode ends there, recorded as not a success.

Positions and arc lengths are the odometry estimate's and Q is chosen by the measured distance,
so drift and distance noise act as they do on the study's algorithms. Returning to H is a
position test, not a hit-point recognition: the recognition errors (``p_fp``, ``p_fn``) of the
memory algorithms do not apply.
"""

import jax.numpy as jnp

from bugjax._src.control import hitpoints
from bugjax._src.control import state as S
from bugjax._src.control.spec import AlgorithmSpec, never

IDLE, EXPLORE, GOTO_Q, LEFT_Q = 0, 1, 2, 3
NAME = "bug1"


def _init(start, target):
    f32 = jnp.float32
    return {"phase": jnp.int32(IDLE), "prev": jnp.asarray(start, f32), "arc": f32(0.0),
            "q": jnp.asarray(start, f32), "d_q": f32(jnp.inf), "arc_q": f32(0.0), "away": jnp.asarray(False),
            "goal": f32(0.0), "loop": f32(0.0)}


def _arc(e, obs):
    """Arc length so far including this tick's (estimated) displacement."""
    return e["arc"] + jnp.sqrt(jnp.sum((obs.xy - e["prev"]) ** 2))


def _closure(p, st, obs):
    """(loop closed now, arc length on to Q, arc length back to Q) while exploring."""
    e = st.extra[NAME]
    arc = _arc(e, obs)
    rest = jnp.sqrt(jnp.sum((obs.xy - st.hit_xy) ** 2))  # the last stretch back to H
    closed = (e["phase"] == EXPLORE) & e["away"] & hitpoints.in_box(obs.xy, st.hit_xy, p.match_box)
    return closed, rest + e["arc_q"], arc - e["arc_q"]


def turn_back(p, st, obs, ctx):
    closed, on, back = _closure(p, st, obs)
    return closed & (back < on)


def leave(p, st, obs, ctx):
    e = st.extra[NAME]
    near_q = jnp.sqrt(jnp.sum((obs.xy - e["q"]) ** 2)) < p.bug1_q_tol
    return (e["phase"] == GOTO_Q) & ((_arc(e, obs) >= e["goal"]) | near_q)


def stop(p, st, obs, f):
    """Hit again right after leaving Q (``q`` holds the leave point then): the way is blocked."""
    hit = (st.event == S.EV_HIT) | (st.event == S.EV_HIT_KNOWN)
    e = st.extra[NAME]
    return (e["phase"] == LEFT_Q) & hit & hitpoints.in_box(obs.xy, e["q"], p.leave_min_dist)


def track(p, st, obs, f):
    e = st.extra[NAME]
    phase = e["phase"]
    arc = _arc(e, obs)
    hit = (st.event == S.EV_HIT) | (st.event == S.EV_HIT_KNOWN)
    closed, on, back = _closure(p, st, obs)
    exploring = phase == EXPLORE
    better = exploring & (obs.distance < e["d_q"])
    left = (phase == GOTO_Q) & (st.mode == S.ROTATE_TO_TARGET)
    phase = jnp.select([hit, closed, left], [EXPLORE, GOTO_Q, LEFT_Q], phase)
    loop = jnp.where(closed, arc + (on - e["arc_q"]), e["loop"])
    return {
        "phase": phase.astype(jnp.int32),
        "prev": obs.xy,
        "arc": jnp.where(hit | closed, 0.0, arc).astype(jnp.float32),
        "q": jnp.where(hit | better | left, obs.xy, e["q"]),  # after the leave: where it left
        "d_q": jnp.where(hit | better, obs.distance, e["d_q"]).astype(jnp.float32),
        "arc_q": jnp.where(hit, 0.0, jnp.where(better, arc, e["arc_q"])).astype(jnp.float32),
        "away": ~hit & (e["away"] | ~hitpoints.in_box(obs.xy, st.hit_xy, p.leave_min_dist)),
        "goal": jnp.where(closed, jnp.minimum(on, back), e["goal"]).astype(jnp.float32),
        "loop": loop.astype(jnp.float32),
    }


_F32, _I32, _B = "float32", "int32", "bool"
SPEC = AlgorithmSpec(
    name=NAME, label="Bug1", color="#8c564b", leave=leave, watch_turn=never, turn_back=turn_back,
    stop=stop, events=("Q reached after a full loop", "back at H: to Q the shorter way (reversing)",
                       "way to target blocked at Q: unreachable, stopped"),
    leave_event="Q reached after a full loop", turn_back_event="back at H: to Q the shorter way (reversing)",
    stop_event="way to target blocked at Q: unreachable, stopped",
    extra={"phase": ((), _I32), "prev": ((2,), _F32), "arc": ((), _F32), "q": ((2,), _F32), "d_q": ((), _F32),
           "arc_q": ((), _F32), "away": ((), _B), "goal": ((), _F32), "loop": ((), _F32)},
    init_extra=_init, track=track, description="circumnavigate, leave at the closest point Q",
)
