"""Controller behaviour on synthetic range readings (no physics): wall triangle, the study's wall-line
hit test, wall-following steering, the study's corner and leave manoeuvres, leave rules (slope
M-line), hit-point memory and reversal (TURN_COMP), recognition errors and the two FP models, one
compiled program."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax._src import noise as N
from bugjax._src import robot
from bugjax._src.control import (
    ALGORITHMS,
    ControlParams,
    algorithm_id,
    hitpoints,
    init_state,
    make_obs,
)
from bugjax._src.control import state as S
from bugjax._src.control.obs import features
from bugjax._src.errors import BugjaxError

from conftest import STEP_BATCH, per_key, stacked, step_program

P = ControlParams()
STEP = step_program()  # conftest's one jitted step: one compile per batch size, shared
PAD = STEP_BATCH  # run() pads every batch to a multiple of this: one compile for the module, not one per test
# (conftest's step_batch runs the same program)
START, TARGET = np.array([0.0, 0.0]), np.array([10.0, 0.0])


def wall_ranges(walls):
    """Perimeter ranges (22,) for infinite straight walls given as (normal angle in the robot
    frame, perpendicular distance from the centre); rays start on the body perimeter."""
    out = np.full(robot.N_RAYS, robot.RANGE_MAX)
    for phi, dist in walls:
        n = np.array([np.cos(phi), np.sin(phi)])
        for i, a in enumerate(robot.RAY_ANGLES):
            u = np.array([np.cos(a), np.sin(a)])
            c = u @ n
            if c > 1e-9:
                out[i] = min(out[i], (dist - robot.BODY_RADIUS * c) / c)
    return np.minimum(out, robot.RANGE_MAX)


def batch(items):
    """Stack (state, obs, key) triples into the vmapped step's arguments."""
    states, obs, keys = zip(*items)
    return stacked(states), stacked(obs), jnp.stack(keys)


def run(items, params=P):
    n = len(items)
    st, ob, k = batch(list(items) + [items[-1]] * (-n % PAD))
    new, cmd = STEP(params, st, ob, k)
    return [jax.tree.map(lambda x: np.asarray(x[i]), new) for i in range(n)], np.asarray(cmd)[:n]


def obs_at(ranges, xy=(0.0, 0.0), yaw=0.0, target=TARGET, noise=None):
    xy = jnp.asarray(xy, jnp.float32)
    d = float(np.linalg.norm(np.asarray(target) - np.asarray(xy)))
    return make_obs(jnp.asarray(ranges, jnp.float32), xy, yaw, jnp.asarray(target, jnp.float32), d, noise=noise)


def state(alg, **changes):
    st = init_state(ALGORITHMS[alg], START, TARGET)
    return dataclasses.replace(st, **{k: jnp.asarray(v, getattr(st, k).dtype) for k, v in changes.items()})


KEY = jax.random.PRNGKey(0)


def test_registry_and_closest_match():
    six = ("wf", "com", "com1", "bug2", "alg1", "alg2")
    assert [ALGORITHMS[a] for a in six] == list(range(6))  # the study's six keep their ids
    assert set(ALGORITHMS) == set(six) | {"bug1", "distbug", "rev1", "rev2", "fused", "tangentbug", "ibug",
                                                  "policy"}
    assert sorted(ALGORITHMS.values()) == list(range(len(ALGORITHMS)))
    with pytest.raises(BugjaxError, match="did you mean 'bug2'"):
        algorithm_id("bug_2")


@pytest.mark.parametrize("side", [1, -1])
@pytest.mark.parametrize("dist", [0.3, 0.4, 0.55])
def test_wall_triangle_gives_perpendicular_distance_and_alignment(side, dist):
    ranges = wall_ranges([(-side * np.pi / 2, dist)])  # wall parallel to the heading, on `side`
    f = features(P, jnp.asarray(ranges), jnp.int32(side))
    assert abs(float(f.h) - dist) < 0.01  # Eq. C.5 (beta 60 deg vs the rays' 60.2 deg)
    assert bool(f.aligned) and not bool(f.f_lost)
    turned = wall_ranges([(-side * np.pi / 2 - side * 0.4, dist)])  # heading 0.4 rad away from it
    assert not bool(features(P, jnp.asarray(turned), jnp.int32(side)).aligned)
    other = features(P, jnp.asarray(ranges), jnp.int32(-side))  # the other side sees nothing
    assert bool(other.f_lost)


