"""The bug algorithms (paper Appendix A and section 2.1) as one branch-free state machine.

``step(params, state, obs, key) -> (state, command)`` runs one 10 Hz tick for any algorithm: the
algorithm is ``state.algorithm`` (an id from ``ALGORITHMS``), read through small lookup tables, so
one compiled program runs any mix of algorithms side by side. The rules are the study code's
(``knmcguire/bug_algorithms``, ``scripts/*_controller.py``; ``experiments/results/study_code_diff.md``),
with our variants selectable in ``ControlParams``. Modes (``bugjax.control.state``):

- FORWARD: drive straight at ``c_v``; a hit (the study's wall distance from the front wedge below
  ``d_ref + hit_margin``; bug2 ``d_ref + hit_margin_bug2``; wf the nearest front reading) starts
  wall following and records the hit point H and d(H, T). Alg1/Alg2 reverse the direction at once
  when H is a stored hit point (study code).
- WALL_FOLLOWING: ``bugjax.control.wall_following``; leaves by the algorithm's rule:
    wf    never
    com   way toward target free: the wall-side front ray lost the wall, ``free_box`` off H
    com1  as com and the measured distance is below d(H, T) (the study's i_bug)
    bug2  on the M-line, closer than d(H, T), at least ``leave_min_dist`` (box) from H
    alg1  bug2 + hit-point memory;  alg2  com1 + hit-point memory
  The study's M-line test compares the slope of the line to the target with the start's
  (``mline_slope_bug2``, the tighter ``mline_slope_alg1``) while the target is still ahead along x.
  Alg1/Alg2 turn 180 degrees and reverse the direction when they meet a stored hit point away
  from H (or on a false positive), at most once per obstacle; under the ``paper`` FP model
  (``bugjax.noise.FP_MODELS``) every false positive reverses, and neither is limited by nor
  uses up that once-per-obstacle allowance. A leave stores H in the memory. Alg1 tests the
  reversal after the leave (a reversal wins), Alg2 before it (a leave wins), as the study.
- ROTATE_TO_TARGET: turn in place toward the target until ``|bearing| < bearing_tol``; the first
  turn goes away from the wall side (study). After a free leave with the target on the wall side,
  com/com1/alg2 go around the corner instead: straight ``leave_straight_*``, then the arc of
  ``leave_radius_*``. A wall seen while turning resumes wall following without a new hit point
  (com, com1, alg2; bug2/alg1 and wf turn on regardless). Reaching the target heading restores
  the initial direction.
- ROTATE_180: the reversal turn, away from the old wall, until turned ``reverse_angle``, then
  ``turn_comp`` ticks more (the study's TURN_COMP).

Initial mode is ROTATE_TO_TARGET (study code; the pseudo-code's "forward" would drive off along
the start heading); ``wf`` turns to the target, drives to the first wall and never leaves it
(``wf_start`` 1 drives off along the start heading instead). Random draws (hit-point recognition
errors, ``bugjax.noise.recognition_draws``) use ``key`` only; ``state.tick`` counts the steps
(the ``paper`` FP model's clock).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from bugjax.control import hitpoints, wall_following
from bugjax.control import state as S
from bugjax.control.obs import Obs, features, wrap
from bugjax.control.params import ControlParams
from bugjax.errors import lookup
from bugjax.noise import FP_MODELS, recognition_draws

ALGORITHMS: dict[str, int] = {"wf": S.WF_ALGORITHM, "com": 1, "com1": 2, "bug2": 3, "alg1": 4, "alg2": 5}
ALGORITHM_NAMES = tuple(ALGORITHMS)  # id -> name
BUG2, ALG1 = ALGORITHMS["bug2"], ALGORITHMS["alg1"]

# Leave rules and study-code details, indexed by algorithm id.
NEVER, FREE, FREE_CLOSER, MLINE = 0, 1, 2, 3
_LEAVE_RULE = (NEVER, FREE, FREE_CLOSER, MLINE, MLINE, FREE_CLOSER)
_MEMORY = (False, False, False, False, True, True)
_REVERSAL_WINS = (False, False, False, False, True, False)  # alg1 tests the reversal last
_FACING_WINS = (False, False, False, False, False, True)  # alg2 tests facing before a wall


def algorithm_id(name: str) -> int:
    """The id of algorithm ``name``; an unknown name raises BugjaxError with the closest match."""
    return lookup(ALGORITHMS, name, "algorithm")


def _table(alg, values):
    return jnp.asarray(values)[alg]


def _leave_manoeuvre(params: ControlParams, alg):
    """(straight, radius) of the arc after a free leave with the target on the wall side."""
    straight = jnp.stack([jnp.zeros_like(params.leave_straight_com), params.leave_straight_com,
                          params.leave_straight_com1, jnp.zeros_like(params.leave_straight_com),
                          jnp.zeros_like(params.leave_straight_com), params.leave_straight_alg2])
    radius = jnp.stack([jnp.full_like(params.leave_radius_com, params.d_ref), params.leave_radius_com,
                        params.leave_radius_com1, jnp.full_like(params.leave_radius_com, params.d_ref),
                        jnp.full_like(params.leave_radius_com, params.d_ref), params.leave_radius_alg2])
    return straight[alg], radius[alg]


def _record_hit(st: S.ControlState, obs: Obs, fn_draw, memory, params: ControlParams):
    """Mode change of a hit in FORWARD (new encounter: H, d(H, T), FN draw, reversal at a known H)."""
    known = memory & ~fn_draw & hitpoints.matches(st.hits, st.n_hits, obs.xy, params.match_box)
    return dataclasses.replace(
        st,
        mode=jnp.int32(S.WALL_FOLLOWING),
        wf_mode=jnp.int32(S.WF_ALIGN),
        hit_xy=obs.xy,
        d_hit=obs.distance,
        fn=fn_draw,
        side=jnp.where(known, -st.side, st.side),
        reversed=known,
        event=jnp.where(known, S.EV_HIT_KNOWN, S.EV_HIT).astype(jnp.int32),
    )


def _on_mline(params: ControlParams, st: S.ControlState, obs: Obs, e):
    """The M-line test: the study's slope window (``mline_model`` 0) or ours (1)."""
    d0 = st.target_xy - st.start_xy
    dn = st.target_xy - obs.xy
    safe = lambda v: jnp.where(jnp.abs(v) < 1e-6, 1e-6, v)  # noqa: E731
    slope0, slope = d0[1] / safe(d0[0]), dn[1] / safe(dn[0])
    tol = jnp.where(st.algorithm == ALG1, params.mline_slope_alg1, params.mline_slope_bug2)
    study = (dn[0] * d0[0] > 0) & (jnp.abs(slope - slope0) < tol)
    along = S.mline_fraction(st.start_xy, st.target_xy, obs.xy)
    between = (along >= 0) & (along <= 1)  # the M-line is the start-target segment
    ours = between & ((jnp.abs(e) < params.mline_tol) | (e * st.mline_prev < 0))
    return jnp.where(params.mline_model == 0, study, ours)


