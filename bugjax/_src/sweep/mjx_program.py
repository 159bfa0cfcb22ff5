"""The sweep's MJX backend: one compiled program per sweep, and the cache that keeps programs.

:class:`MjxBackend` is ``bugjax._src.rollout.mjx.program`` (``lax.scan`` over ticks of the vmapped
episode step, finished episodes frozen) with the batch axis sharded over the chosen local
devices. Every chunk is padded to the same size, so the program is compiled once, and its memory
is checked against the device before its first run (``bugjax._src.sweep.sizing.check``). The same
program records the per-tick ``TickRecord``s of the ``[trajectories]`` episodes of a chunk (K
batch positions, K the most any chunk holds: :func:`records_per_chunk`), so the trajectory table
comes from the chunks themselves.

A program depends on :func:`program_key` (arenas, robot, algorithm registry, time limit, the
algorithms it dispatches to, whether it counts NLOS walls) besides its batch; all else an episode varies in is an argument
(:func:`program_args`). :class:`Programs` keeps compiled programs by that key, so resumed runs,
sweeps differing only in arguments and a union of sweeps (``bugjax._src.sweep.union``) compile each
program once. The local sweep loop (``bugjax._src.sweep.engine``), the Ray workers
(``bugjax._src.sweep.ray_backend``), chunk sizing and ``bugjax._src.bench`` all run this one program.
"""

from __future__ import annotations

import json
import time

import jax
import mujoco
import numpy as np

from bugjax._src import compile_cache, limits
from bugjax._src.control.state import HIT_CAPACITY
from bugjax._src.errors import BugjaxError
from bugjax._src.metrics import summarise
from bugjax._src.rollout import mjx as R
from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import plan as P
from bugjax._src.sweep import shard, sizing, version
from bugjax._src.sweep.backend import (
    LocalBackend,
    joined,
    metric_columns,
    trajectory_table,
)
from bugjax._src.sweep.config import SweepConfig


def noise_params(config: SweepConfig, noise_idx: np.ndarray):
    """``bugjax._src.noise.NoiseParams`` with (B,) host leaves for the episodes' noise points."""

    points = [jax.tree.map(np.asarray, p.params()) for p in config.noise]
    return jax.tree.map(lambda *leaves: np.stack(leaves)[np.asarray(noise_idx)], *points)


