"""The shared bug-algorithm state machine, branch-free, with each algorithm's rules plugged in.

``step(params, state, obs, key, registry) -> (state, command)`` runs one 10 Hz tick for any
algorithm of ``registry`` (``bugjax._src.control.algorithms``): the algorithm is ``state.algorithm``,
its rules (``bugjax._src.control.spec``) are dispatched by ``lax.switch``, so one compiled program
runs any mix of algorithms side by side. The rules are the study code's
(``knmcguire/bug_algorithms``, ``scripts/*_controller.py``; ``experiments/results/study_code_diff.md``),
with our variants selectable in ``ControlParams``. Modes (``bugjax._src.control.state``):

- FORWARD: the algorithm's ``motion_to_goal`` (straight at ``c_v``); its ``hit`` (or its
  ``follow_boundary`` rule) starts wall following and records the hit point H and d(H, T). With a hit-point ``memory`` the direction
  reverses at once when H is a stored hit point (study code; the algorithm's ``hit_side``).
- WALL_FOLLOWING: ``bugjax._src.control.wall_following``; leaves by the algorithm's ``leave`` rule.
  Algorithms with ``memory`` turn 180 degrees and reverse the direction when they meet a stored
  hit point away from H (or on a false positive), at most once per obstacle; under the ``paper``
  FP model (``bugjax._src.noise.FP_MODELS``) every false positive reverses, and neither is limited by
  nor uses up that once-per-obstacle allowance. A leave stores H in the memory. With
  ``reversal_wins`` (Alg1) the reversal is tested after the leave (a reversal wins), otherwise
  before it (a leave wins), as the study.
- ROTATE_TO_TARGET: turn in place toward the target until ``|bearing| < bearing_tol``; the first
  turn goes away from the wall side (study). After a free leave with the target on the wall side,
  algorithms that ``watch_turn`` go around the corner instead (their ``leave_arc``: straight,
  then an arc) and resume wall following on a wall seen while turning, without a new hit point
  (the others turn on regardless). Reaching the target heading restores the initial direction.
- ROTATE_180: the reversal turn, away from the old wall, until turned ``reverse_angle``, then
  ``turn_comp`` ticks more (the study's TURN_COMP).
- STOPPED: an algorithm's ``stop`` rule gave up (Bug1 on an unreachable target); the command
  is zero and the rollout ends the episode (not a success).

An algorithm's ``recognise`` filters the hit-point recognition (known point, FP draw) before it
is used, and its ``turn_back`` reverses the direction like a recognised hit point (without using
up the once-per-obstacle allowance).

Initial mode is ROTATE_TO_TARGET (study code; the pseudo-code's "forward" would drive off along
the start heading); ``skip_first_turn`` drives off at once. Random draws (hit-point recognition
errors, ``bugjax._src.noise.recognition_draws``) use ``key`` only; ``state.tick`` counts the steps
(the ``paper`` FP model's clock). The ``aliasing`` FP model scales the draw's probability by the
similarity of the ranges to the signatures stored with the hit points (``hitpoints.similarity``).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from bugjax._src.control import hitpoints, wall_following
from bugjax._src.control import state as S
from bugjax._src.control.obs import Obs, features, wrap
from bugjax._src.control.params import ControlParams
from bugjax._src.control.registry import BUILTIN, Registry
from bugjax._src.control.spec import LeaveContext
from bugjax._src.noise import FP_MODELS, FP_PERIOD, recognition_draws


def _record_hit(reg: Registry, params: ControlParams, st: S.ControlState, obs: Obs, fn_draw, memory):
    """Mode change of a hit in FORWARD (new encounter: H, d(H, T), FN draw, reversal at a known H)."""
    known = memory & ~fn_draw & hitpoints.matches(st.hits, st.n_hits, obs.xy, params.match_box)
    known = memory & reg.call("recognise", st.algorithm, params, st, obs, known, jnp.asarray(False))[0]
    return dataclasses.replace(
        st,
        mode=jnp.int32(S.WALL_FOLLOWING),
        wf_mode=jnp.int32(S.WF_ALIGN),
        hit_xy=obs.xy,
        hit_sig=obs.ranges,
        sig_pending=jnp.asarray(True),
        d_hit=obs.distance,
        fn=fn_draw,
        side=reg.call("hit_side", st.algorithm, params, st, obs, known).astype(jnp.int32),
        reversed=known,
        event=jnp.where(known, S.EV_HIT_KNOWN, S.EV_HIT).astype(jnp.int32),
    )


def transition(params: ControlParams, st: S.ControlState, obs: Obs, key,
               registry: Registry = BUILTIN) -> S.ControlState:
    """Bug-level mode change for this tick (wall-following sub-modes are not touched here)."""
    reg = registry
    noise = obs.noise  # the recognition error rates and FP model: the episode's, as passed
    aliasing = noise.fp_model == FP_MODELS["aliasing"]
    sim = hitpoints.similarity(st.sigs, st.n_hits, obs.ranges, noise.alias_scale)
    p_fp = jnp.where(aliasing, noise.p_fp * sim, noise.p_fp)
    fn_draw, fp_draw = recognition_draws(key, st.tick, noise.p_fn, p_fp, noise.fp_model)
    paper_fp = noise.fp_model == FP_MODELS["paper"]
    scheduled = ~paper_fp | (st.tick % FP_PERIOD == 0)
    alg = st.algorithm
    memory = reg.table("memory", alg)
    f = features(params, obs.ranges, st.side)
    hit = reg.call("hit", alg, params, f)
    st = dataclasses.replace(st, event=jnp.int32(S.EV_NONE))
    ours_guard = params.leave_guard == 1

    # FORWARD -> WALL_FOLLOWING on a hit.
    from_forward = _record_hit(reg, params, st, obs, fn_draw, memory)

    # WALL_FOLLOWING -> ROTATE_TO_TARGET (leave) or ROTATE_180 (reversal).
    e = S.mline_signed(st.start_xy, st.target_xy, obs.xy)
    closer = obs.distance < st.d_hit
    away_h = ~hitpoints.in_box(obs.xy, st.hit_xy, params.leave_min_dist)
    off_h = ~hitpoints.in_box(obs.xy, st.hit_xy, params.free_box)
    away_l = ~hitpoints.in_box(obs.xy, st.leave_xy, params.releave_dist) | ~ours_guard
    free = f.f_lost & off_h & away_l & ((st.wf_mode != S.WF_ALIGN) | ~ours_guard)
    ctx = LeaveContext(f=f, e=e, closer=closer, away_h=away_h, away_l=away_l, free=free)
    leave = reg.call("leave", alg, params, st, obs, ctx)
    known = hitpoints.matches(st.hits, st.n_hits, obs.xy, params.match_box) & ~st.fn
    known, fp_seen = reg.call("recognise", alg, params, st, obs, known, fp_draw)
    # A true recognition reverses once per obstacle; an FP too (tick model), or every time (paper).
    by_known = ~st.reversed & known
    by_fp = fp_seen & (paper_fp | ~st.reversed)
    reverse = memory & away_h & (by_known | by_fp)
    reverse = reverse & (reg.table("reversal_wins", alg) | ~leave)
    own = reg.call("turn_back", alg, params, st, obs, ctx)  # the algorithm's own reversal
    counted = reverse & (by_known | ~paper_fp)  # paper-model FP reversals leave ``reversed`` alone
    reverse = reverse | own
    leave = leave & ~reverse
    sigs = hitpoints.store(st.sigs, st.n_hits, st.hit_sig, leave)
    hits, n_hits, overflow = hitpoints.append(st.hits, st.n_hits, st.overflow, st.hit_xy, leave)
    wall_side_target = (st.side * obs.bearing) < 0
    watch = reg.call("watch_turn", alg, params)
    straight, radius = reg.call("leave_arc", alg, params)
    from_wall = dataclasses.replace(
        st,
        mode=jnp.select([leave, reverse], [S.ROTATE_TO_TARGET, S.ROTATE_180], st.mode).astype(jnp.int32),
        wf_mode=jnp.where(reverse, S.WF_ALIGN, st.wf_mode).astype(jnp.int32),
        hits=hits,
        sigs=sigs,
        n_hits=n_hits,
        overflow=overflow,
        leave_xy=jnp.where(leave, obs.xy, st.leave_xy),
        arc=jnp.where(leave, f.f_lost & wall_side_target & watch, st.arc),
        man=jnp.where(leave, jnp.stack([straight, radius, obs.yaw]), st.man),
        side=jnp.where(reverse, -st.side, st.side),
        reversed=st.reversed | counted,
        yaw_ref=jnp.where(reverse, obs.yaw, st.yaw_ref),
        comp=jnp.int32(0),
        event=jnp.select(
            [leave, own, reverse & by_known, reverse],
            [reg.leave_event(alg), reg.event_table("turn_back_event", alg), S.EV_REVERSE_KNOWN, S.EV_REVERSE_FP],
            S.EV_NONE,
        ).astype(jnp.int32),
    )

    # ROTATE_TO_TARGET -> WALL_FOLLOWING (blocked) or FORWARD (facing the target).
    facing = jnp.abs(obs.bearing) < params.bearing_tol
    skip = reg.call("skip_first_turn", alg, params) & st.first_turn
    blocked = hit & watch & ~(facing & reg.table("facing_wins", alg))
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
        lambda b, fc, keep: jnp.where(blocked, b, jnp.where(facing | skip, fc, keep)), to_wall, faced, st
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
    to_boundary = hit | reg.call("follow_boundary", alg, params, st, obs, f)
    from_forward = jax.tree.map(lambda a, b: jnp.where(to_boundary, a, b), from_forward, st)

    options = (from_forward, from_wall, from_rotate, from_180, st)  # STOPPED stays
    new = jax.tree.map(lambda *xs: jnp.stack(xs)[st.mode], *options)
    stop = reg.call("stop", alg, params, new, obs, f) & (new.mode != S.STOPPED)
    new = dataclasses.replace(new, mode=jnp.where(stop, S.STOPPED, new.mode).astype(jnp.int32),
                              event=jnp.where(stop, reg.event_table("stop_event", alg), new.event).astype(jnp.int32))
    in_wf = st.mode == S.WALL_FOLLOWING
    return dataclasses.replace(new, mline_prev=e, extra=reg.track(params, new, obs, f),
                               fp_mass=st.fp_mass + jnp.where(in_wf & scheduled, p_fp, 0.0),
                               wf_ticks=st.wf_ticks + in_wf.astype(jnp.int32))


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


def _act_stopped(params, st, obs, f):
    return jnp.float32(0.0), jnp.float32(0.0)


def step(params: ControlParams, state: S.ControlState, obs: Obs, key, registry: Registry = BUILTIN):
    """One control tick: ``(new_state, command)`` with ``command = [v, omega]`` (omega CCW +).

    Pure and branch-free; vmap over episodes, jit at the top (``registry`` static). ``key`` is
    this tick's key (used for the recognition-error draws only, never reused by the caller).
    """
    st = transition(params, state, obs, key, registry)
    f = features(params, obs.ranges, st.side)
    wf = wall_following.transition(params, st, f, obs.yaw)
    st = jax.tree.map(lambda a, b: jnp.where(st.mode == S.WALL_FOLLOWING, a, b), wf, st)
    changed = (st.mode != state.mode) | ((st.mode == S.WALL_FOLLOWING) & (st.wf_mode != state.wf_mode))
    # H's signature: the first reading aligned with the wall after the hit (see ``ControlState``).
    capture = st.sig_pending & (st.mode == S.WALL_FOLLOWING) & (st.wf_mode != S.WF_ALIGN)
    st = dataclasses.replace(st, corner=wall_following.track_corner(st, f, obs.yaw),
                             timer=jnp.where(changed, 0, state.timer + 1).astype(jnp.int32),
                             hit_sig=jnp.where(capture, obs.ranges, st.hit_sig),
                             sig_pending=st.sig_pending & ~capture)

    def act_forward(params, st, obs, f):
        v, w = registry.call("motion_to_goal", st.algorithm, params, st, obs)
        return jnp.asarray(v, jnp.float32), jnp.asarray(w, jnp.float32)

    v, w = jax.lax.switch(st.mode, (act_forward, _act_wall, _act_rotate, _act_180, _act_stopped), params, st, obs, f)
    st = dataclasses.replace(st, prev_yaw=obs.yaw, prev_v=v, prev_rs=f.r_s, tick=state.tick + 1)
    return st, jnp.stack([v, w])
