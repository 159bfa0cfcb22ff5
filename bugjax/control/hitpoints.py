"""Fixed-capacity hit-point memory (Alg1/Alg2): match a position against it, append to it.

A stored hit point is "met" when the position is inside the axis-aligned box of half size
``box`` around it (the study code's ``|dx| < 0.5 and |dy| < 0.5``). The memory is a (K, 2) array
with a count; appending to a full memory drops the point and sets the overflow flag, so a too
small capacity is visible in the results instead of silently changing behaviour.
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
