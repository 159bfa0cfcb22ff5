"""A plug-in whose leave rule raises."""

from bugjax import AlgorithmSpec


def leave(params, state, obs, ctx):
    raise RuntimeError("boom")


Raises = AlgorithmSpec(name="raises", leave=leave)
