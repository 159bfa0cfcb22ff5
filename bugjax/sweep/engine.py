"""The sweep engine: config -> flattened episodes -> chunks -> backend -> Parquet, resumable.

``run(config, out)`` validates the output folder against the config (resume, or refuse a
different config unless ``force``), builds the arenas, then runs the chunks not yet on disk:

* ``mjx``: one compiled program per sweep, ``jit(vmap(episode))`` of
  ``bugjax.rollout.mjx.episode_fn`` (``lax.scan`` over ticks, finished episodes frozen), with
  the batch axis sharded over the chosen local devices. Every chunk is padded to the same
  size, so the program is compiled once (ahead of time, timed separately).
* ``mujoco``: ``bugjax.rollout.run_episode`` (MuJoCo C physics) in a process pool, one
  episode per task, ``workers`` processes (default: one per core).
* ``ray``: the mjx program's chunks on a Ray cluster (``bugjax.sweep.ray_backend``), written
  here by this same loop.

Each finished chunk is written atomically (``bugjax.sweep.storage``), so an interruption
loses at most the chunk in flight. A tqdm bar shows episodes done, episodes/s and the ETA.
"""

from __future__ import annotations

import json
import os
import time
import uuid
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from bugjax import __version__, limits
from bugjax.sweep import arenas as arena_io
from bugjax.sweep import plan as P
from bugjax.sweep import storage, version
from bugjax.sweep.config import SweepConfig


@dataclass
class SweepRun:
    """What one call of :func:`run` did (times in seconds, compile excluded from ``wall_s``)."""

    out: Path
    n_episodes: int
    ran_chunks: list[int]
    skipped_chunks: list[int]
    ran_episodes: int = 0
    wall_s: float = 0.0
    compile_s: float = 0.0
    device: str = ""

    @property
    def episodes_per_s(self) -> float:
        return self.ran_episodes / self.wall_s if self.wall_s > 0 else float("nan")


