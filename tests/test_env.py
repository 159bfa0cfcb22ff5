"""The environment ``bugjax.env`` against the sweep's episode program.

Com driven through the environment as an outside policy (its controller fed the environment's
observation, its command sent as the action) runs the same episodes as the sweep program
(``rollout.mjx``): success, ticks, path length and final distance must be equal, bit for bit,
episode for episode, under odometry and distance noise. A learned policy (network weights,
through ``evaluate.episode_fn``, the training loop) against the ``policy`` algorithm in the
sweep program (slow): the same successes and ticks, and paths equal to float32 rounding (the
network's matrix products are batched differently in the two programs).
"""

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax import env as E
from bugjax._src import noise as N
from bugjax._src.control import BUILTIN, ControlParams, init_state, network, step
from bugjax._src.learn import evaluate
from bugjax._src.rollout import core
from bugjax._src.rollout import mjx as R
from envgen import ArenaSpec
from envgen import generate as gen

TICKS = 900
REG = BUILTIN.only(["com", "policy"])
COM = BUILTIN.only(["com"])
# (arena, episode seed, odometry sigma, distance sigma), Com then the policy on each.
EPISODES = [(0, 0, 0.0, 0.0), (1, 3, 0.1, 0.0), (2, 5, 0.0, 2.0), (0, 7, 0.2, 3.0)]


@pytest.fixture(scope="module")
def weights():
    return network.init(jax.random.PRNGKey(3), "gru", 8)


@pytest.fixture(scope="module")
def arenas():
    return [gen.generate(ArenaSpec(), s) for s in (0, 1, 2)]


def _noise(rows):
    base = R.broadcast_noise(N.make_noise(), len(rows))
    return dataclasses.replace(base, odometry_sigma=jnp.asarray([r[2] for r in rows], jnp.float32),
                               distance_sigma=jnp.asarray([r[3] for r in rows], jnp.float32))


def _sweep(arenas, registry, alg, cparams=None):
    run = R.make_rollout(R.prepare(arenas), TICKS, registry=registry)
    m = run(np.array([r[0] for r in EPISODES]), np.full(len(EPISODES), registry.id(alg)), _noise(EPISODES),
            np.array([r[1] for r in EPISODES]), cparams=cparams).metrics
    return jax.tree.map(np.asarray, m)


def _env_args():
    return (_noise(EPISODES), jnp.asarray([r[0] for r in EPISODES], jnp.int32),
            jnp.asarray([r[1] for r in EPISODES], jnp.int32))


@pytest.fixture(scope="module")
def com_sweep(arenas):
    return _sweep(arenas, COM, "com")


@pytest.fixture(scope="module")
def com_env(arenas):
    """Com through the environment, as an outside policy."""
    env = E.Environment.of(arenas, TICKS)
    cparams = ControlParams()
    key = jax.random.key_data(jax.random.PRNGKey(0))

    def com_episode(noise, arena, seed):
        params = E.EnvParams(noise=noise)
        _, st = env.reset_to(params, arena, seed)
        es = st.carry.state
        ctrl = init_state(COM.id("com"), es.ctrl.start_xy, es.ctrl.target_xy, cparams.wall_side,
                          heading=st.pose[2], registry=COM)

        def body(c, _):
            st, ctrl = c
            ctrl, command = step(cparams, ctrl, st.sensed.obs, core.controller_key(st.carry.state), COM)
            _, st, _, _, _ = env.step(key, st, command, params)
            return (st, ctrl), None

        (st, _), _ = jax.lax.scan(body, (st, ctrl), None, length=TICKS)
        return st.carry.state.metrics

    return jax.tree.map(np.asarray, jax.jit(jax.vmap(com_episode))(*_env_args()))


@pytest.mark.parametrize("field", ["success", "ticks", "path_length", "final_distance", "collisions"])
@pytest.mark.slow  # a parity run of two programs; .ci/run runs it with -m slow
def test_com_through_the_env_equals_the_sweep_program(com_sweep, com_env, field):
    np.testing.assert_array_equal(getattr(com_env, field), getattr(com_sweep, field))


@pytest.mark.slow
def test_the_parity_episodes_include_successes_and_failures(com_sweep):
    assert com_sweep.success.any() and not com_sweep.success.all()


@pytest.mark.slow
def test_a_policy_through_the_env_equals_the_policy_algorithm_in_the_sweep(arenas, weights):
    swept = _sweep(arenas, REG, "policy", ControlParams(algo={"policy": weights}))
    env = E.Environment.of(arenas, TICKS)
    _, m = jax.jit(jax.vmap(evaluate.episode_fn(env), in_axes=(None, 0, 0, 0)))(weights, *_env_args())
    np.testing.assert_array_equal(np.asarray(m.success), swept.success)
    np.testing.assert_array_equal(np.asarray(m.ticks), swept.ticks)
    np.testing.assert_allclose(np.asarray(m.path_length), swept.path_length, rtol=1e-4)
    assert np.ptp(swept.path_length) > 1.0  # the policy moves differently in different episodes
