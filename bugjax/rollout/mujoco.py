"""Single-episode rollout on the MuJoCo C backend: the same jitted controller tick in a Python loop.

    result = run_episode(arena, "alg2", noise=make_noise(odo_sigma=0.05), episode_seed=3)
    result.summary          # dict of bugjax.metrics.summarise
    result.records          # core.TickRecord of numpy arrays, (T, ...) per tick run
    result.episode          # the live bugjax.physics.mujoco_backend.Episode (inspect, render)

``core.advance`` is compiled once per process (``jax.jit``) and shared with every episode; the
physics is ``mujoco_backend.Episode``. ``on_tick(record, episode)`` is called after every tick
(for viewers and video). The loop stops at success, when the controller stops, or after ``ticks`` ticks.
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np

from bugjax import metrics as M
from bugjax import robot
from bugjax import noise as N
from bugjax.control import BUILTIN, ControlParams, Registry
from bugjax.control import state as S
from bugjax.physics import crossings
from bugjax.physics import mujoco_backend as P
from bugjax.physics import walls as W
from bugjax.rollout import core

_advance = jax.jit(core.advance, static_argnames=("registry",))
_crossed = jax.jit(crossings.walls_crossed)


@dataclasses.dataclass
class EpisodeResult:
    summary: dict
    metrics: M.Metrics
    records: core.TickRecord
    episode: P.Episode


def _gap(walls: np.ndarray, xy, arena=None) -> float:
    """Collider clearance from the walls (and the arena's turned boxes and pillars, if any)."""
    near = float("inf")
    if len(walls):
        gap = np.maximum(np.abs(np.asarray(xy) - walls[:, :2]) - walls[:, 2:], 0.0)
        near = float(np.min(np.hypot(gap[:, 0], gap[:, 1])))
    if arena is not None and (len(getattr(arena, "obstacles", ())) or len(getattr(arena, "pillars", ()))):
        from envgen.obstacles import clearance

        near = min(near, clearance(arena.obstacles, arena.pillars, np.asarray(xy, np.float64)))
    return near - robot.BODY_RADIUS


def run_episode(arena, algorithm, noise: N.NoiseParams | None = None, episode_seed: int = 0,
                ticks: int = 3000, cparams: ControlParams | None = None, side: int | None = None,
                capacity: int = S.HIT_CAPACITY, on_tick=None, robot: str = "planar",
                registry: Registry = BUILTIN) -> EpisodeResult:
    """Run one episode of ``algorithm`` (name or id of ``registry``) in ``arena``
    (``envgen.arena.Arena``) with the ``bugjax.robot.ROBOTS`` model ``robot`` (its floor friction
    from ``noise.floor_friction``); ``side`` defaults to ``cparams.wall_side``."""
    alg = registry.id(algorithm) if isinstance(algorithm, str) else int(algorithm)
    noise = N.make_noise() if noise is None else noise
    cparams = ControlParams() if cparams is None else cparams
    side = int(cparams.wall_side) if side is None else side
    episode = P.Episode.from_arena(arena, robot)
    episode.set_floor_friction(float(np.asarray(noise.floor_friction)))
    walls = np.asarray(arena.walls, np.float64).reshape(-1, 4)
    slots = W.pack(walls, float(arena.wall_height), -(-max(len(walls), 1) // 64) * 64)  # few shapes to compile
    height = float(episode.layout.ray_pos[0, 2])
    key = N.episode_key(int(arena.seed or 0), int(episode_seed))
    es = core.begin(alg, np.asarray(arena.start, np.float32), np.asarray(arena.target, np.float32),
                    key, side, capacity, float(arena.heading), registry)
    records = []
    for _ in range(int(ticks)):
        pose, ranges = episode.observe()
        crossed = _crossed(pose[:2], es.ctrl.target_xy, *slots, height)
        es, command, record = _advance(cparams, noise, es, pose, ranges, _gap(walls, pose[:2], arena), episode.wheels(),
                                       registry=registry, crossed=crossed)
        record = jax.tree.map(np.asarray, record)
        records.append(record)
        if on_tick is not None:
            on_tick(record, episode)
        if bool(es.done):
            break
        episode.tick(np.asarray(command, np.float64))
    stacked = jax.tree.map(lambda *xs: np.stack(xs), *records)
    summary = M.summarise(es.metrics, float(arena.optimal_length))[0]
    return EpisodeResult(summary=summary, metrics=jax.tree.map(np.asarray, es.metrics),
                         records=stacked, episode=episode)