def manifest(config: SweepConfig) -> dict:
    """The sweep folder's manifest: the config and its hash, the code version, the full
    ``ControlParams`` (defaults included) and the sizes."""
    return {
        "format": storage.FORMAT,
        "name": config.name,
        "config_hash": config.hash,
        "code_version": version.code_version(),
        "control": config.control_values(),
        "config": config.to_dict(),
        "package_version": __version__,
        "n_episodes": config.n_episodes,
        "chunk_size": config.chunk_size,
        "n_chunks": config.n_chunks,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def _noise_params(config: SweepConfig, noise_idx: np.ndarray):
    """``bugjax.noise.NoiseParams`` with (B,) host leaves for the episodes' noise points."""
    from bugjax.noise import FP_MODELS, ODOMETRY_MODELS, NoiseParams

    pts = config.noise
    column = lambda values, dtype: np.asarray(values, dtype)[noise_idx]  # noqa: E731
    return NoiseParams(
        odo_sigma=column([p.odometry_sigma for p in pts], np.float32),
        odo_model=column([ODOMETRY_MODELS[p.odometry_model] for p in pts], np.int32),
        p_fp=column([p.p_fp for p in pts], np.float32),
        p_fn=column([p.p_fn for p in pts], np.float32),
        dist_sigma=column([p.distance_sigma for p in pts], np.float32),
        fp_model=column([FP_MODELS[p.fp_model] for p in pts], np.int32),
        radius_mismatch=column([p.wheel_radius_mismatch for p in pts], np.float32),
        base_error=column([p.wheel_base_error for p in pts], np.float32),
        encoder_ticks=column([p.encoder_ticks for p in pts], np.int32),
        calibration_sigma=column([p.calibration_sigma for p in pts], np.float32),
        floor_friction=column([p.floor_friction for p in pts], np.float32),
        range_sigma=column([p.range_sigma for p in pts], np.float32),
        p_dropout=column([p.range_dropout for p in pts], np.float32),
        p_spurious=column([p.range_spurious for p in pts], np.float32),
        nlos_bias=column([p.nlos_bias for p in pts], np.float32),
        nlos_sigma=column([p.nlos_sigma for p in pts], np.float32),
        alias_scale=column([p.alias_scale for p in pts], np.float32),
    )


def _columns(summaries: list[dict]) -> dict[str, np.ndarray]:
    names = [name for name, _ in storage.METRIC_COLUMNS]
    return {n: np.array([s[n] for s in summaries]) for n in names}


class MjxBackend:
    """The batched MJX program, sharded over ``devices``, compiled once for ``size`` episodes."""

    def __init__(self, config: SweepConfig, devices, trajectories: bool = False, size: int | None = None,
                 arenas=None):
        import jax

        from bugjax.control.state import HIT_CAPACITY
        from bugjax.rollout import mjx as R
        from bugjax.sweep import shard

        self.config = config
        self.devices = devices
        self.sharding = shard.sharding(devices)
        self.arenas = prepare(config) if arenas is None else arenas
        self.size = shard.padded(size or min(config.chunk_size, config.n_episodes), len(devices))
        limits.check_batch_memory(self.size, devices)
        episode = R.episode_fn(self.arenas, scan_ticks(config, self.arenas), trajectories, HIT_CAPACITY,
                               config.registry)
        self.jitted = jax.jit(jax.vmap(episode), in_shardings=self.sharding, out_shardings=self.sharding)
        self.compiled = None
        self.compile_s = 0.0
        self.records = trajectories

    def _inputs(self, plan: P.Plan):
        """The program's arguments for ``plan``, padded to ``size`` and placed on the mesh."""
        from bugjax.sweep import shard

        p = plan.take(shard.pad(np.arange(len(plan)), self.size))
        return shard.put(program_args(self.config, p), self.sharding)

    def run(self, plan: P.Plan):
        """Final episode states (and records) of ``plan``'s episodes, as host numpy trees."""
        import jax

        args = self._inputs(plan)
        if self.compiled is None:
            t0 = time.perf_counter()
            self.compiled = self.jitted.lower(*args).compile()
            self.compile_s = time.perf_counter() - t0
        final, records = self.compiled(*args)
        n = len(plan)
        cut = lambda x: np.asarray(x)[:n]  # noqa: E731
        return jax.tree.map(cut, jax.device_get(final)), (
            None if records is None else jax.tree.map(cut, jax.device_get(records)))

    def trajectories(self, plan: P.Plan, episodes: np.ndarray) -> dict[str, np.ndarray]:
        _, records = self.run(plan)
        return _trajectory_table(self.config, episodes, records)

    def metrics(self, plan: P.Plan) -> dict[str, np.ndarray]:
        from bugjax.metrics import summarise

        final, _ = self.run(plan)
        return _columns(summarise(final.metrics, self.arenas.optimal[plan.arena]))


def prepare(config: SweepConfig, arenas=None, **build_kwargs):
    """``bugjax.rollout.mjx.Arenas`` of the config's arenas (or of ``arenas``), with the per-arena
    tick limits when the time limit scales with the optimal path."""
    from bugjax.rollout import mjx as R

    arenas = arena_io.arenas(config) if arenas is None else list(arenas)
    limit = None
    if config.scaling is not None:
        limit = [config.limit.ticks(a.optimal_length) for a in arenas]
    build_kwargs.setdefault("robot", config.robot)
    return R.prepare(arenas, limit=limit, **build_kwargs)


def scan_ticks(config: SweepConfig, arenas) -> int:
    """Ticks the compiled program scans: the config's, or the longest per-arena limit."""
    return config.ticks if arenas.limit is None else int(np.max(np.asarray(arenas.limit)))


def program_args(config: SweepConfig, plan: P.Plan, arena_index=None) -> tuple:
    """``bugjax.rollout.mjx.episode_fn``'s arguments for ``plan``'s episodes, host numpy with (B,)
    leaves: ``(arena_idx, algorithm, noise, episode_seed, side, cparams)``. ``arena_index`` maps
    the config's arena positions to rows of the prepared ``Arenas`` (identity when None)."""
    from bugjax.control.params import batched

    b = len(plan)
    arenas = plan.arena if arena_index is None else np.asarray(arena_index)[plan.arena]
    ids = config.registry.ids
    alg_ids = np.array([ids[a] for a in config.algorithms], np.int32)
    params = config.control_params()
    return (
        arenas.astype(np.int32),
        alg_ids[plan.algorithm],
        _noise_params(config, plan.noise),
        plan.seed.astype(np.int32),
        np.full(b, params.wall_side, np.int32),  # s_WF: -1 (wall on the left) unless [control] says
        batched(params, b),
    )


def _episode_task(task):
    """Worker side of the MuJoCo C backend: one episode -> (summary dict, records or None)."""
    ref, spec, algorithm, point, seed, limit, keep_records, control, robot, users = task
    from bugjax.control import ControlParams
    from bugjax.control.user import registry_of
    from bugjax.noise import make_noise
    from bugjax.rollout import run_episode

    arena = arena_io._arena(ref, spec)
    ticks = limit.ticks(arena.optimal_length)
    noise = make_noise(point.odometry_sigma, point.odometry_model, point.p_fp, point.p_fn, point.distance_sigma,
                       point.fp_model, point.wheel_radius_mismatch, point.wheel_base_error, point.encoder_ticks,
                       point.calibration_sigma, point.floor_friction, point.range_sigma, point.range_dropout,
                       point.range_spurious, point.nlos_bias, point.nlos_sigma, point.alias_scale)
    result = run_episode(arena, algorithm, noise=noise, episode_seed=int(seed), ticks=ticks,
                         cparams=ControlParams(**dict(control)), robot=robot, registry=registry_of(users))
    return result.summary, (result.records if keep_records else None)


def _worker_init():
    os.environ.setdefault("JAX_PLATFORMS", "cpu")


class MujocoBackend:
    """MuJoCo C single-episode runner over a spawn-context process pool."""

    def __init__(self, config: SweepConfig, workers: int | None = None):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        self.config = config
        self.workers = workers or os.cpu_count() or 1
        self.pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("spawn"), initializer=_worker_init)
        self.compile_s = 0.0

    def _map(self, plan: P.Plan, keep_records: bool):
        c = self.config
        tasks = [(c.arenas[a], c.spec, c.algorithms[g], c.noise[n], s, c.limit, keep_records, c.control, c.robot,
                  c.user_algorithms)
                 for a, g, n, s in zip(plan.arena, plan.algorithm, plan.noise, plan.seed)]
        return list(self.pool.map(_episode_task, tasks))

    def metrics(self, plan: P.Plan) -> dict[str, np.ndarray]:
        return _columns([summary for summary, _ in self._map(plan, False)])

    def trajectories(self, plan: P.Plan, episodes: np.ndarray) -> dict[str, np.ndarray]:
        import jax

        parts = []
        for e, (_, rec) in zip(episodes, self._map(plan, True)):
            parts.append(_trajectory_table(self.config, np.array([e]), jax.tree.map(lambda x: x[None], rec)))
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}

    def close(self):
        self.pool.shutdown(wait=True, cancel_futures=True)


