"""A plug-in whose leave rule returns three flags instead of one (the contract: bool[])."""

import jax.numpy as jnp

from bugjax import AlgorithmSpec


def leave(params, state, obs, ctx):
    return jnp.ones(3, bool)


WrongShape = AlgorithmSpec(name="wrong_shape", leave=leave)
