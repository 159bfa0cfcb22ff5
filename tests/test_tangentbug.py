"""TangentBug: the tangent node it heads for, the switch to boundary following when the heuristic
distance stops decreasing, the leave when d_reach drops below d_followed (synthetic readings
cast from boxes, one compiled step), and on hand-made arenas (MuJoCo C) the short way round a
short wall, shorter than Bug2, and a leave before the M-line at the end of a long wall."""

from __future__ import annotations

import dataclasses

import jax.numpy as jnp
import numpy as np
import pytest

from bugjax._src import robot
from bugjax._src.control import BUILTIN, ControlParams, init_state, make_obs
from bugjax._src.control import state as S
from envgen.arena import from_boxes

P = ControlParams()
TB = BUILTIN.id("tangentbug")
TARGET = np.array([6.0, 0.0])
LEAVE = BUILTIN.event_code(BUILTIN.spec("tangentbug"), BUILTIN.spec("tangentbug").leave_event)


def cast(boxes, xy=(0.0, 0.0), yaw=0.0):
    """Perimeter ranges (22,) of a robot at ``xy``, ``yaw`` among boxes ``(cx, cy, hx, hy)``."""
    out = np.full(robot.N_RAYS, robot.RANGE_MAX)
    for i, a in enumerate(robot.RAY_ANGLES + yaw):
        u = np.array([np.cos(a), np.sin(a)])
        o = np.asarray(xy) + robot.BODY_RADIUS * u
        for cx, cy, hx, hy in boxes:
            with np.errstate(divide="ignore", invalid="ignore"):
                t1 = (np.array([cx - hx, cy - hy]) - o) / u
                t2 = (np.array([cx + hx, cy + hy]) - o) / u
            lo, hi = np.nanmax(np.minimum(t1, t2)), np.nanmin(np.maximum(t1, t2))
            if lo <= hi and lo > 0:
                out[i] = min(out[i], lo)
    return np.minimum(out, robot.RANGE_MAX)


def obs_at(ranges, xy=(0.0, 0.0), yaw=0.0, target=TARGET):
    d = float(np.linalg.norm(np.asarray(target) - np.asarray(xy)))
    return make_obs(jnp.asarray(ranges, jnp.float32), jnp.asarray(xy, jnp.float32), yaw,
                    jnp.asarray(target, jnp.float32), d)


def state(mode=S.FORWARD, extra=None, **changes):
    st = init_state(TB, (0.0, 0.0), TARGET, side=-1)
    own = dict(st.extra["tangentbug"], **{k: jnp.asarray(v, st.extra["tangentbug"][k].dtype)
                                          for k, v in (extra or {}).items()})
    st = dataclasses.replace(st, mode=jnp.int32(mode), first_turn=jnp.asarray(False),
                             extra=dict(st.extra, tangentbug=own))
    return dataclasses.replace(st, **{k: jnp.asarray(v, getattr(st, k).dtype) for k, v in changes.items()})


def wall(y0, y1, x=1.5):
    return [(x, (y0 + y1) / 2, 0.05, (y1 - y0) / 2)]


def test_heads_for_the_tangent_node_with_the_least_heuristic_distance(step_batch):
    cases = [wall(-1.5, 0.3), wall(-0.3, 1.5),  # one end in view: pass it
             wall(-0.5, 0.7), wall(-0.7, 0.5),  # both ends in view: the one with the lower d(x,n) + d(n,T)
             []]                               # nothing in the way: T itself
    new, cmd = step_batch([(state(), obs_at(cast(b))) for b in cases])
    aims = [float(n.extra["tangentbug"]["aim"]) for n in new]
    sides = [int(n.extra["tangentbug"]["side"]) for n in new]
    assert aims[0] > 0.2 and aims[2] < -0.2 and aims[1] < -0.2 and aims[3] > 0.2 and abs(aims[4]) < 1e-3
    assert sides[:4] == [1, -1, -1, 1] and sides[4] == 0  # the wall stays on the side it is passed
    assert all(n.mode == S.FORWARD for n in new)
    assert np.all(np.sign(cmd[:4, 1]) == np.sign(aims[:4]))
    # it drives toward a node in the wedge and turns in place toward one outside it
    assert np.all(cmd[[0, 1, 4], 0] == P.c_v) and np.all(cmd[[2, 3], 0] == 0.0) and min(-aims[2], aims[3]) > 0.52
    # the node is the wall's end moved off it by the clearance d_ref
    sub = new[0].extra["tangentbug"]["sub"]
    assert new[0].extra["tangentbug"]["held"] and 0.3 + 0.25 < sub[1] < 0.3 + P.d_ref + 0.1


