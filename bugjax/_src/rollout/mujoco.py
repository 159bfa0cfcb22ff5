"""Episodes on the MuJoCo C backend: B episodes in lockstep, the controller tick batched.

    result = run_episode(arena, "alg2", noise=make_noise(odometry_sigma=0.05), episode_seed=3)
    result.summary          # dict of bugjax._src.metrics.summarise
    result.records          # core.TickRecord of numpy arrays, (T, ...) per tick run
    result.episode          # the live bugjax._src.physics.mujoco_backend.Episode (inspect, render)
    results = run_episodes([arena_a, arena_b], ["com", "alg2"], episode_seeds=[0, 1])

Every tick, each live episode's ``mujoco_backend.Episode`` is observed (pose, 22 rangefinders,
the wheels) and its collider clearance taken (float64, on the host); then one compiled call of
``core.advance`` vmapped over the B episodes runs noise, controller and metrics for all of them,
and each live episode's physics ticks under its command. An episode stops at success or when its controller stops (its
physics and records stop; its controller state is frozen by ``core.advance``) or after
``ticks`` ticks. The collider clearance counts turned boxes and pillars, and the NLOS wall
count (``bugjax._src.physics.crossings``) is one vmapped compiled call per tick too. One call per tick for the whole batch is what makes this fast: the controller
is a few microseconds of compute behind a dispatch of ~100 us, paid once per tick instead of
once per episode-tick. ``run_episode`` is the same loop with B = 1. The compiled tick is kept per
process (``jax.jit`` cache, one program per batch size and registry).
"""

from __future__ import annotations

import dataclasses
from functools import lru_cache, partial

import jax
import numpy as np

from bugjax._src import metrics as M
from bugjax._src import noise as N
from bugjax._src import robot
from bugjax._src.control import BUILTIN, ControlParams, Registry
from bugjax._src.control import params as CP
from bugjax._src.control import state as S
from bugjax._src.physics import crossings
from bugjax._src.physics import mujoco_backend as P
from bugjax._src.physics import walls as W
from bugjax._src.rollout import core
from envgen.obstacles import clearance

_crossed = jax.jit(jax.vmap(crossings.walls_crossed, in_axes=(0, 0, 0, 0, None, 0, 0, 0)))


@dataclasses.dataclass
class EpisodeResult:
    summary: dict
    metrics: M.Metrics
    records: core.TickRecord | None
    episode: P.Episode


def noise_batch(noise: N.NoiseParams, b: int) -> N.NoiseParams:
    """``noise`` with every leaf broadcast to (b,) (numpy), as the runner's compiled tick takes it."""
    return N.NoiseParams(**{f.name: np.broadcast_to(np.asarray(getattr(noise, f.name)), (b,))
                            for f in dataclasses.fields(N.NoiseParams)})


@lru_cache(maxsize=8)
def _tick(registry: Registry):
    """``core.advance`` over a batch of episodes, compiled once per batch size."""
    return jax.jit(jax.vmap(partial(core.advance, registry=registry)))


def _walls(arenas) -> tuple[np.ndarray, np.ndarray]:
    """Every arena's walls padded to one count: boxes (B, W, 4) float64 and live (B, W)."""
    walls = [np.asarray(a.walls, np.float64).reshape(-1, 4) for a in arenas]
    w = max(1, max(len(x) for x in walls))
    boxes, live = np.zeros((len(walls), w, 4)), np.zeros((len(walls), w), bool)
    for i, x in enumerate(walls):
        boxes[i, :len(x)], live[i, :len(x)] = x, True
    return boxes, live


def _obstacle_gap(arena, xy) -> float:
    """Collider clearance from the arena's turned boxes and pillars (inf without any)."""
    if not (len(arena.obstacles) or len(arena.pillars)):
        return float("inf")

    return clearance(arena.obstacles, arena.pillars, np.asarray(xy, np.float64)) - robot.BODY_RADIUS