def transition(params: ControlParams, st: S.ControlState, obs: Obs, key) -> S.ControlState:
    """Bug-level mode change for this tick (wall-following sub-modes are not touched here)."""
    fn_draw, fp_draw = recognition_draws(key, st.tick, params.p_fn, params.p_fp, params.fp_model)
    paper_fp = params.fp_model == FP_MODELS["paper"]
    alg = st.algorithm
    rule = _table(alg, _LEAVE_RULE)
    memory = _table(alg, _MEMORY)
    f = features(params, obs.ranges, st.side)
    nearest = (params.hit_model == 1) | (alg == S.WF_ALGORITHM)
    margin = jnp.where(alg == BUG2, params.hit_margin_bug2, params.hit_margin)
    hit = jnp.where(nearest, f.front_min, f.wall_dist) < params.d_ref + margin
    st = dataclasses.replace(st, event=jnp.int32(S.EV_NONE))
    ours_guard = params.leave_guard == 1

    # FORWARD -> WALL_FOLLOWING on a hit.
    from_forward = _record_hit(st, obs, fn_draw, memory, params)

    # WALL_FOLLOWING -> ROTATE_TO_TARGET (leave) or ROTATE_180 (reversal).
    e = S.mline_signed(st.start_xy, st.target_xy, obs.xy)
    on_mline = _on_mline(params, st, obs, e)
    closer = obs.distance < st.d_hit
    away_h = ~hitpoints.in_box(obs.xy, st.hit_xy, params.leave_min_dist)
    off_h = ~hitpoints.in_box(obs.xy, st.hit_xy, params.free_box)
    away_l = ~hitpoints.in_box(obs.xy, st.leave_xy, params.releave_dist) | ~ours_guard
    free = f.f_lost & off_h & away_l & ((st.wf_mode != S.WF_ALIGN) | ~ours_guard)
    leave = jnp.select(
        [rule == FREE, rule == FREE_CLOSER, rule == MLINE],
        [free, free & closer, on_mline & closer & away_h & away_l],
        False,
    )
    known = hitpoints.matches(st.hits, st.n_hits, obs.xy, params.match_box) & ~st.fn
    # A true recognition reverses once per obstacle; an FP too (tick model), or every time (paper).
    by_known = ~st.reversed & known
    by_fp = fp_draw & (paper_fp | ~st.reversed)
    reverse = memory & away_h & (by_known | by_fp)
    reversal_wins = _table(alg, _REVERSAL_WINS)
    reverse = reverse & (reversal_wins | ~leave)
    leave = leave & ~reverse
    counted = reverse & (by_known | ~paper_fp)  # paper-model FP reversals leave ``reversed`` alone
    hits, n_hits, overflow = hitpoints.append(st.hits, st.n_hits, st.overflow, st.hit_xy, leave)
    wall_side_target = (st.side * obs.bearing) < 0
    may_arc = (rule != MLINE) | (params.mline_rotate == 1)
    straight, radius = _leave_manoeuvre(params, alg)
    from_wall = dataclasses.replace(
        st,
        mode=jnp.select([leave, reverse], [S.ROTATE_TO_TARGET, S.ROTATE_180], st.mode).astype(jnp.int32),
        wf_mode=jnp.where(reverse, S.WF_ALIGN, st.wf_mode).astype(jnp.int32),
        hits=hits,
        n_hits=n_hits,
        overflow=overflow,
        leave_xy=jnp.where(leave, obs.xy, st.leave_xy),
        arc=jnp.where(leave, f.f_lost & wall_side_target & may_arc, st.arc),
        man=jnp.where(leave, jnp.stack([straight, radius, obs.yaw]), st.man),
        side=jnp.where(reverse, -st.side, st.side),
        reversed=st.reversed | counted,
        yaw_ref=jnp.where(reverse, obs.yaw, st.yaw_ref),
        comp=jnp.int32(0),
        event=jnp.select(
            [leave & (rule == MLINE), leave, reverse & by_known, reverse],
            [S.EV_LEAVE_MLINE, S.EV_LEAVE_FREE, S.EV_REVERSE_KNOWN, S.EV_REVERSE_FP],
            S.EV_NONE,
        ).astype(jnp.int32),
    )

    # ROTATE_TO_TARGET -> WALL_FOLLOWING (blocked) or FORWARD (facing the target).
    facing = jnp.abs(obs.bearing) < params.bearing_tol
    wf_off = (alg == S.WF_ALGORITHM) & (params.wf_start == 1) & st.first_turn  # ours: no turn
    looks = (alg != S.WF_ALGORITHM) & ((rule != MLINE) | (params.mline_rotate == 1))
    blocked = hit & looks & ~(facing & _table(alg, _FACING_WINS))
    # The study's blocked switch records no hit point (H and d(H, T) stay those of the last hit).
    to_wall = dataclasses.replace(
        st,
        mode=jnp.int32(S.WALL_FOLLOWING),
        wf_mode=jnp.int32(S.WF_ALIGN),
        first_turn=jnp.asarray(False),
        event=jnp.int32(S.EV_BLOCKED),
    )
    faced = dataclasses.replace(
        st,
        mode=jnp.int32(S.FORWARD),
        side=st.init_side,
        reversed=jnp.asarray(False),
        fn=jnp.asarray(False),
        first_turn=jnp.asarray(False),
        leave_xy=st.leave_xy + 1e3,  # the leave worked: no re-leave guard on the next obstacle
        event=jnp.int32(S.EV_FACING),
    )
    from_rotate = jax.tree.map(
        lambda b, fc, keep: jnp.where(blocked, b, jnp.where(facing | wf_off, fc, keep)), to_wall, faced, st
    )

    # ROTATE_180 -> WALL_FOLLOWING when turned far enough and ``turn_comp`` ticks on.
    turned = jnp.abs(wrap(obs.yaw - st.yaw_ref)) > params.reverse_angle
    done = turned & (st.comp >= params.turn_comp)
    from_180 = dataclasses.replace(
        st,
        mode=jnp.where(done, S.WALL_FOLLOWING, st.mode).astype(jnp.int32),
        wf_mode=jnp.int32(S.WF_ALIGN),
        comp=jnp.where(turned, st.comp + 1, 0).astype(jnp.int32),
        event=jnp.where(done, S.EV_REVERSED, S.EV_NONE).astype(jnp.int32),
    )
    from_forward = jax.tree.map(lambda a, b: jnp.where(hit, a, b), from_forward, st)

    options = (from_forward, from_wall, from_rotate, from_180)
    new = jax.tree.map(lambda *xs: jnp.stack(xs)[st.mode], *options)
    return dataclasses.replace(new, mline_prev=e)


