"""Policies through the environment: one episode, and the program of a generation.

``episode_fn(env)`` runs one policy (network weights) for ``env.ticks`` steps from the episode
``(arena, episode seed)`` under its noise and returns its fitness (the sum of the rewards,
``fitness``) and final metrics. ``population_fn(env)`` is that episode vmapped over episodes
and then over a population of weights: ``(weights (P, ...), noise (E,), arena (E,), seed (E,))
-> (fitness (P, E), metrics (P, E))``, one program for population x arenas x noise.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from bugjax._src.control import network
from bugjax._src.learn.env import Environment, EnvParams


def episode_fn(env: Environment):
    """``episode(weights, noise, arena, seed) -> (fitness (), Metrics)`` of one policy episode."""
    key = jax.random.key_data(jax.random.PRNGKey(0))  # step keys are not consumed (env docstring)

    def episode(weights, noise, arena, seed):
        params = EnvParams(noise=noise)
        obs, state = env.reset_to(params, arena, seed)

        def body(carry, _):
            obs, state, h, total = carry
            h, action = network.apply(weights, h, obs)
            obs, state, reward, _, _ = env.step(key, state, jnp.stack(network.command(action)), params)
            return (obs, state, h, total + reward), None

        h0 = jnp.zeros(network.HIDDEN_MAX, jnp.float32)
        (_, state, _, total), _ = jax.lax.scan(body, (obs, state, h0, jnp.float32(0.0)), None, length=env.ticks)
        return total, state.carry.state.metrics

    return episode


def population_fn(env: Environment):
    """The jitted program of a generation (module docstring)."""
    per_episode = jax.vmap(episode_fn(env), in_axes=(None, 0, 0, 0))
    return jax.jit(jax.vmap(per_episode, in_axes=(0, None, None, None)))