class MjxBackend(LocalBackend):
    """The batched MJX program (``bugjax._src.rollout.mjx.program``), sharded over ``devices``,
    compiled once for ``size`` episodes, recording the ticks of ``record`` (K) of them at the batch
    positions it is given (0: none). Before its first run the compiled program's memory is checked
    against the device (``sizing.check``: one line naming what fits)."""

    def __init__(self, config: SweepConfig, devices, record: int = 0, size: int | None = None,
                 arenas=None, check_memory: bool = True, algorithms=None, nlos: bool | None = None):

        self.config = config
        self.devices = devices
        if config.physics == "warp" and len(devices) > 1:  # its contact buffer is one for the whole batch
            raise BugjaxError(f'physics "warp" runs on one device; got {len(devices)}: pass --devices 1')
        self.sharding = shard.sharding(devices)
        self.arenas = prepare(config) if arenas is None else arenas
        self.size = shard.padded(size or min(config.chunk_size, config.n_episodes), len(devices))
        if check_memory:  # the estimate, before a compile; a probe of chunk_size auto is measured instead
            limits.check_batch_memory(self.size, devices)
        self.registry = program_registry(config, algorithms)
        self.record = int(record)
        self.nlos = config.nlos if nlos is None else bool(nlos)
        self.jitted = R.program(self.arenas, scan_ticks(config, self.arenas), record=self.record,
                                capacity=HIT_CAPACITY, registry=self.registry, sharding=self.sharding,
                                nlos=self.nlos)
        self.compiled = None
        self.checked = False
        self.compile_s = 0.0
        self.device = shard.describe(devices)
        self.key = program_key(config, algorithms=algorithms, nlos=self.nlos)  # what it was built for (Programs sets a union's)

    def bound(self, config: SweepConfig) -> "MjxBackend":
        """This compiled program running ``config``'s episodes: ``config`` may differ from the one
        it was built for only in what the program takes as arguments (``[control]``, noise
        values, seeds, which of its algorithms), never in arenas, robot, ticks or registry, and
        NLOS noise only if the program counts NLOS walls."""
        key = program_key(config)
        if key[:2] != self.key[:2] or not set(key[2]) <= set(self.key[2]) or key[3] > self.key[3]:
            raise ValueError(f"{config.name} needs another program than {self.config.name}")
        self.config = config
        return self

    def indexed(self, host_args: tuple, rec=()) -> tuple:
        """The program's host arguments: ``host_args`` (``program_args``, ``size`` rows) and, when it
        records K episodes, their batch positions ``rec`` (at most K) padded to K with position 0
        (records :meth:`execute` drops)."""
        rec = np.asarray(rec, np.int32)
        if len(rec) > self.record:
            raise ValueError(f"{len(rec)} episodes to record; the program records {self.record}")
        if not self.record:
            return tuple(host_args)
        return (*host_args, np.concatenate([rec, np.zeros(self.record - len(rec), np.int32)]))

    def host_inputs(self, plan: P.Plan, rec=()):
        """The program's arguments for ``plan`` (host numpy), padded to ``size``, recording the
        episodes at positions ``rec`` of ``plan``."""

        return self.indexed(program_args(self.config, plan.take(shard.pad(np.arange(len(plan)), self.size))), rec)

    def place(self, host_args):
        """``host_args`` on the mesh: the per-episode ones split over it, the record positions on every device."""

        return (*shard.put(host_args[:6], self.sharding), *shard.put(host_args[6:], shard.replicated(self.sharding)))

    def inputs(self, plan: P.Plan):
        """The program's arguments for ``plan``, padded to ``size`` and placed on the mesh."""
        return self.place(self.host_inputs(plan))

    def compile(self, args):
        """The compiled program (compiled here on first use, timed in ``compile_s``)."""
        if self.compiled is None:
            t0 = time.perf_counter()
            key = json.dumps([self.key, self.record, self.nlos, version.program_version(), mujoco.__version__],
                             default=str)
            self.compiled = compile_cache.compile_program(self.jitted, args, key)
            self.compile_s += time.perf_counter() - t0
        return self.compiled

    def prepare(self, plan: P.Plan) -> None:
        """Compile for ``plan``'s first episodes and check the program fits the device (``sizing.check``)."""

        compiled = self.compile(self.inputs(plan.take(np.arange(min(self.size, len(plan))))))
        sizing.check(compiled, self.size, self.devices)
        self.checked = True

    def execute(self, host_args, n: int, recorded: int = 0):
        """Final episode states of the first ``n`` episodes of ``host_args`` (:meth:`indexed`'s,
        ``size`` rows) and the records of the first ``recorded`` positions it names (None when 0),
        as host numpy trees."""

        args = self.place(host_args)
        compiled = self.compile(args)
        if not self.checked:
            sizing.check(compiled, self.size, self.devices)
            self.checked = True
        final, records = compiled(*args)
        final = jax.tree.map(lambda x: np.asarray(x)[:n], jax.device_get(final))
        if not recorded:
            return final, None
        return final, jax.tree.map(lambda x: np.asarray(x)[:recorded], jax.device_get(records))

    def run(self, plan: P.Plan, rec=()):
        """Final episode states of ``plan``'s episodes and the records of those at positions ``rec``
        (None when none), as host numpy trees."""
        return self.execute(self.host_inputs(plan, rec), len(plan), len(rec))

    def chunk(self, plan: P.Plan, rows: np.ndarray, traced: np.ndarray):
        final, records = self.run(plan.take(rows), traced - rows[0])
        table = trajectory_table(self.config, traced, records) if len(traced) else None
        return self.columns(final, plan.arena[rows]), table

    def trajectories(self, plan: P.Plan, episodes: np.ndarray) -> dict[str, np.ndarray]:
        """The table of ``episodes`` through this program, ``record`` of them per run."""
        if not self.record:
            raise ValueError("the program records no ticks")
        parts = []
        for lo in range(0, len(episodes), self.record):
            span = np.arange(lo, min(lo + self.record, len(episodes)))
            _, records = self.run(plan.take(span), np.arange(len(span)))
            parts.append(trajectory_table(self.config, episodes[span], records))
        return joined(parts)

    def columns(self, final, arena_rows) -> dict[str, np.ndarray]:
        """Metric columns of final states whose arenas are rows ``arena_rows`` of ``arenas``."""

        rows = np.asarray(arena_rows)
        return metric_columns(summarise(final.metrics, self.arenas.optimal[rows], self.arenas.study_optimal[rows]),
                              self.config.length_metric)

    def metrics(self, plan: P.Plan) -> dict[str, np.ndarray]:
        final, _ = self.run(plan)
        return self.columns(final, plan.arena)


