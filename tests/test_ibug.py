"""I-Bug and its beacon: the intensity is read at the true position with the distance model's noise
(odometry drift leaves it alone), the leave at a local maximum above the hit point's intensity
(synthetic readings, one compiled step), and on a hand-made box (MuJoCo C) the leave at the
boundary's point nearest the beacon."""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax._src import noise as N
from bugjax._src import robot
from bugjax._src.control import BUILTIN, ControlParams, init_state, make_obs
from bugjax._src.control import params as CP
from bugjax._src.control import state as S
from bugjax._src.rollout import core
from bugjax._src.rollout.mujoco import _tick, noise_batch
from envgen.arena import from_boxes

from conftest import LOCKSTEP, stacked

P = ControlParams()
IB = BUILTIN.id("ibug")
SPEC = BUILTIN.spec("ibug")
LEAVE = BUILTIN.event_code(SPEC, SPEC.leave_event)
KEY = jax.random.PRNGKey(0)
START, TARGET = np.array([0.0, 0.0]), np.array([10.0, 0.0])


def test_intensity_falls_with_the_true_distance_with_the_distance_noise():
    """The distance implied by many noisy readings at 5 m has mean 5 and the noise's sigma."""
    keys = jax.random.split(jax.random.PRNGKey(1), 4000)
    noise = N.make_noise(distance_sigma=0.5)
    read = jax.vmap(lambda k: N.measured_intensity(noise, k, jnp.zeros(2), jnp.array([3.0, 4.0])))(keys)
    implied = np.sqrt(1.0 / np.asarray(read, np.float64) - 1.0)
    assert implied.mean() == pytest.approx(5.0, abs=0.03) and implied.std() == pytest.approx(0.5, rel=0.05)
    near, far = (float(N.measured_intensity(N.make_noise(), KEY, jnp.zeros(2), jnp.array([d, 0.0])))
                 for d in (1.0, 2.0))
    assert 1.0 > near > far > 0.0


ADVANCE = _tick(BUILTIN)  # the MuJoCo C runner's compiled tick (core.advance, vmapped), conftest.lockstep's


def test_the_rollout_reads_the_beacon_at_the_true_position_not_the_estimate():
    """Two ticks at the same true pose with different odometry errors: the measured distance
    differs, the intensity I-Bug sees does not; distance noise changes it with the seed."""
    def tick(odo_err, noise, seed=0):
        es = core.begin(IB, (0.0, 0.0), (4.0, 0.0), N.episode_key(0, seed), -1, registry=BUILTIN)
        es = dataclasses.replace(es, tick=jnp.int32(5), odo_err=jnp.asarray(odo_err, jnp.float32))
        # one compiled tick of the episode core, as both runners call it: the MuJoCo C runner's own,
        # its arguments laid out as run_episodes lays them out (the lockstep batch, this episode in each)
        b = LOCKSTEP
        nxt, _, rec = ADVANCE(CP.batched(P, b), noise_batch(noise, b), stacked([es] * b), np.zeros((b, 3)),
                              np.full((b, 22), 2.0), np.ones(b), np.zeros((b, 2)), crossed=np.zeros(b, np.int32))
        return float(rec.distance[0]), float(nxt.ctrl.extra["ibug"]["prev"][0])

    exact = N.make_noise()
    d0, i0 = tick((0.0, 0.0), exact)
    d1, i1 = tick((2.0, 0.0), exact)
    assert d1 == pytest.approx(2.0) and d0 == pytest.approx(4.0) and i1 == i0 == pytest.approx(1 / 17)
    noisy = N.make_noise(distance_sigma=0.5)
    assert len({tick((0.0, 0.0), noisy, seed)[1] for seed in range(3)}) == 3