def test_forward_hits_only_within_hit_distance():
    near = wall_ranges([(0.0, P.d_ref + P.hit_margin - 0.02)])
    far = wall_ranges([(0.0, P.d_ref + P.hit_margin + 0.05)])
    st = state("com", mode=S.FORWARD)
    (hit, miss), cmd = run([(st, obs_at(near, xy=(1.0, 0.2)), KEY), (st, obs_at(far), KEY)])
    assert hit.mode == S.WALL_FOLLOWING and hit.wf_mode == S.WF_ALIGN and hit.event == S.EV_HIT
    np.testing.assert_allclose(hit.hit_xy, [1.0, 0.2])
    assert abs(hit.d_hit - np.hypot(9.0, 0.2)) < 1e-5
    assert cmd[0][0] == 0.0 and cmd[0][1] > 0  # turning in place away from the (right-side) wall
    assert miss.mode == S.FORWARD and cmd[1][0] == P.c_v and cmd[1][1] == 0.0


@pytest.mark.parametrize("side", [1, -1])
def test_following_steers_back_into_the_band(side):
    st = state("wf", mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, side=side)
    phi = -side * np.pi / 2
    cases = [(st, obs_at(wall_ranges([(phi, d)])), KEY) for d in (0.6, 0.28)]
    # heading 0.15 rad into the wall at d_ref: inside the band, aligning turns away from it
    cases.append((st, obs_at(wall_ranges([(phi + side * 0.15, P.d_ref)])), KEY))
    new, cmd = run(cases)
    assert all(n.wf_mode == S.WF_FOLLOW for n in new)
    toward, away = -side * P.omega_follow, side * P.omega_follow
    np.testing.assert_allclose(cmd[:, 0], P.c_v)
    np.testing.assert_allclose(cmd[:, 1], [toward, away, away], atol=1e-6)


def test_too_close_with_a_far_front_reading_steers_toward_the_wall():
    side = 1
    ranges = wall_ranges([(-np.pi / 2, 0.28)])
    ranges[robot.FRONT_RIGHT] = 1.9  # the wall-side front ray reads beyond front_far (1.8)
    st = state("wf", mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, side=side)
    _, cmd = run([(st, obs_at(ranges), KEY)])
    assert cmd[0][1] == -side * P.omega_follow  # study: toward the wall
    _, cmd = run([(st, obs_at(ranges), KEY)], dataclasses.replace(P, front_far=100.0))
    assert cmd[0][1] == side * P.omega_follow  # ours: away


def test_wall_ahead_is_an_inner_corner_and_lost_front_ray_an_outer_corner():
    st = state("wf", mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW)
    corner = wall_ranges([(-np.pi / 2, 0.4), (0.0, 0.45)])
    (inner, outer), cmd = run([(st, obs_at(corner), KEY), (st, obs_at(np.full(22, 2.0)), KEY)])
    assert inner.wf_mode == S.WF_ALIGN and inner.event == S.EV_INNER_CORNER and cmd[0][0] == 0
    assert outer.wf_mode == S.WF_CORNER and outer.event == S.EV_OUTER_CORNER


