"""Wall following, paper Appendix C (Algorithms C.1 and C.2, Eq. C.5), branch-free.

Three sub-modes on side ``s`` (+1 wall on the right, -1 on the left; omega CCW positive, so
"toward the wall" is ``-s`` and "away from the wall" is ``+s``):

- ``WF_ALIGN`` (rotate_to_align_wall): turn in place away from the wall until the side ray and the
  wall-side front ray form the wall triangle, ``r_s ~ r_f cos(beta)``.
- ``WF_FOLLOW`` (wall_following_and_aligning): drive at ``c_v`` and steer with the small rate
  ``omega_follow``: outside the band ``|d_ref - h| > t_d`` toward the band, inside it toward
  alignment. The paper's printed C.2 has both sign comments inverted relative to its geometry;
  the study code (and this module) steers away from the wall when too close or heading into it.
- ``WF_CORNER`` (rotate_around_corner): the front ray lost the wall (outer corner): drive straight
  to where the wall ended (estimated from the last front reading, as the study code does), then
  arc toward the wall with radius ``corner_radius`` until aligned again.

A wall ahead (nearest front reading below ``d_ref + corner_margin``, an inner corner) always
returns to ``WF_ALIGN``; ``WF_ALIGN`` leaves only when nothing is that close ahead, so the robot
never creeps forward into a wall while turning.
"""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp

from bugjax import robot
from bugjax.control import state as S
from bugjax.control.obs import Features
from bugjax.control.params import ControlParams


def straight_ticks(params: ControlParams, last_rf):
    """Ticks of straight driving to reach the end of a wall last seen at front range ``last_rf``."""
    ahead = params.corner_forward * last_rf * jnp.cos(robot.FRONT_HALF_ANGLE)
    step = params.c_v * robot.CONTROL_DT
    return jnp.round(ahead / step).astype(jnp.int32)


def transition(params: ControlParams, st: S.ControlState, f: Features) -> S.ControlState:
    """Sub-mode change of Algorithm C.1 for this tick's features (``event`` set when it changes)."""
    ahead_blocked = f.front_min < params.d_ref + params.corner_margin
    mode = st.wf_mode
    to_follow = f.aligned & ~ahead_blocked
    # Algorithm C.1: later tests override earlier ones within a sub-mode.
    new = jnp.select(
        [
            (mode == S.WF_ALIGN) & ~ahead_blocked & f.f_lost,
            (mode == S.WF_ALIGN) & to_follow,
            (mode == S.WF_FOLLOW) & f.f_lost & ~ahead_blocked,
            (mode == S.WF_FOLLOW) & ahead_blocked,
            (mode == S.WF_CORNER) & ahead_blocked,
            (mode == S.WF_CORNER) & to_follow,
        ],
        [S.WF_CORNER, S.WF_FOLLOW, S.WF_CORNER, S.WF_ALIGN, S.WF_ALIGN, S.WF_FOLLOW],
        mode,
    ).astype(jnp.int32)
    event = jnp.select(
        [new == mode, new == S.WF_FOLLOW, new == S.WF_CORNER],
        [st.event, S.EV_ALIGNED, S.EV_OUTER_CORNER],
        S.EV_INNER_CORNER,
    ).astype(jnp.int32)
    entered_corner = (new == S.WF_CORNER) & (mode != S.WF_CORNER)
    fwd = jnp.where(entered_corner, straight_ticks(params, st.last_rf), st.fwd_ticks)
    return dataclasses.replace(st, wf_mode=new, event=event, fwd_ticks=fwd)


def command(params: ControlParams, st: S.ControlState, f: Features, timer):
    """(v, omega) of the current sub-mode; ``timer`` = ticks since the sub-mode began."""
    s = st.side.astype(jnp.float32)
    # WF_ALIGN: turn in place away from the wall.
    align = (0.0, s * params.c_omega)
    # WF_FOLLOW: bang-bang steering with the small rate (C.2, signs as the study code).
    too_far = f.h > params.d_ref + params.t_d
    too_close = f.h < params.d_ref - params.t_d
    into_wall = f.r_s > f.r_f * jnp.cos(params.beta)
    toward = jnp.where(too_far, True, jnp.where(too_close, False, ~into_wall))
    follow = (params.c_v, jnp.where(toward, -s, s) * params.omega_follow)
    # WF_CORNER: straight to the wall's end, then the wide arc toward the wall.
    arcing = timer >= st.fwd_ticks
    corner = (params.c_v, jnp.where(arcing, -s * params.c_v / params.corner_radius, 0.0))
    idx = st.wf_mode
    v = jnp.select([idx == S.WF_ALIGN, idx == S.WF_FOLLOW], [align[0], follow[0]], corner[0])
    w = jnp.select([idx == S.WF_ALIGN, idx == S.WF_FOLLOW], [align[1], follow[1]], corner[1])
    return v, w
