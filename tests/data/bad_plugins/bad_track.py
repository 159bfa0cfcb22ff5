"""A plug-in whose track drops a declared extra field."""

import jax.numpy as jnp

from bugjax import AlgorithmSpec


def leave(params, state, obs, ctx):
    return ctx.free


BadTrack = AlgorithmSpec(name="bad_track", leave=leave, extra={"best": ((), "float32"), "n": ((), "int32")},
                         init_extra=lambda start, target: {"best": jnp.float32(jnp.inf), "n": jnp.int32(0)},
                         track=lambda p, st, obs, f: {"best": obs.distance})
