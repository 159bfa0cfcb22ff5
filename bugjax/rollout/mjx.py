"""Batched rollout on the MJX backend: B episodes (vmap) over T ticks (``lax.scan``), one program.

    arenas = prepare(list_of_envgen_arenas)           # host side, no compile
    run = make_rollout(arenas, ticks=3000)            # jitted; trajectories=True to record ticks
    result = run(arena_idx, algorithm, noise, episode_seed)   # all (B,) / NoiseParams of (B,)
    rows = summarise(result.metrics, arenas.optimal[arena_idx])  # bugjax.metrics.summarise
    arenas = prepare(list_of_envgen_arenas, robot="wheeled")   # the wheeled robot (floor friction
                                                      # and encoder errors come from ``noise``)

Each episode is given by an arena index, an algorithm id (``bugjax.control.ALGORITHMS``), its
noise (``bugjax.noise.NoiseParams`` with (B,) leaves) and an episode seed; its key is
``noise.episode_key(arena seed, episode seed)`` with the arena's recorded seed (0 for hand-made
arenas), so results do not depend on batch layout. ``side`` (s_WF, default ``cparams.wall_side``) and ``cparams``
(``ControlParams``, scalars or (B,) leaves) are optional; everything numeric is an array
argument, so new algorithms, noise levels, seeds or tunables never recompile for the same B.
Finished episodes freeze (physics and controller masked). ``RolloutResult.metrics`` is a
``bugjax.metrics.Metrics`` with (B,) leaves; ``.records`` a ``core.TickRecord`` with (B, T, ...)
leaves when ``trajectories=True``, else None. ``.final`` is the last ``EpisodeState``.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from bugjax import metrics as M
from bugjax import robot
from bugjax import noise as N
from bugjax.control import BUILTIN, ControlParams, Registry
from bugjax.control.algorithms import check_side
from bugjax.control import params as CP
from bugjax.control import state as S
from bugjax.physics import crossings
from bugjax.physics import mjx_backend as P
from bugjax.rollout import core


@dataclasses.dataclass(frozen=True)
class Arenas:
    """A batch of arenas ready for the rollout: physics, targets, seeds and optimal lengths.

    model    ``bugjax.physics.mjx_backend.ArenaModel`` with A arenas
    target   (A, 2) float32 target positions
    seed     (A,) int32 recorded arena seeds (0 where an arena has none)
    optimal  (A,) float64 optimal path lengths (host numpy, for ``metrics.summarise``)
    limit    (A,) int32 ticks an episode in the arena may run (its time limit; an episode freezes
             there like a finished one); None: the scan length alone
    """

    model: P.ArenaModel
    target: jax.Array
    seed: jax.Array
    optimal: np.ndarray
    limit: jax.Array | None = None

    def __len__(self) -> int:
        return int(self.target.shape[0])


@dataclasses.dataclass(frozen=True)
class RolloutResult:
    metrics: M.Metrics
    records: core.TickRecord | None
    final: core.EpisodeState


def prepare(arenas: Sequence, limit=None, **build_kwargs) -> Arenas:
    """``Arenas`` from ``envgen.arena.Arena`` objects; ``limit`` (A,) ticks per arena (a time
    limit scaling with the arena) or None; ``build_kwargs`` go to ``mjx_backend.build``."""
    arenas = list(arenas)
    model = P.build(arenas, **build_kwargs)
    return Arenas(
        model=model,
        target=jnp.asarray(np.array([a.target for a in arenas]), jnp.float32),
        seed=jnp.asarray([int(a.seed or 0) for a in arenas], jnp.int32),
        optimal=np.array([float(a.optimal_length) for a in arenas]),
        limit=None if limit is None else jnp.asarray(np.asarray(limit, np.int32)),
    )


def _gap(model: P.ArenaModel, xy):
    if model.rotated or model.pillar_ids:  # turned boxes or pillars: the physics' own distances
        return P.clearance(model, xy) - robot.BODY_RADIUS
    live = model.wall_pos[:, 2] + model.wall_size[:, 2] > 0
    return M.clearance(model.wall_pos[:, :2], model.wall_size[:, :2], live, xy)


def episode_fn(arenas: Arenas, ticks: int, trajectories: bool, capacity: int, registry: Registry = BUILTIN):
    """The single-episode program (not batched, not jitted): for vmap/jit by ``make_rollout``;
    ``algorithm`` is an id of ``registry``."""

    def episode(idx, algorithm, noise, episode_seed, side, cparams):
        model = P.select_arena(arenas.model, idx)
        target = arenas.target[idx]
        key = N.episode_key(arenas.seed[idx], episode_seed)
        es = core.begin(algorithm, model.start[:2], target, key, side, capacity, model.start[2], registry)

        def body(carry, _):
            data, es = carry
            pose, ranges = P.observe(model, data)
            crossed = crossings.walls_crossed(pose[:2], target, model.wall_pos, model.wall_size, model.ray_pos[0, 2])
            nxt, command, record = core.advance(cparams, noise, es, pose, ranges, _gap(model, pose[:2]),
                                                P.wheels(model, data), registry, crossed)
            if arenas.limit is not None:  # past the arena's own time limit: frozen as it stands
                over = es.tick >= arenas.limit[idx]
                nxt = jax.tree.map(lambda a, b: jnp.where(over, b, a), nxt, es)
                record = dataclasses.replace(record, done=record.done | over)
                frozen = nxt.done | over
            else:
                frozen = nxt.done
            moved = P.tick(model, data, command, noise.floor_friction)
            data = jax.tree.map(lambda a, b: jnp.where(frozen, b, a), moved, data)
            return (data, nxt), (record if trajectories else None)

        (_, final), records = jax.lax.scan(body, (P.reset(model), es), None, length=ticks)
        return final, records

    return episode


def make_rollout(arenas: Arenas, ticks: int = 3000, *, trajectories: bool = False,
                 capacity: int = S.HIT_CAPACITY, registry: Registry = BUILTIN):
    """Jitted ``run(arena_idx, algorithm, noise, episode_seed, side=None, cparams=None)``.

    Shapes: ``arena_idx``, ``algorithm``, ``episode_seed``, ``side`` (B,) int; ``noise`` a
    ``NoiseParams`` with (B,) leaves (``broadcast_noise`` makes one); ``cparams`` a
    ``ControlParams`` (scalar leaves are broadcast). Returns a ``RolloutResult``.
    """
    episode = episode_fn(arenas, ticks, trajectories, capacity, registry)
    batched = jax.jit(jax.vmap(episode))

    def run(arena_idx, algorithm, noise: N.NoiseParams, episode_seed, side=None,
            cparams: ControlParams | None = None) -> RolloutResult:
        arena_idx = jnp.asarray(arena_idx, jnp.int32)
        b = arena_idx.shape[0]
        cparams = ControlParams() if cparams is None else cparams
        registry.check_ids(algorithm)
        side = jnp.full(b, cparams.wall_side, jnp.int32) if side is None else side
        check_side(side)
        side = jnp.asarray(side, jnp.int32)
        cparams = CP.batched(cparams, b, jnp)
        noise = broadcast_noise(noise, b)
        final, records = batched(
            arena_idx, jnp.asarray(algorithm, jnp.int32), noise,
            jnp.asarray(episode_seed, jnp.int32), side, cparams,
        )
        return RolloutResult(metrics=final.metrics, records=records, final=final)

    run.jitted = batched  # exposed for compile counting and AOT lowering
    return run


def broadcast_noise(noise: N.NoiseParams, b: int) -> N.NoiseParams:
    """``noise`` with every leaf broadcast to (b,) and cast to its dtype (``noise.DTYPES``)."""
    return N.NoiseParams(**{
        f.name: jnp.broadcast_to(jnp.asarray(getattr(noise, f.name), N.DTYPES.get(f.name, jnp.float32)), (b,))
        for f in dataclasses.fields(N.NoiseParams)})
