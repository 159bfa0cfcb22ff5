"""The one controller state shared by every bug algorithm, its mode codes and event codes.

Direction convention: ``side`` is the paper's ``s_WF``: +1 right-sided (wall on the robot's
right), -1 left-sided; the study ran left-sided (its ``direction = 1`` reads the left rays), the
default of ``ControlParams.wall_side``. Commands are bugjax's (``omega`` counter-clockwise positive), so the
paper's ``omega = -s_WF c_omega`` ("turn away from the wall", clockwise-positive) is
``omega = +side * c_omega`` here.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

# Bug-level modes (paper Appendix A; ROTATE_180 is Alg1/Alg2's reversal, study code; STOPPED:
# an algorithm gave up, e.g. Bug1 on an unreachable target, and the episode ends).
FORWARD, WALL_FOLLOWING, ROTATE_TO_TARGET, ROTATE_180, STOPPED = 0, 1, 2, 3, 4
MODE_NAMES = ("forward", "wall_following", "rotate_to_target", "rotate_180", "stopped")

# Wall-following sub-modes (paper Appendix C, Algorithm C.1).
WF_ALIGN, WF_FOLLOW, WF_CORNER = 0, 1, 2
WF_NAMES = ("rotate_to_align_wall", "wall_following_and_aligning", "rotate_around_corner")

# Why the mode changed this tick (the transition log's reason column); NONE when it did not.
EVENTS = (
    "none",
    "obstacle hit",
    "obstacle hit at a stored hit point: direction reversed",
    "way toward target free",
    "on the M-line, closer than the hit point",
    "stored hit point met: reversing",
    "false-positive recognition: reversing",
    "heading toward target",
    "obstacle seen while turning to target",
    "reversal turn done",
    "aligned with the wall",
    "wall ahead (inner corner)",
    "wall lost by the front ray (outer corner)",
)
(
    EV_NONE,
    EV_HIT,
    EV_HIT_KNOWN,
    EV_LEAVE_FREE,
    EV_LEAVE_MLINE,
    EV_REVERSE_KNOWN,
    EV_REVERSE_FP,
    EV_FACING,
    EV_BLOCKED,
    EV_REVERSED,
    EV_ALIGNED,
    EV_INNER_CORNER,
    EV_OUTER_CORNER,
) = range(len(EVENTS))

HIT_CAPACITY = 32  # default number of stored hit points (static array size)


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class ControlState:
    """Controller memory; every field is an array (shapes for one episode, K = hit capacity).

    algorithm   () int32    id in the run's algorithm registry (``bugjax._src.control.algorithms``)
    mode        () int32    FORWARD / WALL_FOLLOWING / ROTATE_TO_TARGET / ROTATE_180 / STOPPED
    wf_mode     () int32    WF_ALIGN / WF_FOLLOW / WF_CORNER while wall following
    side        () int32    wall-following direction s_WF (+1 wall right, -1 wall left)
    init_side   () int32    s_WF restored on every leave (study code)
    arc         () bool     rotate-to-target goes around the corner instead of turning in place
    yaw_ref     () float32  heading when the reversal turn began
    corner      (2,) float32  wall end: last wall-side front hit, robot frame (x fwd, y left)
    prev_yaw    () float32  heading at the previous tick (carries ``corner``)
    prev_v      () float32  forward command of the previous tick (carries ``corner``)
    prev_rs     () float32  side range (from the centre) at the previous tick
    man         (3,) float32  corner or leave manoeuvre: straight distance, arc radius, heading
                            before the wall was lost (corner_model 0)
    timer       () int32    ticks since the current mode / wall-following sub-mode began
    comp        () int32    ticks turned on after the reversal turn reached ``reverse_angle``
    first_turn  () bool     still in the initial turn toward the target
    hit_xy      (2,) float32  current hit point H (estimated position at the hit)
    d_hit       () float32  d(H, T): measured distance to target at the hit
    leave_xy    (2,) float32  where the last leave was started
    hits        (K, 2) float32  stored hit points (filled in order)
    sigs        (K, 22) float32 range signature stored with each hit point (``hit_sig`` at the leave)
    hit_sig     (22,) float32   signature of H: the readings at the hit, replaced by those of the
                            first tick aligned with the wall after it (the view on passing H again)
    sig_pending () bool     ``hit_sig`` still awaits that aligned reading
    n_hits      () int32    number of valid rows in ``hits``
    overflow    () bool     a hit point was dropped because ``hits`` was full
    reversed    () bool     the direction was already reversed on this obstacle
    fn          () bool     false negative drawn for this obstacle encounter
    start_xy    (2,) float32  M-line start (start position)
    target_xy   (2,) float32  target position (known at t = 0)
    mline_prev  () float32  signed distance to the M-line at the previous tick
    event       () int32    EV_* code of this tick's mode change (EV_NONE if none)
    tick        () int32    control ticks stepped so far (0 at the first tick): the clock of
                            the ``paper`` FP model's once-per-second draws
    fp_mass     () float32  summed probability of the wall-following ticks' FP draws (so the
                            mean FP rate of a model is ``fp_mass / wf_ticks``, measured)
    wf_ticks    () int32    ticks that began in wall following
    """

    algorithm: jax.Array
    mode: jax.Array
    wf_mode: jax.Array
    side: jax.Array
    init_side: jax.Array
    arc: jax.Array
    yaw_ref: jax.Array
    corner: jax.Array
    prev_yaw: jax.Array
    prev_v: jax.Array
    prev_rs: jax.Array
    man: jax.Array
    timer: jax.Array
    comp: jax.Array
    first_turn: jax.Array
    hit_xy: jax.Array
    d_hit: jax.Array
    leave_xy: jax.Array
    hits: jax.Array
    sigs: jax.Array
    hit_sig: jax.Array
    sig_pending: jax.Array
    n_hits: jax.Array
    overflow: jax.Array
    reversed: jax.Array
    fn: jax.Array
    start_xy: jax.Array
    target_xy: jax.Array
    mline_prev: jax.Array
    event: jax.Array
    tick: jax.Array
    fp_mass: jax.Array
    wf_ticks: jax.Array
    extra: dict = dataclasses.field(default_factory=dict)


def mline_signed(start_xy, target_xy, xy):
    """Signed perpendicular distance of ``xy`` from the start-target line (left positive)."""
    d = target_xy - start_xy
    n = jnp.sqrt(jnp.maximum(d @ d, 1e-12))
    rel = xy - start_xy
    return (d[0] * rel[1] - d[1] * rel[0]) / n


def mline_fraction(start_xy, target_xy, xy):
    """Position of ``xy`` projected on the M-line: 0 at the start, 1 at the target."""
    d = target_xy - start_xy
    return (xy - start_xy) @ d / jnp.maximum(d @ d, 1e-12)
