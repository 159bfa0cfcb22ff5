"""Upper bounds on every size, count and duration a user can ask for, and the one-line check.

Each bound is far above what the study needs and below what one machine can hold or finish, so
a typo (``--time-limit 1e12``, ``count = 2000000000``) fails at once with a one-line
``BugjaxError`` (CLI exit 2) instead of a multi-GiB allocation or a run that never ends:

* ``MAX_TIME_LIMIT``: 3,600 s per episode (36,000 ticks), 12 x the study's 300 s;
* ``MAX_TICKS``: the same in control ticks, for ``bench --ticks``/``--warm``;
* ``MAX_BATCH``: 2^20 episodes per compiled batch (``chunk_size``, ``bench --batch``): MJX holds
  about 26 KiB per episode at 128 wall slots (1.7 GiB at 65,536 on an H200, bench scaling), so
  2^20 needs ~28 GiB, within one 80 GiB GPU; :func:`check_batch_memory` then checks the machine;
* ``MAX_EPISODES``: 50 million per sweep (its index and label columns are ~100 bytes a row);
* ``MAX_WALL_SLOTS``: 4,096 wall boxes per arena model (the default 128 holds every study arena);
* ``MAX_ARENAS``: 100,000 arenas a command generates (0.1-1 s each on one core);
* ``MAX_EPISODE_SEEDS``: 100,000 episode seeds per sweep (the study runs 1, the scale sweep 10);
* ``MAX_RESAMPLES``: 10^6 bootstrap resamples (minutes per report at the study's sizes);
* ``max_processes()``: 2 x the CPU cores (past one a core there is nothing to gain, and each
  worker holds its own JAX runtime, ~0.5 GiB);
* ``MAX_TRAJECTORY_BYTES``: 4 GiB of per-tick records for a sweep's recorded trajectories;
* ``MAX_ARENA_SIZE``: 200 m arena side (``[arenas] sizes``, ``--size``), ``MAX_OBSTACLES``: 256
  boxes and 256 pillars per arena (``--boxes``, ``--pillars``): envgen's own bounds
  (``envgen.spec.MAX_LENGTH``, ``MAX_OBSTACLES``; envgen imports no bugjax code, so a test keeps
  the two equal). Wall slots grow with the arenas up to ``MAX_WALL_SLOTS`` (envgen's
  ``max_walls`` is at most 1,024).
* ``MAX_RANGE_SIGMA``: 1 m of per-ray range noise (half the 2 m rangefinder reach: past it a
  reading says nothing);
* ``MAX_NLOS``: 10 m of NLOS distance bias or noise per wall crossed (the arena is 14 m across);
* ``MAX_ALIAS_SCALE``: 2 m, the aliasing model's similarity scale (no two readings of the 2 m
  rangefinder differ by more in rms).
"""

from __future__ import annotations

import math
import os

from bugjax._src.errors import BugjaxError

MAX_TIME_LIMIT = 3600.0  # s
MAX_TICKS = 36_000
MAX_BATCH = 1 << 20
MAX_EPISODES = 50_000_000
MAX_WALL_SLOTS = 4096
MAX_ARENAS = 100_000
MAX_EPISODE_SEEDS = 100_000
MAX_RESAMPLES = 1_000_000
SEED_MAX = 2**31 - 1
EPISODE_BYTES = 32 * 1024  # device memory per MJX episode in a batch, rounded up (see above)
RECORD_BYTES = 160  # one tick of bugjax._src.rollout.core.TickRecord (22 ranges, pose, modes, ...)
MAX_TRAJECTORY_BYTES = 4 << 30
MAX_ARENA_SIZE = 200.0  # m
MAX_OBSTACLES = 256
MAX_RANGE_SIGMA = 1.0  # m
MAX_ODOMETRY_SIGMA = 1.0  # m per 0.1 s tick: 10 m/s of drift, 28 x the robot's speed (study: at most 0.2)
MAX_DISTANCE_SIGMA = 100.0  # m, 7 x the 14 m arena (study: at most 6)
MAX_NLOS = 10.0  # m per wall
MAX_ALIAS_SCALE = 2.0  # m of rms range difference


def max_processes() -> int:
    return 2 * (os.cpu_count() or 1)


def bound(value, option: str, hi, lo=1, what: str = ""):
    """``value`` if ``lo <= value <= hi`` (None passes), else a one-line BugjaxError naming ``option``."""
    if value is None:
        return value
    if isinstance(value, float) and not math.isfinite(value):
        raise BugjaxError(f"{option} must be a finite number, got {value}")
    if value < lo:
        raise BugjaxError(f"{option} must be >= {_show(lo)}, got {_show(value)}")
    if value > hi:
        why = f" ({what})" if what else ""
        raise BugjaxError(f"{option} must be <= {_show(hi)}{why}, got {_show(value)}")
    return value


def _show(x) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def machine_memory(device) -> int | None:
    """Bytes the JAX ``device`` may allocate: the allocator's limit on a GPU, the physical memory
    on a CPU; None when unknown."""
    stats = device.memory_stats() if hasattr(device, "memory_stats") else None
    if stats and stats.get("bytes_limit"):
        return int(stats["bytes_limit"])
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return None


def check_batch_memory(batch: int, devices, option: str = "--chunk-size") -> None:
    """Refuse a batch whose MJX episodes (``EPISODE_BYTES`` each, split over ``devices``) would
    not fit the first device's memory."""
    per_device = -(-batch // len(devices)) * EPISODE_BYTES
    memory = machine_memory(devices[0])
    if memory is not None and per_device > memory:
        fits = memory // EPISODE_BYTES * len(devices)
        raise BugjaxError(f"{option} {batch}: about {per_device / 2**30:.1f} GiB per device, more than the "
                          f"{memory / 2**30:.1f} GiB of {devices[0].platform} memory; use at most {fits}")


def format_bytes(n: float) -> str:
    """``1536`` -> ``'1.5 KiB'``."""
    for unit in ("B", "KiB", "MiB"):
        if n < 1024:
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    return f"{n:.1f} GiB"
