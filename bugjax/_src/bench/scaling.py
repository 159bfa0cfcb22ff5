"""`bugjax bench scaling`: how the sweep program's cost grows with the batch and the wall slots.

The program is the sweep's own, ``bugjax._src.rollout.mjx.program`` (controller,
noise, metrics, MJX physics, ray cast; no per-tick records), on the default JAX device, for a
fixed number of control ticks. Episodes come from a sweep config (default ``fig11_odometry``),
spread evenly over its episodes (``bugjax._src.bench.workload.spread``).

* ``batch_rows``: one compile and run per batch size at the default 128 wall slots.
* ``slot_rows``: one per wall-slot count at a fixed batch. Every slot is checked by the ray
  cast, the clearance and the nearest-wall search each tick, so these rows show what the
  wall count costs. They use only the config's arenas that fit the smallest slot count (the
  default arenas have 16-37 walls), so every row runs the same episodes.

Each row: compile_s, seconds (the fastest of at least ``REPEATS`` runs; ``mean_seconds`` too),
episodes/s, control ticks/s, physics steps/s, the cost per episode-tick in microseconds and the
peak memory after the row (device allocator peak, or process RSS on a CPU; both only grow, so
rows in increasing size read their own peak).
"""

from __future__ import annotations

import numpy as np

from bugjax._src.bench import host
from bugjax._src.bench import workload as W
from bugjax._src.errors import BugjaxError
from bugjax._src.physics.model import WALL_SLOTS
from bugjax._src.rollout import mjx as R
from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import mjx_program

SLOTS = (32, 64, 128, 256)
REPEATS = 3  # each row runs at least this often; the fastest run is reported (shared machines)


def _row(prepared, config, plan, ticks: int, min_seconds: float, arena_index=None, **labels) -> dict:
    program = R.program(prepared, ticks, registry=mjx_program.program_registry(config), nlos=config.nlos)
    args = W.arguments(config, plan, arena_index)
    t = host.timed(program, args, min_seconds, REPEATS)
    final, _ = t.result
    if not np.all(np.isfinite(np.asarray(final.metrics.path_length))):
        raise RuntimeError("the sweep program produced a non-finite path length during the benchmark")
    b = len(plan)
    substeps = prepared.model.substeps
    return {
        **labels, "batch": b, "ticks": ticks, "compile_s": t.compile_s, "seconds": t.best,
        "mean_seconds": t.seconds, "repeats": t.repeats, "episodes_per_s": b / t.best,
        "ticks_per_s": b * ticks / t.best, "steps_per_s": b * ticks * substeps / t.best,
        "us_per_episode_tick": 1e6 * t.best / (b * ticks),
        "peak_memory": host.peak_memory(),
    }


def batch_rows(config, batches, ticks: int, min_seconds: float = 1.0, report=None) -> list[dict]:
    """Throughput of the sweep program per batch size (config's arenas, default wall slots)."""

    arenas = R.prepare(arena_io.arenas(config), physics=config.physics)
    rows = []
    for b in sorted(batches):
        rows.append(_row(arenas, config, W.spread(config, b), ticks, min_seconds,
                         axis="batch", wall_slots=WALL_SLOTS, arenas=len(arenas)))
        if report:
            report(rows[-1])
    return rows


def slot_rows(config, slots, batch: int, ticks: int, min_seconds: float = 1.0, report=None) -> list[dict]:
    """Throughput of the sweep program per wall-slot count, on the arenas that fit them all."""

    every = arena_io.arenas(config)
    fit = [i for i, a in enumerate(every) if len(a.walls) <= min(slots)]
    if not fit:
        raise BugjaxError(f"no arena of {config.name} has at most {min(slots)} walls; "
                          f"use larger --slots (its arenas have {min(len(a.walls) for a in every)}+ walls)")
    index = np.full(len(every), -1)
    index[fit] = np.arange(len(fit))
    plan = W.spread(config, batch, keep=fit)
    rows = []
    for s in sorted(slots):
        arenas = R.prepare([every[i] for i in fit], wall_slots=s)
        rows.append(_row(arenas, config, plan, ticks, min_seconds, axis="wall_slots", wall_slots=s,
                         arenas=len(fit), arena_index=index))
        if report:
            report(rows[-1])
    return rows
