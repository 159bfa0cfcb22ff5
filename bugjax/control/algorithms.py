"""The bug algorithms (paper Appendix A and section 2.1) as one branch-free state machine.

``step(params, state, obs, key) -> (state, command)`` runs one 10 Hz tick for any algorithm: the
algorithm is ``state.algorithm`` (an id from ``ALGORITHMS``), read through small lookup tables, so
one compiled program runs any mix of algorithms side by side. Modes (``bugjax.control.state``):

- FORWARD: drive straight at ``c_v``; a hit (nearest front-wedge reading below
  ``d_ref + hit_margin``) starts wall following and records the hit point H and d(H, T).
  Alg1/Alg2 reverse the direction at once when H is a stored hit point (study code).
- WALL_FOLLOWING: ``bugjax.control.wall_following``; leaves by the algorithm's rule:
    wf    never
    com   way toward target free: the wall-side front ray lost the wall (outer corner)
    com1  as com and the measured distance is below d(H, T) (the study's i_bug)
    bug2  on the M-line, closer than d(H, T), at least ``leave_min_dist`` (box) from H
    alg1  bug2 + hit-point memory;  alg2  com1 + hit-point memory
  Alg1/Alg2 turn 180 degrees and reverse the direction when they meet a stored hit point away
  from H (or on a false positive), at most once per obstacle; under the ``paper`` FP model
  (``bugjax.noise.FP_MODELS``) every false positive reverses, and neither is limited by nor
  uses up that once-per-obstacle allowance. A leave stores H in the memory.
- ROTATE_TO_TARGET: turn in place toward the target until ``|bearing| < bearing_tol``; after a
  leave at an outer corner with the target on the wall side, go around the corner instead
  (straight, then the wide arc; study code). An obstacle seen while turning resumes wall
  following on the same encounter. Reaching the target heading restores the initial direction.
- ROTATE_180: the reversal turn, away from the old wall, until turned ``reverse_angle``.

Initial mode is ROTATE_TO_TARGET (study code; the pseudo-code's "forward" would drive off along
the start heading), except for ``wf``, which starts FORWARD and never uses the target. Random
draws (hit-point recognition errors, ``bugjax.noise.recognition_draws``) use ``key`` only;
``state.tick`` counts the steps (the ``paper`` FP model's clock).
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

# Leave rules, indexed by algorithm id.
NEVER, FREE, FREE_CLOSER, MLINE = 0, 1, 2, 3
_LEAVE_RULE = (NEVER, FREE, FREE_CLOSER, MLINE, MLINE, FREE_CLOSER)
_MEMORY = (False, False, False, False, True, True)


def algorithm_id(name: str) -> int:
    """The id of algorithm ``name``; an unknown name raises BugjaxError with the closest match."""
    return lookup(ALGORITHMS, name, "algorithm")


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


def transition(params: ControlParams, st: S.ControlState, obs: Obs, key) -> S.ControlState:
    """Bug-level mode change for this tick (wall-following sub-modes are not touched here)."""
    fn_draw, fp_draw = recognition_draws(key, st.tick, params.p_fn, params.p_fp, params.fp_model)
    paper_fp = params.fp_model == FP_MODELS["paper"]
    alg = st.algorithm
    rule = jnp.asarray(_LEAVE_RULE, jnp.int32)[alg]
    memory = jnp.asarray(_MEMORY)[alg]
    f = features(params, obs.ranges, st.side)
    hit = f.front_min < params.d_ref + params.hit_margin
    st = dataclasses.replace(st, event=jnp.int32(S.EV_NONE))

    # FORWARD -> WALL_FOLLOWING on a hit.
    from_forward = _record_hit(st, obs, fn_draw, memory, params)

    # WALL_FOLLOWING -> ROTATE_TO_TARGET (leave) or ROTATE_180 (reversal).
    e = S.mline_signed(st.start_xy, st.target_xy, obs.xy)
    along = S.mline_fraction(st.start_xy, st.target_xy, obs.xy)
    between = (along >= 0) & (along <= 1)  # the M-line is the start-target segment
    on_mline = between & ((jnp.abs(e) < params.mline_tol) | (e * st.mline_prev < 0))
    closer = obs.distance < st.d_hit
    away_h = ~hitpoints.in_box(obs.xy, st.hit_xy, params.leave_min_dist)
    away_l = ~hitpoints.in_box(obs.xy, st.leave_xy, params.releave_dist)
    free = f.f_lost & (st.wf_mode != S.WF_ALIGN) & away_l
    leave = jnp.select(
        [rule == FREE, rule == FREE_CLOSER, rule == MLINE],
        [free, free & closer, on_mline & closer & away_h & away_l],
        False,
    )
    known = hitpoints.matches(st.hits, st.n_hits, obs.xy, params.match_box) & ~st.fn
    # A true recognition reverses once per obstacle; an FP too (tick model), or every time (paper).
    by_known = ~st.reversed & known
    by_fp = fp_draw & (paper_fp | ~st.reversed)
    reverse = memory & away_h & (by_known | by_fp) & ~leave
    counted = reverse & (by_known | ~paper_fp)  # paper-model FP reversals leave ``reversed`` alone
    hits, n_hits, overflow = hitpoints.append(st.hits, st.n_hits, st.overflow, st.hit_xy, leave)
    wall_side_target = (st.side * obs.bearing) < 0
    from_wall = dataclasses.replace(
        st,
        mode=jnp.select([leave, reverse], [S.ROTATE_TO_TARGET, S.ROTATE_180], st.mode).astype(jnp.int32),
        wf_mode=jnp.where(reverse, S.WF_ALIGN, st.wf_mode).astype(jnp.int32),
        hits=hits,
        n_hits=n_hits,
        overflow=overflow,
        leave_xy=jnp.where(leave, obs.xy, st.leave_xy),
        arc=jnp.where(leave, f.f_lost & wall_side_target, st.arc),
        side=jnp.where(reverse, -st.side, st.side),
        reversed=st.reversed | counted,
        yaw_ref=jnp.where(reverse, obs.yaw, st.yaw_ref),
        event=jnp.select(
            [leave & (rule == MLINE), leave, reverse & by_known, reverse],
            [S.EV_LEAVE_MLINE, S.EV_LEAVE_FREE, S.EV_REVERSE_KNOWN, S.EV_REVERSE_FP],
            S.EV_NONE,
        ).astype(jnp.int32),
    )

    # ROTATE_TO_TARGET -> WALL_FOLLOWING (blocked) or FORWARD (facing the target).
    facing = jnp.abs(obs.bearing) < params.bearing_tol
    first = ~jnp.isfinite(st.d_hit)  # blocked before any hit: this is the first encounter
    blocked = dataclasses.replace(
        st,
        mode=jnp.int32(S.WALL_FOLLOWING),
        wf_mode=jnp.int32(S.WF_ALIGN),
        hit_xy=jnp.where(first, obs.xy, st.hit_xy),
        d_hit=jnp.where(first, obs.distance, st.d_hit),
        fn=jnp.where(first, fn_draw, st.fn),
        event=jnp.where(first, S.EV_HIT, S.EV_BLOCKED).astype(jnp.int32),
    )
    faced = dataclasses.replace(
        st,
        mode=jnp.int32(S.FORWARD),
        side=st.init_side,
        reversed=jnp.asarray(False),
        fn=jnp.asarray(False),
        leave_xy=st.leave_xy + 1e3,  # the leave worked: no re-leave guard on the next obstacle
        event=jnp.int32(S.EV_FACING),
    )
    from_rotate = jax.tree.map(
        lambda b, fc, keep: jnp.where(hit, b, jnp.where(facing, fc, keep)), blocked, faced, st
    )

    # ROTATE_180 -> WALL_FOLLOWING when turned far enough.
    turned = jnp.abs(wrap(obs.yaw - st.yaw_ref)) > params.reverse_angle
    from_180 = dataclasses.replace(
        st,
        mode=jnp.where(turned, S.WALL_FOLLOWING, st.mode).astype(jnp.int32),
        wf_mode=jnp.int32(S.WF_ALIGN),
        event=jnp.where(turned, S.EV_REVERSED, S.EV_NONE).astype(jnp.int32),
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
    v_arc, w_arc = wall_following.around_corner(params, st.side, st.corner, params.leave_radius)
    w_turn = jnp.sign(obs.bearing) * params.c_omega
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
    wf = wall_following.transition(params, st, f)
    st = jax.tree.map(lambda a, b: jnp.where(st.mode == S.WALL_FOLLOWING, a, b), wf, st)
    st = dataclasses.replace(st, corner=wall_following.track_corner(st, f, obs.yaw))
    v, w = jax.lax.switch(st.mode, _ACTIONS, params, st, obs, f)
    st = dataclasses.replace(st, prev_yaw=obs.yaw, prev_v=v, tick=state.tick + 1)
    return st, jnp.stack([v, w])
