"""Fixed-capacity hit-point memory (Alg1/Alg2): match a position against it, append to it.

A stored hit point is "met" when the position is inside the axis-aligned box of half size
``box`` around it (the study code's ``|dx| < 0.5 and |dy| < 0.5``). The memory is a (K, 2) array
with a count; appending to a full memory drops the point and sets the overflow flag, so a too
small capacity is visible in the results instead of silently changing behaviour.

Each stored point keeps a range signature beside it, a (K, 22) array filled in step with the
points (``store``): the 22 readings the robot took there, which the ``aliasing`` false-positive
model (``bugjax._src.noise.FP_MODELS``) compares with the current readings (``similarity``).
"""

from __future__ import annotations

import jax.numpy as jnp


def in_box(a, b, box):
    """Whether ``a`` lies inside the square of half size ``box`` around ``b`` (last axis xy)."""
    return jnp.all(jnp.abs(a - b) < box, axis=-1)


def matches(hits, n_hits, xy, box):
    """Whether any of the first ``n_hits`` rows of ``hits`` is within ``box`` of ``xy``."""
    valid = jnp.arange(hits.shape[0]) < n_hits
    return jnp.any(valid & in_box(hits, xy, box))


def append(hits, n_hits, overflow, xy, do):
    """``(hits, n_hits, overflow)`` with ``xy`` appended where ``do`` (dropped and flagged if full)."""
    capacity = hits.shape[0]
    room = n_hits < capacity
    write = do & room
    slot = jnp.minimum(n_hits, capacity - 1)
    row = jnp.where(write, xy, hits[slot])
    hits = hits.at[slot].set(row)
    return hits, n_hits + write.astype(n_hits.dtype), overflow | (do & ~room)


def store(table, n_hits, row, do):
    """``table`` (K, ...) with ``row`` written at slot ``n_hits`` where ``do`` and there is room:
    the companion of ``append`` for per-point data, called with the count before the append."""
    write = do & (n_hits < table.shape[0])
    slot = jnp.minimum(n_hits, table.shape[0] - 1)
    return table.at[slot].set(jnp.where(write, row, table[slot]))


def similarity(signatures, n_hits, ranges, scale):
    """Highest ``exp(-rms(ranges - signature) / scale)`` over the first ``n_hits`` rows of
    ``signatures`` (K, 22): 1 for identical readings, 0 with no stored point."""
    diff = signatures - ranges[None, :]
    rms = jnp.sqrt(jnp.mean(diff * diff, axis=-1))
    sim = jnp.exp(-rms / jnp.maximum(scale, 1e-6))
    valid = jnp.arange(signatures.shape[0]) < n_hits
    return jnp.max(jnp.where(valid, sim, 0.0))