def test_leave_rules_per_algorithm():
    lost = np.full(22, 2.0)
    lost[robot.RIGHT] = 0.4 - robot.BODY_RADIUS  # wall beside, front ray lost: an outer corner
    common = dict(mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, hit_xy=[1.0, -1.0])
    on_line, off_line = (3.0, 0.02), (3.0, 1.0)
    items = [
        (state("com", d_hit=5.0, **common), obs_at(lost, off_line), KEY),     # free: leaves
        (state("com1", d_hit=5.0, **common), obs_at(lost, off_line), KEY),    # free, farther: stays
        (state("com1", d_hit=9.0, **common), obs_at(lost, off_line), KEY),    # free, closer: leaves
        (state("bug2", d_hit=9.0, **common), obs_at(lost, off_line), KEY),    # off the M-line: stays
        (state("bug2", d_hit=9.0, **common), obs_at(lost, on_line), KEY),     # on it, closer: leaves
        (state("bug2", d_hit=5.0, **common), obs_at(lost, on_line), KEY),     # on it, farther: stays
        (state("wf", d_hit=9.0, **common), obs_at(lost, on_line), KEY),       # never leaves
    ]
    new, _ = run(items)
    modes = [n.mode for n in new]
    assert modes == [S.ROTATE_TO_TARGET, S.WALL_FOLLOWING, S.ROTATE_TO_TARGET, S.WALL_FOLLOWING,
                     S.ROTATE_TO_TARGET, S.WALL_FOLLOWING, S.WALL_FOLLOWING]
    assert new[0].event == S.EV_LEAVE_FREE and new[4].event == S.EV_LEAVE_MLINE
    # a leave stores the current hit point
    assert new[4].n_hits == 1 and np.allclose(new[4].hits[0], [1.0, -1.0])


def test_stored_hit_point_reverses_alg1_once_per_obstacle():
    ranges = wall_ranges([(-np.pi / 2, 0.4)])
    mem = np.zeros((S.HIT_CAPACITY, 2), np.float32)
    mem[0] = [3.2, 0.1]
    common = dict(mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, hits=mem, n_hits=1, hit_xy=[0.0, 0.0],
                  d_hit=1.0)  # not closer than at H: no M-line leave here
    here = obs_at(ranges, (3.0, 0.0), yaw=0.3)
    items = [
        (state("alg1", **common), here, KEY),
        (state("alg1", reversed=True, **common), here, KEY),   # already reversed on this obstacle
        (state("alg2", fn=True, **common), here, KEY),         # false negative for this encounter
        (state("bug2", **common), here, KEY),                  # no memory
    ]
    new, cmd = run(items)
    assert new[0].mode == S.ROTATE_180 and new[0].side == -1 and new[0].reversed
    assert new[0].event == S.EV_REVERSE_KNOWN and abs(new[0].yaw_ref - 0.3) < 1e-6
    assert cmd[0][0] == 0 and cmd[0][1] > 0  # turns away from the old (right-side) wall
    assert [n.mode for n in new[1:]] == [S.WALL_FOLLOWING] * 3


def test_reversal_turn_ends_after_half_a_turn_and_one_tick_of_turn_comp():
    st = state("alg1", mode=S.ROTATE_180, side=-1, yaw_ref=0.0)
    open_ = np.full(22, 2.0)
    (mid, comp), cmd = run([(st, obs_at(open_, yaw=2.0), KEY), (st, obs_at(open_, yaw=3.1), KEY)])
    assert mid.mode == S.ROTATE_180 and comp.mode == S.ROTATE_180  # past 3.04 rad: TURN_COMP
    assert comp.comp == 1 and cmd[1][0] == 0 and cmd[1][1] == P.c_omega  # still turning
    (done,), _ = run([(comp, obs_at(open_, yaw=-3.1), KEY)])
    assert done.mode == S.WALL_FOLLOWING and done.event == S.EV_REVERSED and done.side == -1
    (direct,), _ = run([(st, obs_at(open_, yaw=3.1), KEY)], dataclasses.replace(P, turn_comp=0))
    assert direct.mode == S.WALL_FOLLOWING  # without TURN_COMP it ends at once


def test_hit_at_stored_point_reverses_direction_at_once():
    mem = np.zeros((S.HIT_CAPACITY, 2), np.float32)
    mem[0] = [2.0, 0.0]
    wall = wall_ranges([(0.0, 0.45)])
    items = [(state(a, mode=S.FORWARD, hits=mem, n_hits=1), obs_at(wall, (2.2, 0.1)), KEY)
             for a in ("alg2", "com1")]
    (alg2, com1), _ = run(items)
    assert alg2.event == S.EV_HIT_KNOWN and alg2.side == -1 and alg2.reversed
    assert com1.event == S.EV_HIT and com1.side == 1


