"""Noise models: exactness at zero, the study's draw statistics, the FP models' draw schedules, the
key schedule, validation."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax._src import noise as N
from bugjax._src.errors import BugjaxError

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
    e = drifts(N.make_noise(odometry_sigma=sigma), yaw)
    heading = np.array([np.cos(yaw), np.sin(yaw)])
    along = e @ heading
    lateral = e @ np.array([-heading[1], heading[0]])
    assert np.abs(lateral).max() < 1e-6  # nothing across the heading
    assert abs(along.mean()) < 4 * sigma / np.sqrt(len(along))
    assert abs(along.std() / sigma - 1) < 0.03


def test_isotropic_model_draws_in_both_axes():
    sigma = 0.2
    e = drifts(N.make_noise(odometry_sigma=sigma, odometry_model="isotropic"), 0.7)
    np.testing.assert_allclose(e.std(axis=0) / sigma, [1, 1], atol=0.03)
    assert abs(np.corrcoef(e.T)[0, 1]) < 0.03


def test_distance_noise_is_gaussian_around_the_estimate_distance():
    sigma = 2.0
    noise = N.make_noise(distance_sigma=sigma)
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


EPISODES, TICKS = 1000, 3000  # 1000 episodes of 300 s


@pytest.fixture(scope="module")
def fp_draws():
    """FP and FN draws (EPISODES, TICKS) per model, from the rollout's controller keys."""

    def episode(seed, p_fp, fp_model):
        key = N.episode_key(5, seed)

        def tick(t):
            k_ctrl = N.tick_keys(key, t)[2]
            fn, fp = N.recognition_draws(k_ctrl, t, 0.3, p_fp, fp_model)
            plain = jax.random.uniform(jax.random.split(k_ctrl)[1]) < p_fp  # the draw before fp_model
            return fn, fp, plain

        return jax.vmap(tick)(jnp.arange(TICKS))

    draws = jax.jit(jax.vmap(episode, in_axes=(0, None, None)))
    seeds = jnp.arange(EPISODES)
    return {m: jax.tree.map(np.asarray, draws(seeds, 0.02, N.FP_MODELS[m])) for m in N.FP_MODELS}


def test_paper_fp_model_draws_once_per_second(fp_draws):
    p = 0.02
    _, fp, plain = fp_draws["paper"]
    ticks = np.arange(TICKS)
    assert not fp[:, ticks % N.FP_PERIOD != 0].any()  # draws on ticks 0, 10, 20, ... only
    np.testing.assert_array_equal(fp[:, ::N.FP_PERIOD], plain[:, ::N.FP_PERIOD])
    per_episode = fp.sum(axis=1)  # 300 draws per 300 s episode: p_fp * 300 FPs expected
    se = np.sqrt(300 * p * (1 - p) / EPISODES)
    assert abs(per_episode.mean() - p * 300) < 4 * se, (per_episode.mean(), se)
    assert abs(per_episode.var() / (300 * p * (1 - p)) - 1) < 0.15  # binomial spread


def test_tick_fp_model_draws_every_tick_as_before(fp_draws):
    fn, fp, plain = fp_draws["tick"]
    np.testing.assert_array_equal(fp, plain)  # the draw is unchanged, bit for bit
    np.testing.assert_array_equal(fn, fp_draws["paper"][0])  # FN draws do not depend on the FP model
    assert abs(fp.sum(axis=1).mean() / (0.02 * TICKS) - 1) < 0.02
    assert abs(fn.mean() - 0.3) < 0.002


def test_make_noise_fp_model_ids():
    assert int(N.make_noise().fp_model) == N.FP_MODELS["tick"] == 0
    assert int(N.make_noise(fp_model="paper").fp_model) == N.FP_MODELS["paper"]
    assert N.NoiseParams().fp_model == 0  # the default, for NoiseParams built by hand


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(odometry_sigma=-0.1), "odometry noise"),
        (dict(distance_sigma=float("nan")), "distance noise"),
        (dict(p_fp=1.5), "false-positive"),
        (dict(p_fn=-0.2), "false-negative"),
        (dict(odometry_model="gauss"), "unknown odometry model"),
        (dict(fp_model="papr"), r"unknown false-positive model 'papr' \(did you mean 'paper'\?\); known: aliasing, paper"),
    ],
)
def test_bad_noise_values_are_one_line_errors(kwargs, match):
    with pytest.raises(BugjaxError, match=match) as info:
        N.make_noise(**kwargs)
    assert "\n" not in str(info.value)
