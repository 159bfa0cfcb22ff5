"""Controller tunables as one PyTree, so every number can be swept with ``vmap``.

Defaults are the study code's (DESIGN.md section 4) where it had them; the rest are ours and say
so. Every field is a float leaf (a scalar per episode, or a batch axis when swept), except the
int model id ``fp_model``; ``batched`` broadcasts them to a batch keeping those dtypes.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import numpy as np

from bugjax import robot


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class ControlParams:
    """Tunables of wall following and the bug algorithms (SI units, angles in radians).

    Wall following (paper Appendix C):
      d_ref          preferred distance from the robot's centre to the wall (0.4, study code)
      t_d            half width of the distance band around ``d_ref`` (0.1, study code)
      beta           angle between the side ray and the wall-side front ray: 60 deg in the study;
                     our rays are 90 deg - 0.52 rad = 60.2 deg apart, and the alignment test
                     ``r_s ~ r_f cos(beta)`` must use the true angle (60 deg drifts the robot
                     toward the wall: measured mean distance 0.34 m instead of 0.39 m)
      c_v            forward speed (0.35 m/s, study code)
      c_omega        in-place turn rate (0.86 rad/s, study code)
      omega_follow   small steering rate while following (ours; study: a small constant)
      align_tol      ``|r_s - r_f cos(beta)|`` below which the robot counts as aligned (0.1, study)
      corner_radius  radius of the arc around outer corners (d_ref, Algorithm C.1; DESIGN.md's
                     d_ref + 0.3 ends the quarter turn 0.7 m off the next face: measured on a box,
                     54 % of wall-following ticks in the band against 100 % with d_ref)
      leave_radius   radius of the wide arc around the corner after a leave with the target on
                     the wall side (d_ref + 0.3, the study code's rotate-to-goal arc)
      corner_clear   before going around a lost wall end, turn away until it is at least this far
                     to the side (d_ref - t_d / 2; ours, for losses while turning in place)
      corner_margin  inner-corner test: nearest front reading below ``d_ref + corner_margin``
      corner_reach   going around a lost wall end, drive straight toward it only if it is this
                     close (m); a farther one (the front ray lost a far wall while turning in
                     place) gets the arc at once, as Algorithm C.1 has no straight part
                     (default inf: always, the shipped behaviour; 1.0 keeps WF on the wall,
                     experiments/fig11_wf_corner.toml)
      ray_offset     added to every range: rays start on the perimeter, geometry uses the centre
    Bug algorithms (paper Appendix A, study code):
      hit_margin     hit when the nearest front-wedge reading is below ``d_ref + hit_margin`` (0.1)
      bearing_tol    rotate to target until ``|bearing|`` is below this (0.05 rad, study)
      mline_tol      on the M-line when the estimate is this close to it, or crossed it this tick
      match_box      a stored hit point is met when ``|dx|`` and ``|dy|`` are both below this (0.5)
      leave_min_dist bug2/alg1 leave only this far (box) from the current hit point (0.5, study)
      releave_dist   after a failed leave, leave again only this far (box) from where it was tried
                     (ours: stops a leave/hit ping-pong at one spot)
      reverse_angle  a 180-degree reversal ends after turning this much (3.04 rad, study)
    Recognition noise (paper section 5.3, set per episode by the rollout from ``NoiseParams``):
      p_fp           false-positive recognition of a stored hit point, per draw
      p_fn           false-negative recognition, one draw per obstacle encounter
      fp_model       ``bugjax.noise.FP_MODELS`` id (int): 0 ``tick``, a draw every wall-following
                     tick and at most one reversal per obstacle (DESIGN.md); 1 ``paper``, a draw
                     every 10th tick (once per second) and every FP reverses (paper section 5.3)
    """

    d_ref: float = 0.4
    t_d: float = 0.1
    beta: float = math.pi / 2 - robot.FRONT_HALF_ANGLE
    c_v: float = robot.FORWARD_SPEED
    c_omega: float = robot.TURN_RATE
    omega_follow: float = 0.3
    align_tol: float = 0.1
    corner_radius: float = 0.4
    leave_radius: float = 0.7
    corner_clear: float = 0.35
    corner_margin: float = 0.1
    corner_reach: float = math.inf
    ray_offset: float = robot.BODY_RADIUS
    hit_margin: float = 0.1
    bearing_tol: float = 0.05
    mline_tol: float = 0.1
    match_box: float = 0.5
    leave_min_dist: float = 0.5
    releave_dist: float = 0.5
    reverse_angle: float = 3.04
    p_fp: float = 0.0
    p_fn: float = 0.0
    fp_model: int = 0


INT_FIELDS = ("fp_model",)


def batched(params: ControlParams, b: int, xp=np) -> ControlParams:
    """``params`` with every leaf broadcast to shape (b,) (``xp`` numpy or jax.numpy): float32
    leaves, int32 for ``INT_FIELDS``, so a batch keeps the model ids integer."""
    def leaf(name):
        dtype = xp.int32 if name in INT_FIELDS else xp.float32
        return xp.broadcast_to(xp.asarray(getattr(params, name), dtype), (b,))

    return ControlParams(**{f.name: leaf(f.name) for f in dataclasses.fields(ControlParams)})


def default_params() -> ControlParams:
    """The study's defaults."""
    return ControlParams()
