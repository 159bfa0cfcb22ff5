"""A plug-in whose leave rule raises."""

from bugjax._src.control import AlgorithmSpec


def leave(params, state, obs, ctx):
    raise RuntimeError("boom")


Raises = AlgorithmSpec(name="raises", leave=leave)
