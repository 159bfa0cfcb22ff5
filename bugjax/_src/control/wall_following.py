"""Wall following, paper Appendix C (Algorithms C.1 and C.2, Eq. C.5), branch-free.

Three sub-modes on side ``s`` (+1 wall on the right, -1 on the left; omega CCW positive, so
"toward the wall" is ``-s`` and "away from the wall" is ``+s``):

- ``WF_ALIGN`` (rotate_to_align_wall): turn in place away from the wall until the side ray and the
  wall-side front ray form the wall triangle, ``r_s ~ r_f cos(beta)``.
- ``WF_FOLLOW`` (wall_following_and_aligning): drive at ``c_v`` and steer with the small rate
  ``omega_follow``: outside the band ``|d_ref - h| > t_d`` toward the band, inside it toward
  alignment. The paper's printed C.2 has both sign comments inverted relative to its geometry;
  the study code (and this module) steers away from the wall when too close or heading into it.
  The tests are the study's: in the band, away from the wall while
  ``r_s > r_f cos(beta) - align_bias``, else toward it; outside, toward the band, except that too
  close with the front ray reading beyond ``front_far`` steers toward the wall.
- ``WF_CORNER`` (rotate_around_corner): the front ray lost the wall (outer corner). With
  ``corner_model`` 0 (the study's): straight for ``corner_straight`` (a loss while aligning: the
  study's shorter estimate of the distance to the edge, side reading less 0.2 m times
  sin(1.5 rad - 0.52 rad - the last tick's turn)), then the arc toward the wall of radius side
  reading before the loss + ``corner_extra``; it ends aligned only within ``corner_turn_max`` of
  the heading before the loss (``corner_wrap`` 0, the study's: the plain difference of the two
  headings in [-pi, pi), so a small turn across the seam at heading west is out of it; 1 the
  wrapped one), otherwise it circles on until a wall is ahead. With
  ``corner_model`` 1 (ours): the wall's end E is the last wall-side front hit, carried in the
  robot frame by the robot's own commands (``track_corner``); turn away in place while E is
  closer than ``corner_clear`` to the side, straight until E is abeam (or at once past
  ``corner_reach``), then the arc of ``corner_radius``. The study's one tick of turning on a
  loss while aligning (decided by the rounding of ``h + 1.5 - h``) is left out.

A wall ahead (nearest front reading below ``d_ref + corner_margin``, an inner corner) always
returns to ``WF_ALIGN``; ``WF_ALIGN`` leaves only when nothing is that close ahead, so the robot
never creeps forward into a wall while turning (the study's aligned test alone may drive one
0.035 m tick before seeing the wall ahead again).
"""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp

from bugjax._src import robot
from bugjax._src.control import state as S
from bugjax._src.control.obs import LOST, Features, wrap
from bugjax._src.control.params import ControlParams

# The study's estimate of the distance to the wall's edge after a loss while aligning.
_EDGE_SIDE_CUT = 0.2  # m taken off the side reading
_EDGE_ANGLE = 1.5 - robot.FRONT_HALF_ANGLE  # rad



def track_corner(st: S.ControlState, f: Features, yaw):
    """The wall end in the robot frame: the wall-side front hit when in range, else (and while going
    around it) the previous one moved by last tick's motion (``prev_v`` dt along the mean heading,
    exact turn)."""
    turn = wrap(yaw - st.prev_yaw)
    step = st.prev_v * robot.CONTROL_DT
    moved = st.corner - step * jnp.stack([jnp.cos(turn / 2), jnp.sin(turn / 2)])
    c, s_ = jnp.cos(turn), jnp.sin(turn)
    carried = jnp.stack([c * moved[0] + s_ * moved[1], -s_ * moved[0] + c * moved[1]])
    ray = -st.side.astype(jnp.float32) * robot.FRONT_HALF_ANGLE
    seen = f.r_f * jnp.stack([jnp.cos(ray), jnp.sin(ray)])
    # Going around it (corner arc, or the arc after a leave) the end is held: the front ray now
    # grazes the next face far ahead, which is no wall end.
    holding = ((st.mode == S.WALL_FOLLOWING) & (st.wf_mode == S.WF_CORNER)) | (
        (st.mode == S.ROTATE_TO_TARGET) & st.arc
    )
    return jnp.where(f.f_lost | holding, carried, seen)


def _corner_manoeuvre(params: ControlParams, st: S.ControlState, yaw, from_align):
    """(straight distance, arc radius, heading before the loss) when the front ray loses the wall."""
    lost_side = st.prev_rs >= LOST + params.ray_offset
    turned = wrap(yaw - st.prev_yaw) * (-st.side.astype(jnp.float32))  # toward the study's sign
    edge = jnp.maximum(st.prev_rs - _EDGE_SIDE_CUT, 0.0) * jnp.sin(_EDGE_ANGLE + turned)
    straight = jnp.where(from_align & ~lost_side, jnp.minimum(params.corner_straight, edge),
                         params.corner_straight)
    side_r = jnp.where(lost_side, params.d_ref, st.prev_rs - jnp.where(from_align, _EDGE_SIDE_CUT, 0.0))
    return jnp.stack([jnp.maximum(straight, 0.0), side_r + params.corner_extra, st.prev_yaw])