def _trajectory_table(config: SweepConfig, episodes: np.ndarray, records) -> dict[str, np.ndarray]:
    """Long-format rows (episode, tick, ...) of the recorded ticks, thinned, until each episode ends."""
    every = config.trajectories.every
    tick = np.asarray(records.tick)  # (E, T)
    keep = ~np.asarray(records.done) & (tick % every == 0)
    e_idx, t_idx = np.nonzero(keep)
    pose = np.asarray(records.pose)[e_idx, t_idx]
    est = np.asarray(records.est_xy)[e_idx, t_idx]
    return {
        "episode": episodes[e_idx].astype(np.int64),
        "tick": tick[e_idx, t_idx].astype(np.int32),
        "x": pose[:, 0], "y": pose[:, 1], "yaw": pose[:, 2],
        "est_x": est[:, 0], "est_y": est[:, 1],
        "distance": np.asarray(records.distance)[e_idx, t_idx],
        "mode": np.asarray(records.mode)[e_idx, t_idx].astype(np.int32),
        "wf_mode": np.asarray(records.wf_mode)[e_idx, t_idx].astype(np.int32),
        "side": np.asarray(records.side)[e_idx, t_idx].astype(np.int32),
        "event": np.asarray(records.event)[e_idx, t_idx].astype(np.int32),
    }