def records_per_chunk(config: SweepConfig, traced: np.ndarray) -> int:
    """K of a sweep's program: the most of the episodes ``traced`` that any one chunk holds (0: none)."""
    traced = np.asarray(traced, np.int64)
    return int(np.bincount(traced // config.chunk_size).max()) if len(traced) else 0


def prepare(config: SweepConfig, arenas=None, **build_kwargs):
    """``bugjax._src.rollout.mjx.Arenas`` of the config's arenas (or of ``arenas``), with the per-arena
    tick limits when the time limit scales with the optimal path."""

    arenas = arena_io.arenas(config) if arenas is None else list(arenas)
    limit = None
    if config.scaling is not None:
        limit = [config.limit.ticks(a.optimal_length) for a in arenas]
    build_kwargs.setdefault("robot", config.robot)
    build_kwargs.setdefault("physics", config.physics)
    return R.prepare(arenas, limit=limit, **build_kwargs)


def scan_ticks(config: SweepConfig, arenas) -> int:
    """Ticks the compiled program scans: the config's, or the longest per-arena limit."""
    return config.ticks if arenas.limit is None else int(np.max(np.asarray(arenas.limit)))


def program_registry(config: SweepConfig, algorithms=None):
    """The registry a sweep's program compiles: the config's (built-ins, then its user
    algorithms) dispatching only to ``algorithms`` (names; default the config's)."""
    return config.registry.only(config.algorithms if algorithms is None else algorithms)


def program_key(config: SweepConfig, arenas=None, algorithms=None, nlos: bool | None = None) -> tuple:
    """What a sweep's compiled MJX program depends on besides its batch: the arenas (the config's,
    or ``arenas``: ``(ArenaRef, spec)`` pairs, a union's), the robot, the algorithm registry, the
    time limit, the algorithms it dispatches to (``algorithms``, default the config's; in
    id order) and whether it counts NLOS walls (``nlos``, default ``config.nlos``). Configs with
    the same key run in one program (everything else, the algorithm ids among it, is an
    argument)."""
    c = config.canonical()
    pairs = [(r, config.spec) for r in config.arenas] if arenas is None else arenas
    fixed = {k: c.get(k) for k in ("robot", "robot_model_sha256", "user_algorithms", "time_limit", "physics")}
    fixed["arenas"] = [[r.canonical(), dict(spec)] for r, spec in pairs]
    registry = program_registry(config, algorithms)
    dispatched = tuple(registry.names[i] for i in registry.dispatched)
    return json.dumps(fixed, sort_keys=True, default=str), config.ticks, dispatched, config.nlos if nlos is None else bool(nlos)


class Programs:
    """Compiled MJX programs kept for reuse: by program key (``program_key``), devices,
    episodes recorded (K) and batch size, the ``most`` recently made. Pass one to several ``run`` calls (a study
    set, resumed runs, configs differing only in ``[control]``) and each program compiles once;
    ``compiles`` counts the programs built."""

    def __init__(self, most: int = 4):
        self.most = most
        self.compiles = 0
        self._programs: dict = {}
        self._arenas: dict = {}

    def arenas(self, config: SweepConfig, arenas=None):
        """``config``'s prepared arenas (or ``arenas``' pairs, a union's), built once per program key:
        a sweep's programs (by batch and records), and a union over the same arenas, share them."""
        key = program_key(config, arenas)[:2]  # the arenas do not depend on the algorithms
        if key not in self._arenas:
            if len(self._arenas) >= self.most:
                self._arenas.pop(next(iter(self._arenas)))
            built = None if arenas is None else [arena_io._arena(r, spec) for r, spec in arenas]
            self._arenas[key] = prepare(config, built)
        return self._arenas[key]

    def __len__(self) -> int:
        return len(self._programs)

    def get(self, config: SweepConfig, devices, record: int = 0, size: int | None = None,
            arenas=None, check_memory: bool = True, algorithms=None, nlos: bool | None = None) -> MjxBackend:
        """The program for ``config`` on ``devices`` (built on first use), bound to ``config``;
        ``record``: the episodes of a batch it records (K); ``arenas``: ``(ArenaRef, spec)`` pairs to
        run instead of the config's (a union's, whose program ``bound`` does not check), ``size`` the
        batch (default the chunk size), ``algorithms`` the names it dispatches to (default the
        config's; a union's are all its sweeps'), ``nlos`` whether it counts NLOS walls (default
        the config's; a union's: any of its sweeps')."""

        batch = shard.padded(size or min(config.chunk_size, config.n_episodes), len(devices))
        key = (program_key(config, arenas, algorithms, nlos), tuple(d.id for d in devices), int(record), batch)
        if key not in self._programs:
            if len(self._programs) >= self.most:
                self._programs.pop(next(iter(self._programs)))
            self._programs[key] = MjxBackend(config, devices, record=record, size=batch,
                                             arenas=self.arenas(config, arenas), check_memory=check_memory,
                                             algorithms=algorithms, nlos=key[0][3])
            self._programs[key].key = key[0]
            self.compiles += 1
        backend = self._programs[key]
        return backend if arenas is not None else backend.bound(config)


def program_args(config: SweepConfig, plan: P.Plan, arena_index=None) -> tuple:
    """``bugjax._src.rollout.mjx.episode_fn``'s arguments for ``plan``'s episodes, host numpy with (B,)
    leaves: ``(arena_idx, algorithm, noise, episode_seed, side, cparams)``. ``arena_index`` maps
    the config's arena positions to rows of the prepared ``Arenas`` (identity when None)."""
    arenas = plan.arena if arena_index is None else np.asarray(arena_index)[plan.arena]
    ids = config.registry.ids
    alg_ids = np.array([ids[a] for a in config.algorithms], np.int32)
    params = config.episode_control(plan.variant)
    return (
        arenas.astype(np.int32),
        alg_ids[plan.algorithm],
        noise_params(config, plan.noise),
        plan.seed.astype(np.int32),
        np.asarray(params.wall_side, np.int32),  # s_WF: -1 (wall on the left) unless [control] says
        params,
    )
