"""Controller tunables as one PyTree, so every number can be swept with ``vmap``.

Defaults are the study code's (``knmcguire/bug_algorithms``, ``scripts/*.py``; the comparison is
``experiments/results/study_code_diff.md``) where it had them; the rest are ours and say so. Where
ours is kept, or the study's value is replaced by a geometric equivalent, the other variant is a
field here. Every field is a float leaf (a scalar per episode, or a batch axis when swept), except
the int fields of ``INT_VALUES`` (model switches and the wall side); ``batched`` broadcasts them
to a batch keeping those dtypes.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import numpy as np

from bugjax._src import robot

# The study sends twist commands: 1.0 forward = c_v, 2.5 turn = c_omega (in place); its small
# wall-following correction of 0.15 is therefore 0.15 / 2.5 c_omega.
_TWIST_TURN = robot.TURN_RATE / 2.5


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class ControlParams:
    """Tunables of wall following and the bug algorithms (SI units, angles in radians).

    Wall following (paper Appendix C; study ``wall_following.py``):
      wall_side      s_WF of every episode a sweep runs: -1 wall on the left (study: its
                     ``direction = 1`` reads the left rays), +1 on the right (int)
      d_ref          preferred distance from the robot's centre to the wall (0.4, study)
      t_d            half width of the distance band around ``d_ref`` (0.1, study)
      beta           angle used for the wall triangle (C.5) and the alignment test: 60 deg, study;
                     our rays are 90 deg - 0.52 rad = 60.2 deg apart, as the study's were
      c_v, c_omega   forward speed and in-place turn rate (0.35 m/s, 0.86 rad/s, study)
      omega_follow   small steering rate while following (study 0.15 of its 2.5: 0.052 rad/s)
      align_bias     in the band, turn away while ``r_s > r_f cos(beta) - align_bias`` (0.05, study)
      front_far      too close with the wall-side front reading beyond this (m, perimeter
                     reading): steer toward the wall, not away (1.8, study; large = never)
      align_tol      ``|r_s - r_f cos(beta)|`` below which the robot counts as aligned (0.1, study)
      corner_model   outer corner and leave manoeuvre (int): 0 the study's: straight for a fixed
                     distance, then an arc of a fixed radius; 1 ours: track the lost wall end E and
                     drive until it is abeam, then arc (``corner_radius``, ``corner_reach``)
      corner_straight  straight part after the front ray lost the wall (0.805 m = 2.3 x 0.35)
      corner_extra   arc radius = side reading before the loss + this (0.3: the study's
                     ``wall_following.py`` from ``bc4fee7``, which ran every result of the paper;
                     0.25 before it)
      corner_turn_max  the corner ends aligned only within this turn of the heading before the
                     loss (1.5 rad, study; large = any)
      corner_wrap    how that turn is measured (int): 0 the study's, the plain difference of the
                     two headings each in [-pi, pi) (``wall_following.py`` line 115 at ``bc4fee7``,
                     ``logicIsCloseTo`` on the ARGoS yaw; both frames have x east and yaw
                     counter-clockwise from it, so the seam is heading west in both): a small turn
                     across it reads as nearly 2 pi and the arc goes on until a wall is ahead;
                     1 ours, the difference wrapped
      corner_radius, corner_clear, corner_reach   corner_model 1 only (ours): arc radius (d_ref),
                     turn away first while E is closer than this to the side, straight only to an
                     E this close
      corner_margin  inner-corner test: nearest front reading below ``d_ref + corner_margin`` (0.1)
      ray_offset     added to every range: rays start on the perimeter, geometry uses the centre
    Bug algorithms (paper Appendix A; study ``*_controller.py``):
      hit_model      hit test (int): 0 the study's wall distance, a robust line fit over the front
                     wedge (``obs.wall_distance``); 1 ours, the nearest front reading. ``wf`` uses
                     the nearest reading either way (study ``wall_following_controller.py``)
      hit_margin     hit when the wall distance is below ``d_ref + hit_margin`` (0.1, study)
      hit_margin_bug2  the same for bug2 (0.0: the study's bug2 tests ``< d_ref``)
      bearing_tol    rotate to target until ``|bearing|`` is below this (0.05 rad, study)
      first_turn     the first turn toward the target (int): 0 away from the wall side (study),
                     1 the shorter way (ours)
      wf_start       ``wf`` at t = 0 (int): 0 turns toward the target, drives to the first wall
                     and follows it for good (study ``wall_following_controller.py``); 1 drives
                     off along the start heading (ours, the pseudo-code's initial "forward")
      leave_straight_*, leave_radius_*   after a free leave with the target on the wall side, go
                     straight this far, then arc with this radius until facing the target (study:
                     com 0.805 / d_ref + 0.2, com1 0.7 / d_ref + 0.4, alg2 0.805 / d_ref + 0.3)
      mline_rotate   bug2/alg1 after a leave (int): 0 turn in place and ignore walls until facing
                     (study); 1 as com (arc at an outer corner, a wall seen resumes following)
      leave_guard    (int) 0 the study's: leave whenever the rule holds, ``free_box`` away from H;
                     1 ours: never while aligning, and ``releave_dist`` away from the last leave
      free_box       com/com1/alg2 leave only outside this box around H (0.05, study)
      releave_dist   leave_guard 1: after a failed leave, leave again only this far (box) away
      mline_model    (int) 0 the study's M-line test: slope of the line to the target within
                     ``mline_slope_*`` of the start's, target still ahead along x; 1 ours:
                     within ``mline_tol`` of the start-target segment or crossed it this tick
      mline_slope_bug2, mline_slope_alg1   slope windows (0.1 and 0.02, study)
      mline_tol      mline_model 1 only
      leave_min_dist bug2/alg1 leave, and alg1/alg2 reverse, only this far (box) from H (0.5)
      match_box      a stored hit point is met when ``|dx|`` and ``|dy|`` are both below this (0.5)
      reverse_angle  a 180-degree reversal turn lasts until it turned this much (3.04 rad, study)
      turn_comp      then turns on for this many ticks (int; study TURN_COMP: 1)
    TangentBug (ours; the study had none, ``bugjax._src.control.algorithms.tangentbug``):
      tangent_jump   adjacent front rays whose ranges differ by more than this are a discontinuity
                     (a node of the local tangent graph; a hit beside a ray that sees nothing is one
                     anyway) (0.5 m, ten times the rays' spacing at 1 m)
      tangent_clear  the way to the target is free when no hit is closer than this to the line to
                     it; a held node is reached within this (0.2 m, the robot's diameter)
      tangent_margin the heuristic distance must rise this much above its minimum to start
                     boundary following, and d_reach fall this much below d_followed to leave (0.1 m)
    Each algorithm's own parameters (``AlgorithmSpec.params``, ``bugjax._src.control.spec``):
      algo           algorithm name -> param name -> float32 leaf (a scalar, or (B,) in a batch);
                     empty: every hook reads its declared defaults (``AlgorithmSpec.param``)
    The recognition noise (``p_fp``, ``p_fn``, ``fp_model``, ``alias_scale``) is not here: it is
    the episode's ``NoiseParams``, which the controller reads from ``Obs.noise``.
    Algorithms beyond the study's six (ours; each module says where its rule comes from):
      distbug_step   DistBug's Step: leave when d(x, T) - F <= d_min - Step (0.7 m: the hit
                     distance ``d_ref + hit_margin`` the robot cannot drive of F, plus 0.2 m of
                     progress)
      bug1_q_tol     Bug1 on its way back reaches Q within this distance (or by arc length)
      fused_k        fused: the distance cross-check's tolerance widens by this many estimated
                     distance-noise sigmas
      fused_sigma_max  fused: above this estimated distance-noise sigma (m) the distance memory
                     is not trusted and the hit-point memory decides alone
      fused_box      fused: a hit inside this box (half size, m) around a stored hit point whose
                     recorded distance matches counts as that point even when the recognition
                     missed it (a false negative)
    The controller's timing against the 0.1 s physics tick (``bugjax._src.rollout.core.timed``):
      control_period the controller runs every this many ticks, its command held between (int;
                     study 1: one synchronous GetCmds call per ARGoS tick, 10 ticks per second)
      pose_delay     1: its command is sent a tick late, acting on the pose of the tick before
                     (int; study 0: the command goes out in the same ControlStep)
    """

    wall_side: int = -1
    d_ref: float = 0.4
    t_d: float = 0.1
    beta: float = math.pi / 3
    c_v: float = robot.FORWARD_SPEED
    c_omega: float = robot.TURN_RATE
    omega_follow: float = 0.15 * _TWIST_TURN
    align_bias: float = 0.05
    front_far: float = 1.8
    align_tol: float = 0.1
    corner_model: int = 0
    corner_straight: float = 2.3 * robot.FORWARD_SPEED
    corner_extra: float = 0.3
    corner_turn_max: float = 1.5
    corner_wrap: int = 0
    corner_radius: float = 0.4
    corner_clear: float = 0.35
    corner_reach: float = math.inf
    corner_margin: float = 0.1
    ray_offset: float = robot.BODY_RADIUS
    hit_model: int = 0
    hit_margin: float = 0.1
    hit_margin_bug2: float = 0.0
    bearing_tol: float = 0.05
    first_turn: int = 0
    wf_start: int = 0
    leave_straight_com: float = 2.3 * robot.FORWARD_SPEED
    leave_radius_com: float = 0.6
    leave_straight_com1: float = 2.0 * robot.FORWARD_SPEED
    leave_radius_com1: float = 0.8
    leave_straight_alg2: float = 2.3 * robot.FORWARD_SPEED
    leave_radius_alg2: float = 0.7
    mline_rotate: int = 0
    leave_guard: int = 0
    free_box: float = 0.05
    releave_dist: float = 0.5
    mline_model: int = 0
    mline_slope_bug2: float = 0.1
    mline_slope_alg1: float = 0.02
    mline_tol: float = 0.1
    leave_min_dist: float = 0.5
    match_box: float = 0.5
    reverse_angle: float = 3.04
    turn_comp: int = 1
    tangent_jump: float = 0.5
    tangent_clear: float = 0.2
    tangent_margin: float = 0.1
    distbug_step: float = 0.7
    bug1_q_tol: float = 0.2
    fused_k: float = 3.0
    fused_sigma_max: float = 0.5
    fused_box: float = 1.0
    control_period: int = 1
    pose_delay: int = 0
    algo: dict = dataclasses.field(default_factory=dict)


# Int fields and the values each may take (a sweep's ``[control]`` table checks them).
INT_VALUES: dict[str, tuple[int, ...]] = {
    "wall_side": (-1, 1),
    "corner_model": (0, 1),
    "corner_wrap": (0, 1),
    "hit_model": (0, 1),
    "first_turn": (0, 1),
    "wf_start": (0, 1),
    "mline_rotate": (0, 1),
    "leave_guard": (0, 1),
    "mline_model": (0, 1),
    "turn_comp": tuple(range(0, 11)),
    "control_period": tuple(range(1, 11)),
    "pose_delay": (0, 1),
}
INT_FIELDS = tuple(INT_VALUES)


def batched(params: ControlParams, b: int, xp=np) -> ControlParams:
    """``params`` with every leaf broadcast to shape (b,) (``xp`` numpy or jax.numpy): float32
    leaves, int32 for ``INT_FIELDS``, so a batch keeps the model ids integer; an algorithm's
    array leaves (weights read from its files) get the batch axis in front."""
    def leaf(name):
        dtype = xp.int32 if name in INT_FIELDS else xp.float32
        return xp.broadcast_to(xp.asarray(getattr(params, name), dtype), (b,))

    algo = {a: {k: xp.broadcast_to(xp.asarray(v, xp.float32), (b,) + np.shape(v)) for k, v in values.items()}
            for a, values in params.algo.items()}
    return ControlParams(**{f.name: leaf(f.name) for f in dataclasses.fields(ControlParams) if f.name != "algo"},
                         algo=algo)


def default_params() -> ControlParams:
    """The study's defaults."""
    return ControlParams()