def transition(params: ControlParams, st: S.ControlState, f: Features, yaw) -> S.ControlState:
    """Sub-mode change of Algorithm C.1 for this tick's features (``event`` set when it changes)."""
    ahead_blocked = f.front_min < params.d_ref + params.corner_margin
    mode = st.wf_mode
    # The study compares its two headings (each in [-pi, pi]) unwrapped; an encoder yaw is unwrapped.
    turn = jnp.where(params.corner_wrap == 0, wrap(yaw) - wrap(st.man[2]), wrap(yaw - st.man[2]))
    in_window = jnp.abs(turn) < params.corner_turn_max
    to_follow = f.aligned & ~ahead_blocked & ((params.corner_model != 0) | in_window)
    # The wall is only ahead on the wall side (a corner hit): the side ray cannot align yet, so
    # drive on and let the distance steering bring the side ray onto it.
    side_lost = f.r_s >= LOST + params.ray_offset
    to_follow_ahead = (f.aligned | (side_lost & ~f.f_lost)) & ~ahead_blocked
    # Algorithm C.1: later tests override earlier ones within a sub-mode.
    new = jnp.select(
        [
            (mode == S.WF_ALIGN) & ~ahead_blocked & f.f_lost,
            (mode == S.WF_ALIGN) & to_follow_ahead,
            (mode == S.WF_FOLLOW) & f.f_lost & ~ahead_blocked,
            (mode == S.WF_FOLLOW) & ahead_blocked,
            (mode == S.WF_CORNER) & ahead_blocked,
            (mode == S.WF_CORNER) & to_follow,
        ],
        [S.WF_CORNER, S.WF_FOLLOW, S.WF_CORNER, S.WF_ALIGN, S.WF_ALIGN, S.WF_FOLLOW],
        mode,
    ).astype(jnp.int32)
    # A bug-level change in the same tick (a hit, the end of a reversal) names the reason.
    event = jnp.select(
        [(new == mode) | (st.event != S.EV_NONE), new == S.WF_FOLLOW, new == S.WF_CORNER],
        [st.event, S.EV_ALIGNED, S.EV_OUTER_CORNER],
        S.EV_INNER_CORNER,
    ).astype(jnp.int32)
    entering = (new == S.WF_CORNER) & (mode != S.WF_CORNER)
    man = jnp.where(entering, _corner_manoeuvre(params, st, yaw, mode == S.WF_ALIGN), st.man)
    return dataclasses.replace(st, wf_mode=new, event=event, man=man)


def straight_then_arc(params: ControlParams, side, man, timer):
    """(v, omega) of the study's manoeuvre ``man`` (straight, radius) ``timer`` ticks in: straight
    at ``c_v`` while it has not yet covered the straight distance, then the arc toward the wall."""
    straight = timer.astype(jnp.float32) * params.c_v * robot.CONTROL_DT < man[0]
    w = -side.astype(jnp.float32) * params.c_v / jnp.maximum(man[1], 1e-3)
    return params.c_v, jnp.where(straight, 0.0, w)


def around_corner(params: ControlParams, side, corner, radius):
    """(v, omega) going around the wall end ``corner`` (robot frame) on side ``side``:
    turn away while it is ahead and closer than ``corner_clear`` to the side, straight until
    it is abeam, then the arc of ``radius`` toward the wall. A wall end farther than
    ``corner_reach`` counts as abeam: the arc starts at once."""
    s = side.astype(jnp.float32)
    near = corner[0] * corner[0] + corner[1] * corner[1] <= params.corner_reach * params.corner_reach
    ahead = (corner[0] > 0) & near
    lateral = -s * corner[1]
    too_close = ahead & (lateral < params.corner_clear)
    v = jnp.where(too_close, 0.0, params.c_v)
    w = jnp.where(too_close, s * params.c_omega, jnp.where(ahead, 0.0, -s * params.c_v / radius))
    return v, w


def command(params: ControlParams, st: S.ControlState, f: Features):
    """(v, omega) of the current sub-mode."""
    s = st.side.astype(jnp.float32)
    # WF_ALIGN: turn in place away from the wall.
    align = (0.0, s * params.c_omega)
    # WF_FOLLOW: bang-bang steering with the small rate (C.2, signs and tests as the study code).
    too_far = f.h > params.d_ref + params.t_d
    too_close = f.h < params.d_ref - params.t_d
    into_wall = f.r_s > f.r_f * jnp.cos(params.beta) - params.align_bias
    front_far = f.raw_f > params.front_far
    toward = jnp.where(too_far, True, jnp.where(too_close, front_far, ~into_wall))
    follow = (params.c_v, jnp.where(toward, -s, s) * params.omega_follow)
    tracked = around_corner(params, st.side, st.corner, params.corner_radius)
    fixed = straight_then_arc(params, st.side, st.man, st.timer)
    study = params.corner_model == 0
    corner = (jnp.where(study, fixed[0], tracked[0]), jnp.where(study, fixed[1], tracked[1]))
    idx = st.wf_mode
    v = jnp.select([idx == S.WF_ALIGN, idx == S.WF_FOLLOW], [align[0], follow[0]], corner[0])
    w = jnp.select([idx == S.WF_ALIGN, idx == S.WF_FOLLOW], [align[1], follow[1]], corner[1])
    return v, w