def test_recognition_errors_follow_their_rates():
    n = 4000
    keys = jax.random.split(jax.random.PRNGKey(7), n)
    wall = wall_ranges([(0.0, 0.45)])
    noise = N.make_noise(p_fn=0.3, p_fp=0.02)
    st = state("alg2", mode=S.FORWARD)
    fn = per_key(P, st, obs_at(wall, noise=noise), keys).fn
    assert abs(float(np.mean(fn)) - 0.3) < 0.03  # one FN draw per encounter
    follow = state("alg2", mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, hit_xy=[-5.0, 0.0])
    event = per_key(P, follow, obs_at(wall_ranges([(-np.pi / 2, 0.4)]), (1.0, 0.0), noise=noise), keys).event
    rate = float(np.mean(event == S.EV_REVERSE_FP))
    assert abs(rate - 0.02) < 0.008  # a fresh FP draw every wall-following tick
    paper = N.make_noise(p_fn=0.3, p_fp=0.02, fp_model="paper")
    p_obs = obs_at(wall_ranges([(-np.pi / 2, 0.4)]), (1.0, 0.0), noise=paper)
    for tick, expected in ((40, 0.02), (41, 0.0)):  # paper model: a draw on every 10th tick only
        event = per_key(P, dataclasses.replace(follow, tick=jnp.asarray(tick, jnp.int32)), p_obs, keys).event
        rate = float(np.mean(event == S.EV_REVERSE_FP))
        assert abs(rate - expected) < 0.008, (tick, rate)


def test_paper_fp_model_reverses_on_every_drawn_fp_and_keeps_the_known_limit():
    ranges = wall_ranges([(-np.pi / 2, 0.4)])
    follow = dict(mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, hit_xy=[-5.0, 0.0], d_hit=1.0)
    here, near_h = obs_at(ranges, (1.0, 0.0), yaw=0.3), obs_at(ranges, (-4.8, 0.0))
    mem = np.zeros((S.HIT_CAPACITY, 2), np.float32)
    mem[0] = [1.2, 0.1]
    cases = [  # p_fp = 1 in every case; (state, obs, reverses under the tick model, under paper)
        (state("alg1", tick=20, **follow), here, True, True),
        (state("alg1", reversed=True, tick=20, **follow), here, False, True),   # paper: again
        (state("alg2", reversed=True, tick=20, **follow), here, False, True),
        (state("alg1", reversed=True, tick=21, **follow), here, False, False),  # no draw on tick 21
        (state("alg1", tick=21, **follow), here, True, False),
        (state("alg1", tick=20, **follow), near_h, False, False),               # at H: never
        (state("bug2", tick=20, **follow), here, False, False),                 # no memory
        (state("com1", tick=20, **follow), here, False, False),
        (state("alg1", reversed=True, tick=21, hits=mem, n_hits=1, **follow), here, False, False),  # known, used
        (state("alg1", tick=21, hits=mem, n_hits=1, **follow), here, True, True),  # known: reverses
    ]
    for model, column in (("tick", 2), ("paper", 3)):
        noise = N.make_noise(p_fp=1.0, fp_model=model)
        items = [(st, dataclasses.replace(ob, noise=noise), KEY) for st, ob, *_ in cases]
        new, _ = run(items)
        assert [bool(n.mode == S.ROTATE_180) for n in new] == [c[column] for c in cases], model
        assert all(n.tick == c[0].tick + 1 for n, c in zip(new, cases))  # step counts its ticks
        assert new[9].event == S.EV_REVERSE_KNOWN and new[9].reversed  # the known limit holds in both
        assert new[0].event == S.EV_REVERSE_FP and new[0].side == -1 and abs(new[0].yaw_ref - 0.3) < 1e-6
        # an FP reversal uses up the once-per-obstacle allowance under the tick model only
        assert bool(new[0].reversed) == (model == "tick")
        if model == "paper":
            assert new[1].event == new[2].event == S.EV_REVERSE_FP and new[1].side == -1