def _act_forward(params, st, obs, f):
    return jnp.asarray(params.c_v, jnp.float32), jnp.float32(0.0)


def _act_wall(params, st, obs, f):
    v, w = wall_following.command(params, st, f)
    return jnp.asarray(v, jnp.float32), jnp.asarray(w, jnp.float32)


def _act_rotate(params, st, obs, f):
    tracked = wall_following.around_corner(params, st.side, st.corner, st.man[1])
    fixed = wall_following.straight_then_arc(params, st.side, st.man, st.timer)
    study = params.corner_model == 0
    v_arc = jnp.where(study, fixed[0], tracked[0])
    w_arc = jnp.where(study, fixed[1], tracked[1])
    away = st.first_turn & (params.first_turn == 0)  # the study's first turn: away from the wall
    w_turn = jnp.where(away, st.side.astype(jnp.float32), jnp.sign(obs.bearing)) * params.c_omega
    v = jnp.where(st.arc, v_arc, 0.0)
    w = jnp.where(st.arc, w_arc, w_turn)
    return jnp.asarray(v, jnp.float32), jnp.asarray(w, jnp.float32)


def _act_180(params, st, obs, f):
    return jnp.float32(0.0), jnp.asarray(-st.side * params.c_omega, jnp.float32)


_ACTIONS = (_act_forward, _act_wall, _act_rotate, _act_180)


def step(params: ControlParams, state: S.ControlState, obs: Obs, key):
    """One control tick: ``(new_state, command)`` with ``command = [v, omega]`` (omega CCW +).

    Pure and branch-free; vmap over episodes, jit at the top. ``key`` is this tick's key (used
    for the recognition-error draws only, never reused by the caller).
    """
    st = transition(params, state, obs, key)
    f = features(params, obs.ranges, st.side)
    wf = wall_following.transition(params, st, f, obs.yaw)
    st = jax.tree.map(lambda a, b: jnp.where(st.mode == S.WALL_FOLLOWING, a, b), wf, st)
    changed = (st.mode != state.mode) | ((st.mode == S.WALL_FOLLOWING) & (st.wf_mode != state.wf_mode))
    st = dataclasses.replace(st, corner=wall_following.track_corner(st, f, obs.yaw),
                             timer=jnp.where(changed, 0, state.timer + 1).astype(jnp.int32))
    v, w = jax.lax.switch(st.mode, _ACTIONS, params, st, obs, f)
    st = dataclasses.replace(st, prev_yaw=obs.yaw, prev_v=v, prev_rs=f.r_s, tick=state.tick + 1)
    return st, jnp.stack([v, w])