def state(extra, **changes):
    st = init_state(IB, START, TARGET, side=-1)
    own = {k: jnp.asarray(v, st.extra["ibug"][k].dtype) for k, v in extra.items()}
    st = dataclasses.replace(st, first_turn=jnp.asarray(False), extra=dict(st.extra, ibug=own))
    return dataclasses.replace(st, **{k: jnp.asarray(v, getattr(st, k).dtype) for k, v in changes.items()})


def test_leaves_at_a_local_intensity_maximum_above_the_hit_points(step_batch):
    wf = dict(mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, hit_xy=(-3.0, 0.0))
    side_wall = np.full(22, robot.RANGE_MAX)
    side_wall[robot.LEFT] = 0.3
    cases = [  # (i_hit, prev, rising) and the intensity now
        (dict(i_hit=0.10, prev=0.30, rising=True), 0.29),   # fell after a rise, above i_H: leave
        (dict(i_hit=0.35, prev=0.30, rising=True), 0.29),   # a maximum below i_H: stay
        (dict(i_hit=0.10, prev=0.30, rising=False), 0.29),  # still falling: stay
        (dict(i_hit=0.10, prev=0.30, rising=True), 0.30),   # level (turning in place): stay
        (dict(i_hit=0.10, prev=0.30, rising=True), 0.31),   # still rising: stay
    ]
    items = [(state(x, **wf), make_obs(jnp.asarray(side_wall, jnp.float32), jnp.zeros(2, jnp.float32), 0.0,
                                       jnp.asarray(TARGET, jnp.float32), 10.0, now)) for x, now in cases]
    new, _ = step_batch(items)
    assert [int(n.mode) for n in new] == [S.ROTATE_TO_TARGET] + [S.WALL_FOLLOWING] * 4
    assert int(new[0].event) == LEAVE
    assert [bool(n.extra["ibug"]["rising"]) for n in new] == [False, False, False, True, True]


def test_a_hit_stores_the_intensity_there_and_forgets_the_rise(step_batch):
    ahead = np.full(22, robot.RANGE_MAX)
    ahead[robot.FRONT] = 0.3  # a wall ahead: a hit
    st = state(dict(i_hit=0.0, prev=0.2, rising=True), mode=S.FORWARD)
    [new], _ = step_batch([(st, make_obs(jnp.asarray(ahead, jnp.float32), jnp.zeros(2, jnp.float32), 0.0,
                                         jnp.asarray(TARGET, jnp.float32), 10.0, 0.25))])
    assert int(new.event) == S.EV_HIT and float(new.extra["ibug"]["i_hit"]) == 0.25
    assert not bool(new.extra["ibug"]["rising"])


def border(size, t=0.1):
    h = size / 2
    return [[0, h - t / 2, h, t / 2], [0, -h + t / 2, h, t / 2], [h - t / 2, 0, t / 2, h], [-h + t / 2, 0, t / 2, h]]


def test_leaves_a_box_where_its_boundary_is_nearest_the_beacon(lockstep):
    """Start and beacon on a line 0.3 m above a 2 x 2 m box's centre: I-Bug follows the left face
    down (wall on the left), the bottom and up the right face, and leaves for good where the
    right face is nearest the beacon (y = 0.3); every leave is closer than the hit point."""
    arena = from_boxes(border(10.0) + [[0.0, 0.0, 1.0, 1.0]], [-4.0, 0.3], [4.0, 0.3], size=10.0)
    [r] = lockstep([(arena, "ibug", None, 0)], ticks=1000)
    assert r.summary["success"]
    pose, ev = r.records.pose, r.records.event
    dist = np.hypot(*(pose[:, :2] - np.array([4.0, 0.3])).T)
    hit = int(np.flatnonzero(ev == S.EV_HIT)[0])
    leaves = np.flatnonzero(ev == LEAVE)
    assert np.all(dist[leaves] < dist[hit])
    x, y = pose[leaves[-1], :2]
    assert x > 1.3 and abs(y - 0.3) < 0.3
    assert pose[:, 1].min() < -1.3  # it went round by the bottom