def test_first_turn_goes_away_from_the_wall_side_then_the_short_way():
    open_ = np.full(22, 2.0)
    target_left = obs_at(open_, yaw=-0.5)  # bearing +0.5: the short way is counter-clockwise
    items = [(state(a, side=side, init_side=side), target_left, KEY) for a in ("com", "bug2") for side in (1, -1)]
    items.append((state("com", side=-1, first_turn=False), target_left, KEY))
    new, cmd = run(items)
    np.testing.assert_allclose(cmd[:4, 1], [P.c_omega, -P.c_omega] * 2)  # study: away from the wall
    assert cmd[4, 1] == P.c_omega  # after the first turn: toward the target
    _, short = run(items[:4], dataclasses.replace(P, first_turn=1))
    np.testing.assert_allclose(short[:, 1], P.c_omega)


def test_rotate_to_target_turns_toward_it_and_goes_forward_when_facing():
    open_ = np.full(22, 2.0)
    st = state("bug2", mode=S.ROTATE_TO_TARGET, side=-1, init_side=1, reversed=True, first_turn=False)
    target_left = obs_at(open_, yaw=-0.5)
    facing = obs_at(open_, yaw=0.02)
    (turning, ahead), cmd = run([(st, target_left, KEY), (st, facing, KEY)])
    assert turning.mode == S.ROTATE_TO_TARGET and cmd[0][0] == 0 and cmd[0][1] > 0
    assert ahead.mode == S.FORWARD and ahead.event == S.EV_FACING
    assert ahead.side == 1 and not ahead.reversed  # the initial direction is restored


def test_hit_point_memory_flags_overflow():
    hits = jnp.zeros((2, 2))
    n, over = jnp.int32(0), jnp.asarray(False)
    for i in range(3):
        hits, n, over = hitpoints.append(hits, n, over, jnp.array([i, i], jnp.float32), jnp.asarray(True))
    assert int(n) == 2 and bool(over)
    np.testing.assert_allclose(hits, [[0, 0], [1, 1]])
    assert bool(hitpoints.matches(hits, n, jnp.array([1.3, 0.8]), 0.5))
    assert not bool(hitpoints.matches(hits, jnp.int32(1), jnp.array([1.3, 0.8]), 0.5))


def test_one_program_runs_every_algorithm():
    """Every algorithm in one compiled step, dispatched by its id whatever the batch order: in free
    space all head for the target alike; a wall 0.45 m ahead blocks the Com family (and I-Bug),
    which start to follow it turning in place, while the M-line and other bugs drive on."""
    wall = obs_at(wall_ranges([(0.0, 0.45)]))
    free = obs_at(np.full(robot.N_RAYS, robot.RANGE_MAX))
    items = [(init_state(i, START, TARGET), wall, KEY) for i in ALGORITHMS.values()]
    before = STEP._cache_size()
    new, cmd = run(items)
    back, back_cmd = run(items[::-1])
    open_new, open_cmd = run([(s, free, k) for s, _, k in items])
    assert STEP._cache_size() - before <= 1
    np.testing.assert_array_equal(back_cmd[::-1], cmd)  # the same per algorithm in either order
    for a, b in zip(new, back[::-1]):
        for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)):
            np.testing.assert_array_equal(x, y)  # NaN where NaN
    bug = np.array([name != "policy" for name in ALGORITHMS])  # the learned policy drives by its weights
    assert all(int(n.mode) == S.FORWARD and int(n.event) == S.EVENTS.index("heading toward target")
               for n, b in zip(open_new, bug) if b)
    np.testing.assert_allclose(open_cmd[bug], np.tile([P.c_v, 0.0], (bug.sum(), 1)))
    blocked = {name for name, n in zip(ALGORITHMS, new) if int(n.event) == S.EV_BLOCKED}
    assert blocked == {"com", "com1", "ibug"}
    for name, n, c in zip(ALGORITHMS, new, cmd):
        if name == "policy":
            continue
        if name in blocked:
            assert int(n.mode) == S.WALL_FOLLOWING and c[0] == 0.0 and c[1] > 0.5, name
        else:
            assert int(n.mode) == S.FORWARD and np.allclose(c, [P.c_v, 0.0]), name


