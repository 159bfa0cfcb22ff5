"""Sharding the episode batch axis over local JAX devices (``jax.sharding``).

A 1-D mesh named ``batch`` over the first ``n`` local devices; every per-episode input and
output leaf has the batch as its leading axis and is split over that mesh
(``NamedSharding(mesh, P("batch"))``). Chunks are padded to a multiple of the device count by
repeating their last episode; the padding rows are dropped from the outputs. Per-episode keys
come from recorded seeds, so which device runs an episode cannot change its result.
"""

from __future__ import annotations

import os

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from bugjax._src.errors import BugjaxError

AXIS = "batch"


def local_devices(n: int | None = None) -> list:
    """The first ``n`` local JAX devices (all of them when ``n`` is None)."""

    devices = jax.local_devices()
    if n is None:
        return devices
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise BugjaxError(f"--devices must be a positive integer, got {n!r}")
    if n > len(devices):
        kind = devices[0].platform
        raise BugjaxError(f"--devices {n}: only {len(devices)} local {kind} device(s); pass --devices "
                          f"{len(devices)} or fewer")
    return devices[:n]


def sharding(devices):
    """NamedSharding of a leading batch axis over a 1-D mesh of ``devices``."""

    return NamedSharding(Mesh(np.asarray(devices), (AXIS,)), PartitionSpec(AXIS))


def replicated(sharding_):
    """The NamedSharding of an array held whole on every device of ``sharding_``'s mesh."""

    return NamedSharding(sharding_.mesh, PartitionSpec())


def padded(n: int, n_devices: int) -> int:
    """``n`` rounded up to a multiple of ``n_devices``."""
    return -(-n // n_devices) * n_devices


def pad(array: np.ndarray, size: int) -> np.ndarray:
    """``array`` grown along axis 0 to ``size`` rows by repeating its last row."""
    array = np.asarray(array)
    extra = size - array.shape[0]
    if extra < 0:
        raise ValueError(f"cannot pad {array.shape[0]} rows down to {size}")
    return np.concatenate([array, np.repeat(array[-1:], extra, axis=0)]) if extra else array


def put(tree, sharding_):
    """Every leaf of ``tree`` (host arrays, leading batch axis) placed with ``sharding_``."""

    return jax.tree.map(lambda x: jax.device_put(x, sharding_), tree)


def device_line(devices) -> str:
    """What a command ran on, for its ``device:`` line: ``'NVIDIA H100 80GB HBM3'``,
    ``'4 x NVIDIA H100 80GB HBM3'``, ``'cpu (2 cores)'`` or ``'cpu (4 host devices, 16 cores)'``."""

    if devices[0].platform == "cpu":
        return f"cpu ({f'{len(devices)} host devices, ' if len(devices) > 1 else ''}{os.cpu_count()} cores)"
    kinds = ", ".join(sorted({getattr(d, "device_kind", d.platform) for d in devices}))
    return f"{len(devices)} x {kinds}" if len(devices) > 1 else kinds


def describe(devices) -> str:
    """E.g. ``'4 x cpu (TFRT_CPU_0 ...)'`` or ``'1 x NVIDIA H100 80GB HBM3'``."""
    kinds = sorted({getattr(d, "device_kind", d.platform) for d in devices})
    return f"{len(devices)} x {', '.join(kinds)}"