def _nlos_slots(arenas, height: float):
    """Every arena's walls and turned boxes as box slots (B, S, 3) centre / half size and
    (B, S) yaw, and its pillars as cylinder slots (B, P, 3), for the NLOS wall count; unused
    slots parked below the floor (``bugjax._src.physics.walls``), counts rounded up to few shapes."""
    def rows(a):
        walls = np.asarray(a.walls, np.float64).reshape(-1, 4)
        walls = np.concatenate([walls, np.zeros((len(walls), 1))], axis=1)
        return np.concatenate([walls, np.asarray(a.obstacles, np.float64).reshape(-1, 5)])

    boxes = [rows(a) for a in arenas]
    s = -(-max(1, max(len(b) for b in boxes)) // 64) * 64
    n_p = -(-max(1, max(len(a.pillars) for a in arenas)) // 8) * 8
    packed = [W.pack(b, float(a.wall_height), s) for a, b in zip(arenas, boxes)]
    pillars = [W.pack_pillars(a.pillars, float(a.wall_height), n_p) for a in arenas]
    return (np.stack([p for p, _ in packed]), np.stack([q for _, q in packed]),
            np.stack([W.pack_yaw(b, s) for b in boxes]),
            np.stack([p for p, _ in pillars]), np.stack([q for _, q in pillars]))


def _stacked(trees):
    return jax.tree.map(lambda *xs: np.stack([np.asarray(x) for x in xs]), *trees)


def run_episodes(arenas, algorithms, noise: N.NoiseParams | None = None, episode_seeds=None, ticks: int = 3000,
                 cparams: ControlParams | None = None, side=None, capacity: int = S.HIT_CAPACITY,
                 robot: str = "planar", registry: Registry = BUILTIN, records: bool = False,
                 on_tick=None) -> list[EpisodeResult]:
    """Run one episode per arena (``envgen.arena.Arena``) in lockstep on MuJoCo C.

    ``algorithms``: names or ids of ``registry``, one per arena; ``ticks`` an int or (B,) (each
    episode's own limit, e.g. a time limit scaling with its arena); ``noise``: ``NoiseParams`` with
    scalar or (B,) leaves; ``episode_seeds`` (B,) (default 0); ``side`` (B,) or a scalar
    (default ``cparams.wall_side``); ``robot`` a ``bugjax._src.robot.ROBOTS`` model (its floor
    friction from ``noise.floor_friction``). ``records``: keep every tick's ``TickRecord``;
    ``on_tick(record, episode)`` is called after each live episode's tick (viewers, video).
    """
    arenas = list(arenas)
    b = len(arenas)
    ids = np.array([registry.id(a) if isinstance(a, str) else int(a) for a in algorithms], np.int32)
    registry.check_ids(ids)
    cparams = ControlParams() if cparams is None else cparams
    side = np.broadcast_to(np.asarray(cparams.wall_side if side is None else side, np.int32), (b,))
    seeds = np.zeros(b, np.int64) if episode_seeds is None else np.asarray(episode_seeds, np.int64)
    noise = N.make_noise() if noise is None else noise
    noise = noise_batch(noise, b)
    sims = [P.Episode.from_arena(a, robot) for a in arenas]
    for sim, mu in zip(sims, noise.floor_friction):
        sim.set_floor_friction(float(mu))
    boxes, live = _walls(arenas)
    height = float(sims[0].layout.ray_pos[0, 2])
    # The NLOS wall count only where an episode has NLOS noise (the error is 0 at any count).
    counted = bool(np.any(noise.nlos_bias != 0) or np.any(noise.nlos_sigma != 0))
    nlos = _nlos_slots(arenas, height) if counted else None
    no_walls = np.zeros(b, np.int32)
    targets = np.array([a.target for a in arenas], np.float32)
    es = _stacked([core.begin(int(ids[i]), np.asarray(a.start, np.float32), np.asarray(a.target, np.float32),
                              N.episode_key(int(a.seed or 0), int(seeds[i])), int(side[i]), capacity,
                              float(a.heading), registry) for i, a in enumerate(arenas)])
    tick = _tick(registry)
    batch_params = CP.batched(cparams, b)
    running = np.ones(b, bool)
    final: list = [None] * b
    kept: list[list] = [[] for _ in range(b)]
    pose, ranges, wheels = np.zeros((b, 3)), np.zeros((b, 22)), np.zeros((b, 2))
    limit = np.broadcast_to(np.asarray(ticks, np.int64), (b,))
    for t in range(int(limit.max(initial=0))):
        for i in np.flatnonzero(running):
            pose[i], ranges[i] = sims[i].observe()
            wheels[i] = sims[i].wheels()
        gap = M.clearance(boxes[:, :, :2], boxes[:, :, 2:], live, pose[:, None, :2], np)
        gap = np.minimum(gap, [_obstacle_gap(a, pose[i, :2]) for i, a in enumerate(arenas)])
        crossed = (_crossed(pose[:, :2].astype(np.float32), targets, nlos[0], nlos[1], height, *nlos[2:])
                   if counted else no_walls)
        es, command, record = tick(batch_params, noise, es, pose, ranges, gap, wheels, crossed=crossed)
        done, command = jax.device_get((es.done, command))
        if records or on_tick is not None:
            record = jax.device_get(record)
        for i in np.flatnonzero(running):
            if records or on_tick is not None:
                mine = jax.tree.map(lambda x: x[i], record)
                if records:
                    kept[i].append(mine)
                if on_tick is not None:
                    on_tick(mine, sims[i])
            if done[i] or t + 1 >= limit[i]:  # at success, a stop, or the episode's own tick limit
                running[i] = False
            else:
                sims[i].tick(np.asarray(command[i], np.float64))
        stopped = [i for i in range(b) if final[i] is None and not running[i]]
        if stopped:
            metrics = jax.device_get(es.metrics)
            for i in stopped:
                final[i] = jax.tree.map(lambda x: x[i], metrics)
        if not running.any():
            break
    metrics = jax.device_get(es.metrics)
    out = []
    for i, arena in enumerate(arenas):
        m = final[i] if final[i] is not None else jax.tree.map(lambda x: x[i], metrics)
        out.append(EpisodeResult(summary=M.summarise(m, float(arena.optimal_length), arena.study_optimal_length)[0], metrics=m,
                                 records=_stacked(kept[i]) if records else None, episode=sims[i]))
    return out


def run_episode(arena, algorithm, noise: N.NoiseParams | None = None, episode_seed: int = 0,
                ticks: int = 3000, cparams: ControlParams | None = None, side: int | None = None,
                capacity: int = S.HIT_CAPACITY, on_tick=None, robot: str = "planar",
                registry: Registry = BUILTIN) -> EpisodeResult:
    """Run one episode of ``algorithm`` (name or id of ``registry``) in ``arena``: ``run_episodes``
    with one episode, its tick records kept; ``side`` defaults to ``cparams.wall_side``."""
    return run_episodes([arena], [algorithm], noise, [episode_seed], ticks, cparams, side, capacity, robot,
                        registry, records=True, on_tick=on_tick)[0]