def test_corner_reach_arcs_at_once_around_a_far_wall_end():
    from bugjax._src.control.wall_following import around_corner

    side = jnp.int32(1)  # wall on the right: the arc turns clockwise (omega < 0)
    near, far = jnp.array([0.6, -0.45]), jnp.array([1.6, -0.45])
    shipped, capped = ControlParams(), dataclasses.replace(ControlParams(), corner_reach=1.0)
    for params in (shipped, capped):  # a near end is driven to, straight, either way
        assert np.allclose(around_corner(params, side, near, 0.4), (params.c_v, 0.0))
    assert np.allclose(around_corner(shipped, side, far, 0.4), (shipped.c_v, 0.0))  # shipped: straight on
    v, w = around_corner(capped, side, far, 0.4)
    assert np.isclose(v, capped.c_v) and np.isclose(w, -capped.c_v / 0.4)  # capped: the arc at once


def test_wall_line_hit_sees_an_oblique_wall_the_nearest_reading_misses():
    from bugjax._src.control.obs import FAR, wall_distance

    head_on = wall_ranges([(0.0, 0.45)])
    oblique = wall_ranges([(1.2, 0.45)])  # wall 69 deg to the left: the wedge sees it at a slant
    glimpse = wall_ranges([(1.75, 0.45)])  # only a few rays of the wedge reach it
    d = [float(wall_distance(jnp.asarray(r[robot.FRONT]), P.ray_offset)) for r in (head_on, oblique, glimpse)]
    assert abs(d[0] - 0.45) < 0.01 and d[1] < P.d_ref + P.hit_margin and d[2] == FAR
    assert oblique[robot.FRONT].min() + P.ray_offset > P.d_ref + P.hit_margin  # nearest reading: no hit
    st = state("com", mode=S.FORWARD, first_turn=False)
    items = [(st, obs_at(r), KEY) for r in (oblique, glimpse)]
    (study, few), _ = run(items)
    (nearest, _), _ = run(items, dataclasses.replace(P, hit_model=1))
    assert study.event == S.EV_HIT and few.mode == S.FORWARD and nearest.mode == S.FORWARD
    # bug2 hits only below d_ref (study bug_2_controller), the others below d_ref + 0.1
    mid = obs_at(wall_ranges([(0.0, P.d_ref + 0.05)]))
    new, _ = run([(state(a, mode=S.FORWARD, first_turn=False), mid, KEY) for a in ("bug2", "alg1")])
    assert [n.mode for n in new] == [S.FORWARD, S.WALL_FOLLOWING]


def test_study_corner_goes_straight_then_arcs_with_the_side_reading_plus_a_quarter():
    side = -1  # wall on the left, as the study
    rs = 0.42
    lost = np.full(22, 2.0)
    lost[robot.LEFT] = rs + 0.03 - robot.BODY_RADIUS
    st = state("wf", mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, side=side, prev_rs=rs, prev_yaw=0.2)
    (corner,), cmd = run([(st, obs_at(lost, yaw=0.2), KEY)])
    assert corner.wf_mode == S.WF_CORNER and corner.event == S.EV_OUTER_CORNER
    np.testing.assert_allclose(corner.man, [P.corner_straight, rs + P.corner_extra, 0.2], atol=1e-6)
    assert corner.timer == 0 and tuple(cmd[0]) == (P.c_v, 0.0)  # straight first
    n_straight = int(np.ceil(P.corner_straight / (P.c_v * 0.1) - 1e-6))
    later = [dataclasses.replace(jax.tree.map(jnp.asarray, corner), timer=jnp.int32(t)) for t in (n_straight - 2, n_straight)]
    _, cmd = run([(s_, obs_at(lost, yaw=0.2), KEY) for s_ in later])
    assert cmd[0][1] == 0.0  # still straight after 0.77 m
    np.testing.assert_allclose(cmd[1], [P.c_v, P.c_v / (rs + P.corner_extra)], rtol=1e-5)  # arc toward the wall
    # the ours variant tracks the wall end instead: E behind the robot -> the arc at once
    tracked = dataclasses.replace(P, corner_model=1)
    _, cmd = run([(st, obs_at(lost, yaw=0.2), KEY)], tracked)
    np.testing.assert_allclose(cmd[0], [P.c_v, P.c_v / P.corner_radius], rtol=1e-5)


