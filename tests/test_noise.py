"""Noise models: exactness at zero, the study's draw statistics, the key schedule, validation."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax import noise as N
from bugjax.errors import BugjaxError

KEYS = jax.random.split(jax.random.PRNGKey(3), 20000)


def drifts(noise, yaw):
    return np.asarray(jax.vmap(lambda k: N.odometry_drift(noise, k, yaw))(KEYS))


def test_zero_noise_is_exact():
    zero = N.make_noise()
    assert np.all(drifts(zero, 0.7) == 0.0)
    d = jax.vmap(lambda k: N.measured_distance(zero, k, jnp.array([1.0, 2.0]), jnp.array([4.0, 6.0])))(KEYS[:10])
    np.testing.assert_array_equal(d, 5.0)


def test_heading_model_draws_along_the_true_heading():
    sigma, yaw = 0.1, 0.7
    e = drifts(N.make_noise(odo_sigma=sigma), yaw)
    heading = np.array([np.cos(yaw), np.sin(yaw)])
    along = e @ heading
    lateral = e @ np.array([-heading[1], heading[0]])
    assert np.abs(lateral).max() < 1e-6  # nothing across the heading
    assert abs(along.mean()) < 4 * sigma / np.sqrt(len(along))
    assert abs(along.std() / sigma - 1) < 0.03


def test_isotropic_model_draws_in_both_axes():
    sigma = 0.2
    e = drifts(N.make_noise(odo_sigma=sigma, odo_model="isotropic"), 0.7)
    np.testing.assert_allclose(e.std(axis=0) / sigma, [1, 1], atol=0.03)
    assert abs(np.corrcoef(e.T)[0, 1]) < 0.03


def test_distance_noise_is_gaussian_around_the_estimate_distance():
    sigma = 2.0
    noise = N.make_noise(dist_sigma=sigma)
    d = np.asarray(jax.vmap(lambda k: N.measured_distance(noise, k, jnp.zeros(2), jnp.array([3.0, 4.0])))(KEYS))
    assert abs(d.mean() - 5.0) < 4 * sigma / np.sqrt(len(d))
    assert abs(d.std() / sigma - 1) < 0.03


def test_key_schedule_is_reproducible_and_never_reuses_a_key():
    key = N.episode_key(11, 4)
    np.testing.assert_array_equal(key, N.episode_key(11, 4))
    assert not np.array_equal(key, N.episode_key(11, 5))
    assert not np.array_equal(key, N.episode_key(12, 4))
    ticks = jax.vmap(lambda t: jnp.stack(N.tick_keys(key, t)))(jnp.arange(500))
    flat = np.asarray(jax.random.key_data(ticks) if jnp.issubdtype(ticks.dtype, jax.dtypes.prng_key)
                      else ticks).reshape(-1, 2)
    assert len({tuple(k) for k in flat}) == flat.shape[0]  # 500 ticks x 3 consumers, all distinct


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(odo_sigma=-0.1), "odometry noise"),
        (dict(dist_sigma=float("nan")), "distance noise"),
        (dict(p_fp=1.5), "false-positive"),
        (dict(p_fn=-0.2), "false-negative"),
        (dict(odo_model="gauss"), "unknown odometry model"),
    ],
)
def test_bad_noise_values_are_one_line_errors(kwargs, match):
    with pytest.raises(BugjaxError, match=match) as info:
        N.make_noise(**kwargs)
    assert "\n" not in str(info.value)
