"""A plug-in whose leave rule returns a float distance instead of a bool."""

from bugjax import AlgorithmSpec


def leave(params, state, obs, ctx):
    return obs.distance


FloatLeave = AlgorithmSpec(name="float_leave", leave=leave)