def test_study_corner_realigns_only_within_its_heading_window():
    side = -1
    aligned = obs_at(wall_ranges([(np.pi / 2, 0.4)]), yaw=1.0)
    base = dict(mode=S.WALL_FOLLOWING, wf_mode=S.WF_CORNER, side=side)
    items = [(state("wf", man=[0.8, 0.65, 1.0 - turn], **base), aligned, KEY) for turn in (1.3, 1.7)]
    new, _ = run(items)
    assert [n.wf_mode for n in new] == [S.WF_FOLLOW, S.WF_CORNER]
    new, _ = run(items, dataclasses.replace(P, corner_turn_max=10.0))
    assert [n.wf_mode for n in new] == [S.WF_FOLLOW, S.WF_FOLLOW]


def test_study_corner_window_does_not_wrap_across_the_seam():
    """The study's window compares its two headings in [-pi, pi] as they are (``wall_following.py``
    line 115 at ``bc4fee7``): a 0.38 rad turn across the seam at heading west reads as 5.9 rad and
    the arc goes on; the wrapped difference (``corner_wrap`` 1) ends it. An unwrapped encoder
    heading away from the seam counts as its wrapped value under both."""
    base = dict(mode=S.WALL_FOLLOWING, wf_mode=S.WF_CORNER, side=-1)
    aligned = wall_ranges([(np.pi / 2, 0.4)])
    cases = [(3.0, -2.9), (-2.9, 3.0), (0.0, 0.5 + 2 * np.pi)]  # (heading before the loss, now)
    items = [(state("wf", man=[0.8, 0.65, before], **base), obs_at(aligned, yaw=now), KEY) for before, now in cases]
    assert P.corner_wrap == 0
    study, _ = run(items)
    ours, _ = run(items, dataclasses.replace(P, corner_wrap=1))
    assert [n.wf_mode for n in study] == [S.WF_CORNER, S.WF_CORNER, S.WF_FOLLOW]
    assert [n.wf_mode for n in ours] == [S.WF_FOLLOW, S.WF_FOLLOW, S.WF_FOLLOW]
    assert [int(n.event) for n in ours] == [S.EV_ALIGNED] * 3


def test_leave_manoeuvre_per_algorithm():
    side = -1
    lost = np.full(22, 2.0)
    lost[robot.LEFT] = 0.4 - robot.BODY_RADIUS
    common = dict(mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, side=side, init_side=side, hit_xy=[1.0, -1.0],
                  d_hit=20.0, first_turn=False)
    wall_side = obs_at(lost, (3.0, 0.0), yaw=-0.6)  # target 0.6 rad to the left: on the wall side
    on_line = obs_at(lost, (3.0, 0.0), yaw=-0.6)
    items = [(state(a, **common), wall_side, KEY) for a in ("com", "com1", "alg2")]
    items.append((state("bug2", **common), on_line, KEY))
    new, cmd = run(items)
    assert all(n.mode == S.ROTATE_TO_TARGET for n in new)
    assert [bool(n.arc) for n in new] == [True, True, True, False]
    radii = [n.man[1] for n in new[:3]]
    np.testing.assert_allclose(radii, [P.leave_radius_com, P.leave_radius_com1, P.leave_radius_alg2])
    np.testing.assert_allclose([n.man[0] for n in new[:3]], [0.805, 0.7, 0.805], atol=1e-6)
    assert all(tuple(c) == (P.c_v, 0.0) for c in cmd[:3])  # straight first
    assert cmd[3][0] == 0 and cmd[3][1] > 0  # bug2 turns in place toward the target
    # bug2 ignores walls while turning; com goes back to following without a new hit point
    wall = obs_at(wall_ranges([(0.0, 0.42)]), (3.0, 0.0), yaw=-0.6)
    rot = dict(mode=S.ROTATE_TO_TARGET, side=side, hit_xy=[1.0, -1.0], d_hit=20.0, first_turn=False)
    (b2, com), _ = run([(state("bug2", **rot), wall, KEY), (state("com", **rot), wall, KEY)])
    assert b2.mode == S.ROTATE_TO_TARGET
    assert com.mode == S.WALL_FOLLOWING and com.event == S.EV_BLOCKED
    np.testing.assert_allclose(com.hit_xy, [1.0, -1.0])
    assert com.d_hit == 20.0


