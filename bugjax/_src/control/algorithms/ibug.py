"""I-Bug (Taylor and LaValle, ICRA 2009, the paper's [29]; section 2.4): an intensity-based bug.

The target is a beacon whose intensity falls off monotonically with the true distance
(``Obs.intensity``, ``bugjax._src.noise.measured_intensity``: ``1 / (1 + d^2)`` of the true distance
with the distance model's noise). It heads for the beacon; at a hit it stores the intensity
there, i_H, and follows the boundary in the predefined direction (``wall_side``). It leaves at a
local maximum of the intensity along the boundary, read as the paper describes it: the intensity
falls after having risen (the last change before this tick's fall was a rise; equal readings,
turning in place, change nothing), and only when the intensity now is above i_H.

The intensity is a sensed quantity of its own, not the measured distance run through the same
law: the beacon is read at the true position, so odometry drift leaves it alone (the measured
distance is computed from the estimate). The direction to the beacon (the source's "tower
orientation" sensor) is the bearing from the estimate, as every algorithm here has it. After a
leave it turns to the target with Com1's corner manoeuvre (the study's ``i_bug`` controller is
our Com1) and resumes boundary following on a wall seen while turning, keeping i_H.
"""

from __future__ import annotations

import jax.numpy as jnp

from bugjax._src.control import state as S
from bugjax._src.control.spec import AlgorithmSpec

NAME = "ibug"
LEAVE_EVENT = "intensity maximum above the hit point's"


def local_maximum(st, obs):
    """The intensity falls now after having risen."""
    x = st.extra[NAME]
    return x["rising"] & (obs.intensity < x["prev"])


def leave(p, st, obs, ctx):
    return local_maximum(st, obs) & (obs.intensity > st.extra[NAME]["i_hit"])


def leave_arc(p):
    return p.leave_straight_com1, p.leave_radius_com1


def init_extra(start, target):
    return {"i_hit": jnp.float32(0.0), "prev": jnp.float32(0.0), "rising": jnp.asarray(False)}


def track(p, st, obs, f):
    """i_H at a hit (the rise is forgotten there: a maximum counts only after a rise along this
    boundary); the last reading and whether the last change was a rise."""
    x = st.extra[NAME]
    hit = (st.event == S.EV_HIT) | (st.event == S.EV_HIT_KNOWN)
    rising = jnp.where(obs.intensity > x["prev"], True, jnp.where(obs.intensity < x["prev"], False, x["rising"]))
    return {
        "i_hit": jnp.where(hit, obs.intensity, x["i_hit"]).astype(jnp.float32),
        "prev": obs.intensity.astype(jnp.float32),
        "rising": rising & ~hit,
    }


SPEC = AlgorithmSpec(
    name=NAME, label="I-Bug", color="#b8860b", leave=leave, leave_arc=leave_arc,
    extra={"i_hit": ((), "float32"), "prev": ((), "float32"), "rising": ((), "bool")},
    init_extra=init_extra, track=track, events=(LEAVE_EVENT,), leave_event=LEAVE_EVENT,
    description="leave at a local maximum of the beacon intensity above the hit point's",
)
