"""Bug2 (Lumelsky and Stepanov): leave on the M-line, closer than the hit point.

The study's slope window is ``mline_slope_bug2``; its hit test is ``< d_ref`` (``hit_margin_bug2``
0). After a leave it turns in place and ignores walls until facing the target (``mline_rotate``).
"""

import jax.numpy as jnp

from bugjax._src.control import rules
from bugjax._src.control import state as S
from bugjax._src.control.spec import AlgorithmSpec


def leave(p, st, obs, ctx):
    return rules.mline_leave(p, st, obs, ctx, p.mline_slope_bug2)


def hit(p, f):
    return jnp.where(p.hit_model == 1, f.front_min, f.wall_dist) < p.d_ref + p.hit_margin_bug2


SPEC = AlgorithmSpec(name="bug2", label="Bug2", color="#2ca02c", leave=leave, hit=hit,
                     watch_turn=rules.mline_watch, leave_event=S.EV_LEAVE_MLINE,
                     description="leave on the M-line, closer than the hit point")