def test_study_m_line_is_a_slope_window_tighter_for_alg1():
    lost = np.full(22, 2.0)
    lost[robot.RIGHT] = 0.4 - robot.BODY_RADIUS
    common = dict(mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, hit_xy=[1.0, -1.0], d_hit=9.0, first_turn=False)
    # TARGET (10, 0) from START (0, 0): slope 0. At (3, y) the slope to the target is -y / 7.
    at = {y: obs_at(lost, (3.0, y)) for y in (0.35, 0.08, -0.05)}  # slopes -0.05, -0.011, +0.007
    items = [(state(a, **common), at[y], KEY) for a in ("bug2", "alg1") for y in (0.35, 0.08, -0.05)]
    items.append((state("bug2", **common), obs_at(lost, (10.5, 0.0)), KEY))  # past the target along x
    new, _ = run(items)
    left = [n.mode == S.ROTATE_TO_TARGET for n in new]
    assert left == [True, True, True, False, True, True, False]
    # ours: within mline_tol (0.1 m) of the segment
    new, _ = run(items, dataclasses.replace(P, mline_model=1))
    assert [n.mode == S.ROTATE_TO_TARGET for n in new] == [False, True, True, False, True, True, False]


def test_alg1_reversal_wins_over_a_leave_and_alg2_leave_wins_over_a_reversal():
    lost = np.full(22, 2.0)
    lost[robot.RIGHT] = 0.4 - robot.BODY_RADIUS
    mem = np.zeros((S.HIT_CAPACITY, 2), np.float32)
    mem[0] = [3.2, 0.1]
    common = dict(mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, hits=mem, n_hits=1, hit_xy=[0.0, -2.0],
                  d_hit=9.0, first_turn=False)
    here = obs_at(lost, (3.0, 0.0))  # on the M-line, closer, free, and at a stored hit point
    (alg1, alg2), _ = run([(state("alg1", **common), here, KEY), (state("alg2", **common), here, KEY)])
    assert alg1.mode == S.ROTATE_180 and alg1.event == S.EV_REVERSE_KNOWN
    assert alg2.mode == S.ROTATE_TO_TARGET and alg2.n_hits == 2


@pytest.mark.slow  # two 800-tick MuJoCo C episodes; .ci/run runs it with -m slow
def test_wall_following_stays_on_the_wall_with_the_study_corner():
    """Arena seed 10 of the earlier generator (``envgen.spec.BUGJAX_V1``): with the shipped
    controller before the study-code pass (ours: the tracked corner, wall on the right, forward
    start), WF reached the target by driving 1.6 m toward a wall end it lost while turning in place;
    the study's corner (straight 0.805 m, then the arc) keeps it on the wall."""
    from bugjax._src.rollout import run_episode
    from envgen.generate import generate
    from envgen.spec import BUGJAX_V1, ArenaSpec

    arena = generate(ArenaSpec(**BUGJAX_V1), 10)
    ours = dataclasses.replace(P, corner_model=1, wall_side=1, wf_start=1, beta=np.pi / 2 - 0.52,
                               omega_follow=0.3, align_bias=0.0, front_far=100.0, corner_turn_max=100.0)
    before = run_episode(arena, "wf", ticks=800, cparams=ours)
    study = run_episode(arena, "wf", ticks=800)
    assert before.summary["success"] and not study.summary["success"]
    assert study.summary["final_distance"] > 1.5
