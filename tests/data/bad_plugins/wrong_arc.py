"""A plug-in whose leave_arc returns one array of two values instead of two floats."""

import jax.numpy as jnp

from bugjax import AlgorithmSpec


def leave(params, state, obs, ctx):
    return ctx.free


WrongArc = AlgorithmSpec(name="wrong_arc", leave=leave, leave_arc=lambda p: jnp.zeros(2))