def run(config: SweepConfig, out, devices: int | None = None, force: bool = False, progress: bool = True,
        max_chunks: int | None = None, ray: str | None = None) -> SweepRun:
    """Run (or resume) ``config`` into the folder ``out``; see the module docstring.

    ``devices``: MJX local devices to shard over (default all) or MuJoCo C worker processes
    (default one per core). ``max_chunks`` stops after that many new chunks (an interruption
    on purpose, for tests and for splitting a long sweep over sessions). ``ray``: a Ray cluster
    address (or ``"auto"``) to run the chunks on instead (``bugjax.sweep.ray_backend``; then
    ``devices`` is the number of Ray workers).
    """
    from tqdm import tqdm

    out = Path(out)
    head = manifest(config)
    code = head["code_version"]
    status = storage.check(out, head, force=force)
    plan = P.flatten(config)
    ranges = P.chunk_ranges(len(plan), config.chunk_size)
    resume = status == "resume"
    done = [i for i, r in enumerate(ranges) if resume and storage.chunk_done(out, i, config.hash, len(r), code)]
    todo = [i for i in range(len(ranges)) if i not in set(done)][:max_chunks]
    traj_rows = P.trajectory_rows(config, plan)
    traj_pending = len(traj_rows) > 0 and not (resume and storage.trajectories_done(out, config.trajectory_hash))
    result = SweepRun(out, len(plan), [], done)
    if not todo and not traj_pending:
        return result
    arena_io.arenas(config)  # every arena is built (and checked) before any compute or write
    backend, result.device = _backend(config, devices, ray)
    if not resume:
        storage.create(out, head, replace=status == "replace")
    run_id = uuid.uuid4().hex[:8]
    control = json.dumps(head["control"], sort_keys=True, separators=(",", ":"))
    compiled_at_start = backend.compile_s  # a reused (cached) program does not compile again
    bar = tqdm(total=len(plan), initial=sum(len(ranges[i]) for i in done), unit="ep", desc=config.name,
               disable=not progress, dynamic_ncols=True, smoothing=0.1)
    try:
        chunks = backend.run_chunks if hasattr(backend, "run_chunks") else partial(run_chunks, backend)
        for i, metrics, wall in chunks(plan, ranges, todo):
            rows = np.arange(ranges[i].start, ranges[i].stop)
            columns = {
                "config_hash": np.full(len(rows), config.hash, dtype=object),
                "code_version": np.full(len(rows), code, dtype=object),
                "control": np.full(len(rows), control, dtype=object),
                "package_version": np.full(len(rows), __version__, dtype=object),
                "sweep": np.full(len(rows), config.name, dtype=object),
                "backend": np.full(len(rows), config.backend, dtype=object),
                "chunk": np.full(len(rows), i, np.int32),
                **P.labels(config, plan, rows),
                **metrics,
            }
            storage.write_chunk(out, i, columns, {
                "config_hash": config.hash, "code_version": code, "wall_s": f"{wall:.3f}", "run_id": run_id,
                "device": result.device,
                "compile_s": f"{backend.compile_s - compiled_at_start:.3f}", "package_version": __version__,
            })
            result.ran_chunks.append(i)
            result.ran_episodes += len(rows)
            result.wall_s += wall
            bar.update(len(rows))
        if traj_pending and len(done) + len(result.ran_chunks) == len(ranges):
            source = (backend if config.backend == "mujoco" or ray is not None
                      else _trajectory_backend(config, devices, len(traj_rows)))
            table = source.trajectories(plan.take(traj_rows), traj_rows)
            storage.write_trajectories(out, table, {"config_hash": config.hash, "code_version": code,
                                                    "trajectory_hash": config.trajectory_hash,
                                                    "every": str(config.trajectories.every)})
    finally:
        bar.close()
        if hasattr(backend, "close"):
            backend.close()
    result.compile_s = backend.compile_s - compiled_at_start
    return result


def run_chunks(backend, plan: P.Plan, ranges: list[range], todo: list[int]):
    """``(chunk, metric columns, wall_s)`` of each chunk of ``todo`` in turn on this process's
    ``backend``; ``wall_s`` leaves out the compile. A backend that schedules chunks elsewhere
    has its own ``run_chunks`` (same arguments and yields, in the order chunks finish)."""
    for i in todo:
        rows = np.arange(ranges[i].start, ranges[i].stop)
        compiled_before = backend.compile_s
        t0 = time.perf_counter()
        metrics = backend.metrics(plan.take(rows))
        yield i, metrics, time.perf_counter() - t0 - (backend.compile_s - compiled_before)


_CACHE: dict = {}  # compiled MJX programs of this process, by (config, devices, records, size)


def _mjx(config: SweepConfig, devs, trajectories: bool = False, size: int | None = None) -> MjxBackend:
    """An MjxBackend, reused within the process (tests and resumed runs skip the recompile)."""
    key = (config.trajectory_hash, config.chunk_size, tuple(d.id for d in devs), trajectories, size)
    if key not in _CACHE:
        # The trajectory program of a sweep steps the same prepared arenas as its main program.
        shared = next((b.arenas for b in _CACHE.values() if b.config.hash == config.hash), None)
        if len(_CACHE) >= 4:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[key] = MjxBackend(config, devs, trajectories=trajectories, size=size, arenas=shared)
    return _CACHE[key]


def device_line(config: SweepConfig, devices: int | None = None) -> str:
    """The device ``run`` would use, in words (``bugjax.sweep.shard.device_line``)."""
    if config.backend == "mujoco":
        return f"cpu ({os.cpu_count()} cores), {devices or os.cpu_count()} MuJoCo C processes"
    from bugjax.sweep import shard

    return shard.device_line(shard.local_devices(devices))


def _backend(config: SweepConfig, devices: int | None, ray: str | None = None):
    if ray is not None:
        from bugjax.sweep import ray_backend

        b = ray_backend.RayBackend(config, ray, devices)
        return b, b.device

    if config.backend == "mujoco":
        b = MujocoBackend(config, devices)
        return b, f"{b.workers} x MuJoCo C process ({os.cpu_count()} cores)"
    from bugjax.sweep import shard

    devs = shard.local_devices(devices)
    return _mjx(config, devs), shard.describe(devs)


def _trajectory_backend(config: SweepConfig, devices: int | None, n: int) -> MjxBackend:
    """The MJX program with per-tick records for the trajectory subset (one extra compile)."""
    from bugjax.sweep import shard

    return _mjx(config, shard.local_devices(devices), trajectories=True, size=n)
