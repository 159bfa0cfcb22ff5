"""A plug-in that takes a built-in algorithm's name."""

from bugjax import AlgorithmSpec


def leave(params, state, obs, ctx):
    return ctx.free


Com = AlgorithmSpec(name="com", leave=leave)