def test_boundary_following_starts_when_the_heuristic_distance_stops_decreasing(step_batch):
    """Heading for a free T the heuristic is d(x, T) = 6: a least value 0.15 below starts boundary
    following (no wall anywhere), 0.05 below does not, nor does a new node (the chosen point
    jumped)."""
    free = obs_at(cast([]))
    items = [(state(extra={"best": 5.85, "goal": TARGET}), free),
             (state(extra={"best": 5.95, "goal": TARGET}), free),
             (state(extra={"best": 5.85, "goal": (3.0, 3.0)}), free)]
    new, _ = step_batch(items)
    assert [int(n.mode) for n in new] == [S.WALL_FOLLOWING, S.FORWARD, S.FORWARD]
    assert new[0].event == S.EV_HIT and np.isinf(new[0].extra["tangentbug"]["best"])
    assert float(new[1].extra["tangentbug"]["best"]) == pytest.approx(5.95)
    assert float(new[2].extra["tangentbug"]["best"]) == pytest.approx(6.0, abs=1e-4)  # restarted


def test_leaves_when_d_reach_drops_below_d_followed(step_batch):
    """A wall on the left, the target ahead-right: the free right rays reach points closer to it
    than the wall seen now (d_followed 2.5 before this tick): leave; with d_followed 1.0, or
    within ``leave_min_dist`` of H, stay."""
    target = (3.0, -1.5)
    ranges = cast([(0.0, 0.45, 5.0, 0.05)])
    ob = obs_at(ranges, target=target)
    common = dict(wf_mode=S.WF_FOLLOW, hit_xy=(-3.0, 0.0), target_xy=target)
    items = [(state(S.WALL_FOLLOWING, extra={"dfol": 2.5}, **common), ob),
             (state(S.WALL_FOLLOWING, extra={"dfol": 1.0}, **common), ob),
             (state(S.WALL_FOLLOWING, extra={"dfol": 2.5}, **dict(common, hit_xy=(-0.3, 0.0))), ob)]
    new, _ = step_batch(items)
    assert [int(n.mode) for n in new] == [S.ROTATE_TO_TARGET, S.WALL_FOLLOWING, S.WALL_FOLLOWING]
    assert new[0].event == LEAVE
    # d_followed is tracked while following: the nearest sensed wall point to the target now
    assert float(new[1].extra["tangentbug"]["dfol"]) == 1.0 and 1.5 < float(new[2].extra["tangentbug"]["dfol"]) < 2.5


def border(size, t=0.1):
    h = size / 2
    return [[0, h - t / 2, h, t / 2], [0, -h + t / 2, h, t / 2], [h - t / 2, 0, t / 2, h], [-h + t / 2, 0, t / 2, h]]


# A thin wall across the straight line with its near end above (up) or below (down) the line,
# and a long wall (ends 2.5 m above and 3.5 m below the line) that shows no end until followed.
ARENAS = {
    "up": from_boxes(border(10.0) + [[0.0, -1.2, 0.05, 1.8]], [-3.5, 0.0], [3.5, 0.0], size=10.0),
    "down": from_boxes(border(10.0) + [[0.0, 1.2, 0.05, 1.8]], [-3.5, 0.0], [3.5, 0.0], size=10.0),
    "long": from_boxes(border(10.0) + [[0.0, -0.5, 0.05, 3.0]], [-3.5, 0.0], [3.5, 0.0], size=10.0),
}


@pytest.fixture(scope="module")
def episodes(lockstep):
    runs = [("up", "tangentbug"), ("down", "tangentbug"), ("up", "bug2"), ("long", "tangentbug"), ("long", "bug2")]
    return dict(zip(runs, lockstep([(ARENAS[a], alg, None, 0) for a, alg in runs], ticks=1200)))


def test_goes_round_a_short_wall_the_short_way_and_shorter_than_bug2(episodes):
    up, down, bug2 = episodes["up", "tangentbug"], episodes["down", "tangentbug"], episodes["up", "bug2"]
    assert up.summary["success"] and down.summary["success"] and bug2.summary["success"]
    y_up, y_down = up.records.pose[:, 1], down.records.pose[:, 1]
    assert y_up.max() > 0.6 and y_up.min() > -0.3  # over the end at y = 0.6
    assert y_down.min() < -0.6 and y_down.max() < 0.3  # under the end at y = -0.6
    assert bug2.records.pose[:, 1].min() < -3.0  # Bug2 keeps its side: round the far end
    assert up.summary["path_length"] < 0.6 * bug2.summary["path_length"]


def test_follows_a_long_wall_and_leaves_at_its_end_before_the_m_line(episodes):
    tb, bug2 = episodes["long", "tangentbug"], episodes["long", "bug2"]
    assert tb.summary["success"] and bug2.summary["success"]
    ev = tb.records.event
    first_hit = int(np.flatnonzero(ev == S.EV_HIT)[0])
    # boundary following began as the heuristic rose (the wall's ends out of range), not at a wall ahead
    assert tb.records.ranges[first_hit, robot.FRONT].min() + robot.BODY_RADIUS > P.d_ref + P.hit_margin + 0.5
    leave = int(np.flatnonzero(ev == LEAVE)[0])
    x, y = tb.records.pose[leave, :2]
    # at the end it went round (y = 2.5 or -3.5: both range ends look alike when it starts), still
    # on the start's side, where Bug2 waits for the M-line on the far side
    assert (y > 2.3 or y < -3.3) and x < 0.3
    assert tb.summary["path_length"] < bug2.summary["path_length"] - 1.0
