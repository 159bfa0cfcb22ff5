"""What a benchmark ran on, its peak memory, and the one timing rule all targets share.

``describe()`` names the JAX device(s), the JAX / jaxlib / MuJoCo / bugjax versions, whether
x64 is on, the CPU count and the load average (the CPU machines are shared: a busy core slows
every number, so the load goes into every result). ``peak_memory()`` reads the device
allocator's peak (``memory_stats()["peak_bytes_in_use"]``, GPUs) and falls back to the peak
resident set size of this process (CPUs, whose devices report no memory statistics).
``timed(jitted, args)`` compiles ahead of time, then runs until ``min_seconds`` have passed.
"""

from __future__ import annotations

import os
import resource
import time
from dataclasses import dataclass

import jax
from jax._src import xla_bridge
import jaxlib
import mujoco

from bugjax._src import __version__

BATCHES = (1, 8, 64, 512, 4096, 16384, 65536)  # the batch sizes every target sweeps by default
CPU_MAX_BATCH = 512  # default cap on a CPU device: bigger batches take minutes there


def host_devices(n: int) -> bool:
    """Ask XLA for ``n`` host (CPU) devices, so MJX on the CPU can use ``n`` cores through
    sharding (``jax_num_cpu_devices``). Only possible before JAX starts its backends; returns
    whether the request was made."""
    if n < 2 or xla_bridge.backends_are_initialized():
        return False
    jax.config.update("jax_num_cpu_devices", n)
    return True


def device_name(devices=None) -> str:
    """E.g. ``'gpu:NVIDIA H100 80GB HBM3 x1'`` or ``'cpu:cpu x2'``."""

    devices = jax.local_devices() if devices is None else list(devices)
    kinds = sorted({getattr(d, "device_kind", "?") for d in devices})
    return f"{devices[0].platform}:{', '.join(kinds)} x{len(devices)}"


def load() -> float:
    """One-minute load average of this machine."""
    return round(os.getloadavg()[0], 2)


def describe() -> dict:
    """Device, versions, x64 flag, CPU count and load of this process's JAX."""

    return {
        "device": device_name(),
        "platform": jax.devices()[0].platform,
        "jax": jax.__version__,
        "jaxlib": jaxlib.__version__,
        "mujoco": mujoco.__version__,
        "bugjax": __version__,
        "x64": bool(jax.config.jax_enable_x64),
        "cpu_count": os.cpu_count(),
        "load_start": load(),
    }


def peak_memory(devices=None) -> dict:
    """``{"bytes": peak, "source": "device" | "process rss"}`` (largest over ``devices``)."""

    devices = jax.local_devices() if devices is None else list(devices)
    peaks = []
    for d in devices:
        stats = d.memory_stats() if hasattr(d, "memory_stats") else None
        if stats and "peak_bytes_in_use" in stats:
            peaks.append(int(stats["peak_bytes_in_use"]))
    if peaks:
        return {"bytes": max(peaks), "source": "device"}
    return {"bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024, "source": "process rss"}


@dataclass(frozen=True)
class Timing:
    """``compile_s``: lowering + XLA compile; ``seconds``: one run (mean of ``repeats``);
    ``best``: the fastest run (robust to a neighbour's load on a shared machine)."""

    compile_s: float
    seconds: float
    best: float
    repeats: int
    result: object


def timed(jitted, args: tuple, min_seconds: float = 1.0, min_repeats: int = 1) -> Timing:
    """Compile ``jitted`` for ``args`` ahead of time, then run it until ``min_seconds`` passed
    and at least ``min_repeats`` times.

    A first run shorter than ``min_seconds`` counts as warm-up and is not timed; a longer one
    is the first measurement (big batches are not run an extra time for nothing).
    """

    executable, compile_s = compiled(jitted, args)
    t0 = time.perf_counter()
    result = jax.block_until_ready(executable(*args))
    first = time.perf_counter() - t0
    runs = [first] if first >= min_seconds else []
    while sum(runs) < min_seconds or len(runs) < min_repeats:
        t0 = time.perf_counter()
        result = jax.block_until_ready(executable(*args))
        runs.append(time.perf_counter() - t0)
    return Timing(compile_s, sum(runs) / len(runs), min(runs), len(runs), result)


def compiled(jitted, args: tuple):
    """``(executable, seconds)``: ``jitted`` lowered and compiled for ``args``."""
    t0 = time.perf_counter()
    executable = jitted.lower(*args).compile()
    return executable, time.perf_counter() - t0


def saturation(rows: list[dict], rate: str = "episodes_per_s", fraction: float = 0.9) -> int | None:
    """Smallest ``batch`` among ``rows`` reaching ``fraction`` of the best ``rate``."""
    if not rows:
        return None
    best = max(r[rate] for r in rows)
    return min(r["batch"] for r in rows if r[rate] >= fraction * best)


def cpu_capped(batches, cap: int | None, explicit: bool) -> tuple[list[int], int | None]:
    """``batches`` up to ``cap`` (at least the smallest); on a CPU device, without an explicit
    list or cap, capped at ``CPU_MAX_BATCH``. Returns (batches, the cap applied)."""

    if cap is None and not explicit and jax.devices()[0].platform == "cpu":
        cap = CPU_MAX_BATCH
    if cap is not None:
        batches = [b for b in batches if b <= cap] or [min(batches)]
    return list(batches), cap


def race(entries: dict, rounds: int = 5, min_run: float = 0.05) -> dict:
    """Time compiled programs against each other: ``entries`` name -> (executable, args).

    After one warm-up run each, every round runs every program once in turn (each run repeated
    until it lasts ``min_run``), so a neighbour's burst of load hits all of them alike;
    returns name -> ``Timing`` (compile_s 0; per-run mean and best over the rounds).
    """

    inner, results = {}, {}
    for name, (exe, args) in entries.items():
        t0 = time.perf_counter()
        results[name] = jax.block_until_ready(exe(*args))
        inner[name] = max(1, int(min_run / max(time.perf_counter() - t0, 1e-6)))
    runs: dict = {name: [] for name in entries}
    for _ in range(rounds):
        for name, (exe, args) in entries.items():
            t0 = time.perf_counter()
            for _ in range(inner[name]):
                results[name] = jax.block_until_ready(exe(*args))
            runs[name].append((time.perf_counter() - t0) / inner[name])
    return {name: Timing(0.0, sum(r) / len(r), min(r), len(r) * inner[name], results[name])
            for name, r in runs.items()}
