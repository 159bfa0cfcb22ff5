"""Batched rollout on the MJX backend: B episodes over T ticks (``lax.scan`` of the vmapped tick), one program.

    arenas = prepare(list_of_envgen_arenas)           # host side, no compile
    run = make_rollout(arenas, ticks=3000)            # jitted; trajectories=True to record ticks
    result = run(arena_idx, algorithm, noise, episode_seed)   # all (B,) / NoiseParams of (B,)
    rows = summarise(result.metrics, arenas.optimal[arena_idx])  # bugjax._src.metrics.summarise
    arenas = prepare(list_of_envgen_arenas, robot="wheeled")   # the wheeled robot (floor friction
                                                      # and encoder errors come from ``noise``)

Each episode is given by an arena index, an algorithm id (``bugjax._src.control.ALGORITHMS``), its
noise (``bugjax._src.noise.NoiseParams`` with (B,) leaves) and an episode seed; its key is
``noise.episode_key(arena seed, episode seed)`` with the arena's recorded seed (0 for hand-made
arenas), so results do not depend on batch layout. ``side`` (s_WF, default ``cparams.wall_side``) and ``cparams``
(``ControlParams``, scalars or (B,) leaves) are optional; everything numeric is an array
argument, so new algorithms, noise levels, seeds or tunables never recompile for the same B.
Finished episodes freeze (physics and controller masked). ``RolloutResult.metrics`` is a
``bugjax._src.metrics.Metrics`` with (B,) leaves; ``.records`` a ``core.TickRecord`` with (B, T, ...)
leaves when ``trajectories=True``, else None. ``.final`` is the last ``EpisodeState``. A sweep's
``program(..., record=K)`` records only the K episodes at the batch positions it is given.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import jax
import jax.numpy as jnp
import numpy as np

from bugjax._src import metrics as M
from bugjax._src import noise as N
from bugjax._src.control import BUILTIN, ControlParams, Registry
from bugjax._src.control import params as CP
from bugjax._src.control import state as S
from bugjax._src.control.registry import check_side
from bugjax._src.physics import crossings
from bugjax._src.physics import mjx_backend as P
from bugjax._src.rollout import core


@dataclasses.dataclass(frozen=True)
class Arenas:
    """A batch of arenas ready for the rollout: physics, targets, seeds and optimal lengths.

    model    ``bugjax._src.physics.mjx_backend.ArenaModel`` with A arenas
    target   (A, 2) float32 target positions
    seed     (A,) int32 recorded arena seeds (0 where an arena has none)
    optimal  (A,) float64 optimal path lengths (host numpy, for ``metrics.summarise``)
    study_optimal (A,) float64 the study's A* lengths (``Arena.study_optimal_length``; NaN where
             the grid is not the study's)
    limit    (A,) int32 ticks an episode in the arena may run (its time limit; an episode freezes
             there like a finished one); None: the scan length alone
    """

    model: P.ArenaModel
    target: jax.Array
    seed: jax.Array
    optimal: np.ndarray
    limit: jax.Array | None = None
    study_optimal: np.ndarray | None = None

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
        study_optimal=np.array([float(a.study_optimal_length) for a in arenas]),
    )


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class Carry:
    """What the episode program carries from tick to tick (brax-style state).

    data   mjx.Data           the physics state (frozen once the episode is done)
    state  core.EpisodeState  controller, odometry estimate, metrics
    """

    data: object
    state: core.EpisodeState


def begin(arenas: Arenas, idx, algorithm, episode_seed, side, capacity: int = S.HIT_CAPACITY,
          registry: Registry = BUILTIN) -> Carry:
    """The episode at t = 0 in arena ``idx``: the physics at rest at the start, the controller's
    initial state, the key ``noise.episode_key(arena seed, episode_seed)``."""
    model = P.select_arena(arenas.model, idx)
    key = N.episode_key(arenas.seed[idx], episode_seed)
    es = core.begin(algorithm, model.start[:2], arenas.target[idx], key, side, capacity, model.start[2], registry)
    return Carry(P.reset(model), es)


def step(arenas: Arenas, idx, noise: N.NoiseParams, cparams: ControlParams, carry: Carry,
         registry: Registry = BUILTIN, nlos: bool = True) -> tuple[Carry, core.TickRecord]:
    """One control tick: observe, ``core.advance`` (noise, controller, metrics), then the physics
    tick under the command; a done episode's physics is frozen (masked, not skipped), and so is
    an episode past its arena's own tick limit (``Arenas.limit``). ``nlos`` (static): count the
    walls between the robot and the target for the NLOS distance error; a program whose episodes
    have no NLOS noise passes False and skips the count (the error is 0 at any count)."""
    model = P.select_arena(arenas.model, idx)
    pose, ranges = P.observe(model, carry.data)
    crossed = walls_crossed(model, pose[:2], arenas.target[idx]) if nlos else None
    nxt, command, record = core.advance(cparams, noise, carry.state, pose, ranges, P.clearance(model, pose[:2]),
                                        P.wheels(model, carry.data), registry, crossed)
    frozen = nxt.done
    if arenas.limit is not None:  # past the arena's own time limit: frozen as it stands
        over = carry.state.tick >= arenas.limit[idx]
        nxt = jax.tree.map(lambda a, b: jnp.where(over, b, a), nxt, carry.state)
        record = dataclasses.replace(record, done=record.done | over)
        frozen = frozen | over
    moved = P.tick(model, carry.data, command, noise.floor_friction)
    data = moved.where(frozen, carry.data)  # Warp's contact buffer is the batch's: not per episode
    return Carry(data, nxt), record


def walls_crossed(model: P.ArenaModel, xy, target):
    """Walls between ``xy`` and the target (the NLOS count): the solid stretches of the segment
    through the union of the walls, turned boxes and pillars (``bugjax._src.physics.crossings``)."""
    return crossings.walls_crossed(xy, target, model.wall_pos, model.wall_size, model.ray_pos[0, 2],
                                   model.wall_yaw if model.rotated else None,
                                   model.pillar_pos if model.pillar_ids else None,
                                   model.pillar_size if model.pillar_ids else None)


def simulate(arenas: Arenas, idx, noise, cparams, carry: Carry, ticks: int, trajectories: bool = False,
             registry: Registry = BUILTIN, nlos: bool = True):
    """``ticks`` steps from ``carry`` (``lax.scan``): ``(Carry, TickRecord (T, ...) or None)``."""

    def body(c, _):
        c, record = step(arenas, idx, noise, cparams, c, registry, nlos)
        return c, (record if trajectories else None)

    return jax.lax.scan(body, carry, None, length=ticks)


def episode_fn(arenas: Arenas, ticks: int, trajectories: bool, capacity: int, registry: Registry = BUILTIN,
               nlos: bool = True):
    """The single-episode program (not batched, not jitted): ``begin`` then ``ticks`` ``step``s;
    ``episode(idx, algorithm, noise, episode_seed, side, cparams) -> (final EpisodeState,
    records or None)``, ``algorithm`` an id of ``registry``. Its ``vmap`` is what ``program``
    computes, bit for bit."""

    def episode(idx, algorithm, noise, episode_seed, side, cparams):
        carry = begin(arenas, idx, algorithm, episode_seed, side, capacity, registry)
        final, records = simulate(arenas, idx, noise, cparams, carry, ticks, trajectories, registry, nlos)
        return final.state, records

    return episode


def program(arenas: Arenas, ticks: int, *, trajectories: bool = False, record: int = 0,
            capacity: int = S.HIT_CAPACITY, registry: Registry = BUILTIN, sharding=None, nlos: bool = True):
    """The batched episode program every caller runs, jitted: ``begin`` for every episode, then one
    ``lax.scan`` over ``ticks`` of ``step`` vmapped over the batch (``vmap`` of ``episode_fn``
    turned inside out, as JAX's scan batching does it, so that a tick may pick episodes out of the
    batch); its batch axis split by ``sharding`` (a ``jax.sharding.NamedSharding`` of the leading
    axis) when given.

    ``(idx, algorithm, noise, episode_seed, side, cparams[, rec]) -> (final EpisodeState, records)``,
    each argument and the final state with a leading (B,) axis (``mjx_program.program_args`` lays a
    sweep's out). ``records``: ``core.TickRecord`` of every episode, (B, T, ...), when
    ``trajectories``; of the episodes at batch positions ``rec`` ((K,) int32, replicated over
    the devices), (K, T, ...), when ``record`` = K > 0 (a static size: K records gathered per tick);
    otherwise None and no ``rec``. ``nlos``: whether ``step`` counts NLOS walls (False only for
    a batch without NLOS noise: the same results, without the count).
    """
    if trajectories and record:
        raise ValueError("record every episode (trajectories) or K of them (record), not both")
    def batched(idx, algorithm, noise, episode_seed, side, cparams, *rec):
        sized = dataclasses.replace(arenas, model=P.for_batch(arenas.model, idx.shape[0]))
        begin_all = jax.vmap(lambda i, a, s, w: begin(sized, i, a, s, w, capacity, registry))
        step_all = jax.vmap(lambda i, n, c, carry: step(sized, i, n, c, carry, registry, nlos))

        def body(carry, _):
            carry, ticked = step_all(idx, noise, cparams, carry)
            if trajectories:
                return carry, ticked
            return carry, jax.tree.map(lambda x: x[rec[0]], ticked) if record else None

        final, records = jax.lax.scan(body, begin_all(idx, algorithm, episode_seed, side), None, length=ticks)
        return final.state, jax.tree.map(lambda x: jnp.swapaxes(x, 0, 1), records)

    if sharding is None:
        return jax.jit(batched)
    one = jax.sharding.NamedSharding(sharding.mesh, jax.sharding.PartitionSpec())
    if not record:
        return jax.jit(batched, in_shardings=sharding, out_shardings=sharding)
    return jax.jit(batched, in_shardings=(sharding,) * 6 + (one,), out_shardings=(sharding, one))


def make_rollout(arenas: Arenas, ticks: int = 3000, *, trajectories: bool = False,
                 capacity: int = S.HIT_CAPACITY, registry: Registry = BUILTIN):
    """Jitted ``run(arena_idx, algorithm, noise, episode_seed, side=None, cparams=None)``.

    Shapes: ``arena_idx``, ``algorithm``, ``episode_seed``, ``side`` (B,) int; ``noise`` a
    ``NoiseParams`` with (B,) leaves (``broadcast_noise`` makes one); ``cparams`` a
    ``ControlParams`` (scalar leaves are broadcast). Returns a ``RolloutResult``.
    """
    batched = program(arenas, ticks, trajectories=trajectories, capacity=capacity, registry=registry)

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
