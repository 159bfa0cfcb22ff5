"""The flattened sweep: every (arena, algorithm, noise point, seed) as one row of a batch axis.

Episodes are numbered row-major over (arena, algorithm variant, noise point, episode seed)
(``SweepConfig.variants``: each algorithm once per combination of its swept parameters, so
without any the variants are the algorithms), so
episode ``e`` of a config is always the same episode; chunks are consecutive ranges of
``chunk_size`` episodes. Everything here is host-side numpy.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np

from bugjax._src.sweep.config import SENSOR_AXES, WHEEL_AXES, SweepConfig


@dataclass(frozen=True)
class Plan:
    """Per-episode indices of a sweep, each an (N,) array.

    arena      int32  index into ``config.arenas``
    algorithm  int32  index into ``config.algorithms``
    noise      int32  index into ``config.noise``
    seed       int64  episode seed (the value, not its index)
    variant    int32  index into ``config.variants`` (the algorithm's parameter values)
    """

    arena: np.ndarray
    algorithm: np.ndarray
    noise: np.ndarray
    seed: np.ndarray
    variant: np.ndarray

    def __len__(self) -> int:
        return len(self.arena)

    def take(self, rows) -> "Plan":
        return Plan(self.arena[rows], self.algorithm[rows], self.noise[rows], self.seed[rows], self.variant[rows])


def flatten(config: SweepConfig) -> Plan:
    """All episodes of ``config`` in their canonical order."""
    variants = config.variants
    shape = (len(config.arenas), len(variants), len(config.noise), len(config.seeds))
    a, v, n, s = (i.ravel() for i in np.indices(shape))
    owner = np.asarray([i for i, _ in variants], np.int32)
    return Plan(a.astype(np.int32), owner[v], n.astype(np.int32), np.asarray(config.seeds, np.int64)[s],
                v.astype(np.int32))


def params_json(config: SweepConfig, variant: np.ndarray) -> np.ndarray:
    """The ``params`` column: per episode, the JSON of its algorithm's declared parameters
    (``{"radius": 2.0}``; the defaults where the config sets none; ``{}`` without any)."""
    specs = {a: config.registry.spec(a) for a in config.algorithms}
    text = []
    for i, combo in config.variants:
        a = config.algorithms[i]
        values = {**specs[a].defaults(), **dict(combo)}
        text.append(json.dumps(values, sort_keys=True, separators=(",", ":")))
    return np.array(text, dtype=object)[np.asarray(variant)]


def chunk_ranges(n_episodes: int, chunk_size: int) -> list[range]:
    """Consecutive episode ranges of at most ``chunk_size``."""
    return [range(lo, min(lo + chunk_size, n_episodes)) for lo in range(0, n_episodes, chunk_size)]


def trajectory_rows(config: SweepConfig, plan: Plan) -> np.ndarray:
    """Episode numbers whose trajectories the config asks for (sorted; empty when none)."""
    t = config.trajectories
    if not t.arenas:
        return np.zeros(0, np.int64)
    algos = [config.algorithms.index(a) for a in t.algorithms]
    keep = np.isin(plan.arena, t.arenas) & np.isin(plan.algorithm, algos)
    return np.flatnonzero(keep)


def labels(config: SweepConfig, plan: Plan, episodes: np.ndarray) -> dict[str, np.ndarray]:
    """The descriptive columns of the result rows for ``episodes`` (episode numbers)."""
    p = plan.take(episodes)
    refs = config.arenas
    noise = config.noise
    seeds = np.array([refs[i].seed if refs[i].seed is not None else -1 for i in range(len(refs))], np.int64)
    files = np.array([refs[i].file for i in range(len(refs))], dtype=object)
    arena_seed = seeds[p.arena]
    return {
        "episode": np.asarray(episodes, np.int64),
        "arena_index": p.arena,
        "arena_seed": np.where(arena_seed >= 0, arena_seed, None) if (arena_seed < 0).any() else arena_seed,
        "arena_file": files[p.arena],
        "algorithm": np.array(config.algorithms, dtype=object)[p.algorithm],
        "odometry_model": np.array([x.odometry_model for x in noise], dtype=object)[p.noise],
        "fp_model": np.array([x.fp_model for x in noise], dtype=object)[p.noise],
        "odometry_sigma": np.array([x.odometry_sigma for x in noise])[p.noise],
        "p_fp": np.array([x.p_fp for x in noise])[p.noise],
        "p_fn": np.array([x.p_fn for x in noise])[p.noise],
        "distance_sigma": np.array([x.distance_sigma for x in noise])[p.noise],
        "robot": np.full(len(p.noise), config.robot, dtype=object),
        **{axis: np.array([getattr(x, axis) for x in noise], np.float64)[p.noise]
           for axis in (*WHEEL_AXES, *SENSOR_AXES)},
        "params": params_json(config, p.variant),
        "seed": p.seed,
    }
