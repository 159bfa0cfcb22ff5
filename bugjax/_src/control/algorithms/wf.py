"""WF: follow the first wall for good (the study's baseline, ``wall_following_controller.py``).

It turns to the target, drives to the first wall and never leaves it; the hit test is the
nearest front reading (as the study, whatever ``hit_model``); ``wf_start`` 1 drives off along
the start heading instead of turning first.
"""

import jax.numpy as jnp

from bugjax._src.control.spec import AlgorithmSpec, never


def hit(p, f):
    return f.front_min < p.d_ref + p.hit_margin


def skip_first_turn(p):
    return p.wf_start == 1


SPEC = AlgorithmSpec(
    name="wf", label="WF", color="#7f7f7f", leave=never, hit=hit,
    watch_turn=lambda p: jnp.asarray(False), skip_first_turn=skip_first_turn,
    description="wall following only, never leaves",
)
