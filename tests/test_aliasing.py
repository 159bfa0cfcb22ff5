"""The aliasing false-positive model: the signature stored with a hit point (taken once aligned
with the wall, stored at the leave), the FP rate scaled by the similarity (binomial bounds over
many keys) and its measured mean rate, against the flat ``tick`` model."""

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
    hitpoints,
    init_state,
    make_obs,
)
from bugjax._src.control import state as S

from conftest import per_key

TARGET = jnp.array([10.0, 0.0])
KEYS = jax.random.split(jax.random.PRNGKey(11), 4000)


def aligned(side_reading=0.3):
    """Readings with a wall on the left, the robot aligned to it (r_f cos(beta) = r_s)."""
    r = np.full(robot.N_RAYS, robot.RANGE_MAX, np.float32)
    r[robot.LEFT] = side_reading
    r[robot.FRONT_LEFT] = 2 * (side_reading + robot.BODY_RADIUS) - robot.BODY_RADIUS
    return jnp.asarray(r)


def wall_ahead(distance=0.35):
    """Readings of a flat wall ``distance`` ahead of the centre (a hit)."""
    r = np.full(robot.N_RAYS, robot.RANGE_MAX, np.float32)
    ang = robot.RAY_ANGLES[robot.FRONT]
    r[robot.FRONT] = np.minimum(distance / np.cos(ang) - robot.BODY_RADIUS, robot.RANGE_MAX)
    return jnp.asarray(r)


def obs(ranges, xy=(0.0, 0.0), distance=10.0, noise=None):
    return make_obs(ranges, jnp.asarray(xy, jnp.float32), 0.0, TARGET, distance, noise=noise)


def following(signature, algorithm="alg2"):
    """Wall following far from H, one stored hit point far away with ``signature``."""
    st = init_state(ALGORITHMS[algorithm], jnp.zeros(2), TARGET, side=-1)
    return dataclasses.replace(
        st, mode=jnp.int32(S.WALL_FOLLOWING), wf_mode=jnp.int32(S.WF_FOLLOW), first_turn=jnp.asarray(False),
        hit_xy=jnp.array([-5.0, -5.0]), d_hit=jnp.float32(0.0),
        hits=st.hits.at[0].set(jnp.array([5.0, 5.0])), sigs=st.sigs.at[0].set(signature), n_hits=jnp.int32(1))


def fp_reversals(noise, st, ranges):
    """FP reversals of ``st`` stepped once per key (``conftest.per_key``) and the new states."""
    new = per_key(ControlParams(), st, obs(ranges, noise=noise), KEYS)
    return np.asarray(new.event) == S.EV_REVERSE_FP, new


@pytest.mark.parametrize("algorithm", ["alg1", "alg2"])
def test_fp_rate_scales_with_the_similarity_to_a_stored_signature(algorithm):
    p, scale = 0.5, 0.1
    here = aligned()
    params = N.make_noise(p_fp=p, fp_model="aliasing", alias_scale=scale)
    n = len(KEYS)
    for offset, sim in ((0.0, 1.0), (scale, np.exp(-1.0))):  # rms difference 0 and one scale
        rev, new = fp_reversals(params, following(here + offset, algorithm), here)
        assert abs(rev.sum() - n * p * sim) < 4.5 * np.sqrt(n * p * sim * (1 - p * sim)), (offset, rev.sum())
        np.testing.assert_allclose(np.asarray(new.fp_mass), p * sim, rtol=1e-5)  # the measured rate
        assert np.all(np.asarray(new.wf_ticks) == 1)
    rev, _ = fp_reversals(params, following(here + 1.0, algorithm), here)
    assert rev.sum() <= 2  # nothing alike (similarity e^-10): almost never
    flat = N.make_noise(p_fp=p, fp_model="tick")
    rev, new = fp_reversals(flat, following(here + 1.0, algorithm), here)
    assert abs(rev.sum() - n * p) < 4.5 * np.sqrt(n * p * (1 - p))  # the flat model ignores signatures
    np.testing.assert_allclose(np.asarray(new.fp_mass), p)


def test_aliasing_needs_a_stored_point():
    st = dataclasses.replace(following(aligned()), n_hits=jnp.int32(0))
    assert float(hitpoints.similarity(st.sigs, st.n_hits, aligned(), 0.1)) == 0.0
    assert float(hitpoints.similarity(st.sigs, jnp.int32(1), aligned(), 0.1)) == pytest.approx(1.0)


def test_signature_is_the_first_aligned_reading_and_is_stored_at_the_leave(step_batch):
    params = ControlParams()
    alg2 = ALGORITHMS["alg2"]
    st = init_state(alg2, jnp.zeros(2), TARGET, side=-1)
    st = dataclasses.replace(st, mode=jnp.int32(S.FORWARD), first_turn=jnp.asarray(False))
    (st,), _ = step_batch([(st, obs(wall_ahead()))], params)
    assert int(st.mode) == S.WALL_FOLLOWING and int(st.event) == S.EV_HIT
    assert bool(st.sig_pending)
    np.testing.assert_array_equal(st.hit_sig, wall_ahead())
    (st,), _ = step_batch([(st, obs(aligned(0.3), xy=(0.0, 0.05), distance=9.9))], params)
    assert int(st.wf_mode) == S.WF_FOLLOW and not bool(st.sig_pending)
    np.testing.assert_array_equal(st.hit_sig, aligned(0.3))
    (st,), _ = step_batch([(st, obs(aligned(0.32), xy=(0.3, 0.05), distance=9.7))], params)
    np.testing.assert_array_equal(st.hit_sig, aligned(0.3))  # only the first aligned reading
    lost = aligned(0.3).at[robot.FRONT_LEFT].set(robot.RANGE_MAX)
    (st,), _ = step_batch([(st, obs(lost, xy=(1.0, 0.05), distance=9.0))], params)
    assert int(st.event) == S.EV_LEAVE_FREE and int(st.n_hits) == 1
    np.testing.assert_array_equal(st.sigs[0], aligned(0.3))
    np.testing.assert_array_equal(st.hits[0], np.zeros(2))
    assert not np.any(np.asarray(st.sigs[1:]))
