"""The sweep loop: config -> flattened episodes -> chunks -> backend -> Parquet, resumable.

``run(config, out)`` validates the output folder against the config (resume, or refuse a
different config unless ``force``), builds the arenas, then runs the chunks not yet on disk
through a backend (``bugjax._src.sweep.backend``):

* ``mjx``: the sweep's compiled MJX program, sharded over the local devices, recording the
  ``[trajectories]`` episodes with their chunks (``bugjax._src.sweep.mjx_program``). It is compiled
  (timed separately) and checked against the device's memory before the folder is written;
  ``chunk_size = "auto"`` is sized to that memory first (``bugjax._src.sweep.sizing``). Several sweeps
  run as one program in ``bugjax._src.sweep.union``, written through this module's ``chunk_columns``.
* ``mujoco``: MuJoCo C in a pool of single-threaded CPU worker processes (``workers``, default
  one per core; ``bugjax._src.sweep.mujoco_pool``); its trajectory episodes run once more, with
  records, after the last chunk.
* ``ray``: the mjx program's chunks on a Ray cluster (``bugjax._src.sweep.ray_backend``), written
  here by this same loop.

Each finished chunk is written atomically (``bugjax._src.sweep.storage``), so an interruption
loses at most the chunk in flight. A tqdm bar shows episodes done, episodes/s and the ETA. The
trajectory table is written once every chunk is on disk; trajectory episodes whose chunks ran in
an earlier call (a resumed folder, a table deleted) run again through the backend (the MJX
program: K at a time), their chunk files left as they are.
"""

from __future__ import annotations

import json
import os
import time
import uuid
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from bugjax._src import __version__
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import plan as P
from bugjax._src.sweep import resolve, shard, storage
from bugjax._src.sweep.backend import Backend, joined
from bugjax._src.sweep.config import SweepConfig
from bugjax._src.sweep.manifest import manifest
from bugjax._src.sweep.mjx_program import Programs, records_per_chunk
from bugjax._src.sweep.mujoco_pool import MujocoBackend


@dataclass
class SweepRun:
    """What one call of :func:`run` did (times in seconds, compile excluded from ``wall_s``).
    ``compile_s``: the program's compile (one program; the trajectories are recorded in it).
    ``phases``: the seconds of each :data:`PHASES` step this call took (those it did not take are
    absent), the profile of an end-to-end run."""

    out: Path
    n_episodes: int
    ran_chunks: list[int]
    skipped_chunks: list[int]
    ran_episodes: int = 0
    wall_s: float = 0.0
    compile_s: float = 0.0
    device: str = ""
    chunk_size: int = 0
    sizing: object = None  # bugjax._src.sweep.sizing.Sizing when chunk_size auto was sized in this call
    phases: dict = field(default_factory=dict)

    @property
    def n_chunks(self) -> int:
        return -(-self.n_episodes // self.chunk_size)

    @property
    def episodes_per_s(self) -> float:
        return self.ran_episodes / self.wall_s if self.wall_s > 0 else float("nan")


PHASES = {
    "setup": "the folder's check, the plan, what is done",
    "arenas": "building and checking the arenas",
    "sizing": "chunk_size auto: the probe compiles",
    "program": "the batched model and the program (or its worker pool)",
    "compile": "the main program's compile (and the memory check)",
    "chunks": "running and writing the chunks",
    "trajectories": "the trajectory table: running the episodes not recorded with their chunks, writing it",
}


class Clock:
    """Adds the seconds since the last :meth:`lap` to ``phases[name]``."""

    def __init__(self, phases: dict):
        self.phases, self.t = phases, time.perf_counter()

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.phases[name] = self.phases.get(name, 0.0) + now - self.t
        self.t = now


def run(config: SweepConfig, out, devices: int | None = None, force: bool = False, progress: bool = True,
        max_chunks: int | None = None, ray: str | None = None, programs: Programs | None = None) -> SweepRun:
    """Run (or resume) ``config`` into the folder ``out``; see the module docstring.

    ``devices``: MJX local devices to shard over (default all) or MuJoCo C worker processes
    (default one per core). ``max_chunks`` stops after that many new chunks (an interruption
    on purpose, for tests and for splitting a long sweep over sessions). ``ray``: a Ray cluster
    address (or ``"auto"``) to run the chunks on instead (``bugjax._src.sweep.ray_backend``; then
    ``devices`` is the number of Ray workers). ``programs``: a ``Programs`` cache to take the MJX
    program from and keep it in (default: one for this call).
    """

    out = Path(out)
    head = manifest(config)
    code = head["code_version"]
    status = storage.check(out, head, force=force)
    resume = status == "resume"
    programs = Programs() if programs is None else programs
    chosen, sizing_s = None, 0.0
    phases = {}
    clock = Clock(phases)
    if config.auto_chunk and resume:  # the layout on disk decides
        config = config.resolved(storage.read_manifest(out)["chunk_size"])
    elif config.auto_chunk:
        arena_io.arenas(config, progress=progress)  # every arena built (and checked) before any compute
        clock.lap("arenas")
        config, chosen, sizing_s = resolve.resolve(config, devices, ray, programs)
        clock.lap("sizing")
        head = {**manifest(config), **({"chunk_sizing": chosen.record()} if chosen else {})}
    plan = P.flatten(config)
    ranges = P.chunk_ranges(len(plan), config.chunk_size)
    done = [i for i, r in enumerate(ranges) if resume and storage.chunk_done(out, i, config.hash, len(r), code)]
    todo = [i for i in range(len(ranges)) if i not in set(done)][:max_chunks]
    traj_rows = P.trajectory_rows(config, plan)
    traj_pending = len(traj_rows) > 0 and not (resume and storage.trajectories_done(out, config.trajectory_hash))
    result = SweepRun(out, len(plan), [], done, chunk_size=config.chunk_size, sizing=chosen, phases=phases)
    if not todo and not traj_pending:
        return result
    clock.lap("setup")
    arena_io.arenas(config, progress=progress)  # every arena built (and checked) before any compute or write
    clock.lap("arenas")
    traced = traj_rows if traj_pending else traj_rows[:0]  # recorded with their chunks where the backend can
    backend = _backend(config, devices, ray, programs, records_per_chunk(config, traced))
    clock.lap("program")
    result.device = backend.device
    compiled_at_start = backend.compile_s - sizing_s  # a reused (cached) program does not compile again
    try:
        if todo:
            backend.prepare(plan)
            clock.lap("compile")
    except BaseException:
        backend.close()
        raise
    if not resume:
        storage.create(out, head, replace=status == "replace")
    run_id = uuid.uuid4().hex[:8]
    bar = tqdm(total=len(plan), initial=sum(len(ranges[i]) for i in done), unit="ep", desc=config.name,
               disable=not progress, dynamic_ncols=True, smoothing=0.1)
    tables, recorded = [], []
    try:
        for i, metrics, wall, table in backend.run_chunks(plan, ranges, todo, traced):
            rows = np.arange(ranges[i].start, ranges[i].stop)
            if table is not None:
                tables.append(table)
                recorded.append(traced[np.isin(traced, rows)])
            storage.write_chunk(out, i, chunk_columns(config, head, plan, i, rows, metrics), {
                "config_hash": config.hash, "code_version": code, "wall_s": f"{wall:.3f}", "run_id": run_id,
                "device": result.device,
                "compile_s": f"{backend.compile_s - compiled_at_start:.3f}", "package_version": __version__,
            })
            result.ran_chunks.append(i)
            result.ran_episodes += len(rows)
            result.wall_s += wall
            bar.update(len(rows))
        if todo:
            clock.lap("chunks")
        if traj_pending and len(done) + len(result.ran_chunks) == len(ranges):
            left = np.setdiff1d(traced, np.concatenate([traced[:0], *recorded]))
            if len(left):  # their chunks ran in an earlier call (or the backend records apart)
                tables.append(backend.trajectories(plan.take(left), left))
            write_trajectories(out, config, code, joined(tables))
            clock.lap("trajectories")
    finally:
        bar.close()
        backend.close()
    result.compile_s += backend.compile_s - compiled_at_start
    return result


def chunk_columns(config: SweepConfig, head: dict, plan: P.Plan, index: int, rows: np.ndarray,
                  metrics: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The result rows of chunk ``index`` (episodes ``rows`` of ``plan``) as ``storage.SCHEMA`` columns."""
    n = len(rows)
    control = json.dumps(head["control"], sort_keys=True, separators=(",", ":"))
    return {
        "config_hash": np.full(n, config.hash, dtype=object),
        "code_version": np.full(n, head["code_version"], dtype=object),
        "control": np.full(n, control, dtype=object),
        "package_version": np.full(n, __version__, dtype=object),
        "sweep": np.full(n, config.name, dtype=object),
        "backend": np.full(n, config.backend, dtype=object),
        "chunk": np.full(n, index, np.int32),
        **P.labels(config, plan, rows),
        **metrics,
    }


def write_trajectories(out: Path, config: SweepConfig, code: str, table: dict) -> None:
    storage.write_trajectories(out, table, {"config_hash": config.hash, "code_version": code,
                                            "trajectory_hash": config.trajectory_hash,
                                            "every": str(config.trajectories.every)})


def device_line(config: SweepConfig, devices: int | None = None) -> str:
    """The device ``run`` would use, in words (``bugjax._src.sweep.shard.device_line``)."""
    if config.backend == "mujoco":
        return f"cpu ({os.cpu_count()} cores), {devices or os.cpu_count()} MuJoCo C processes"

    return shard.device_line(shard.local_devices(devices))


def ray_module():
    """``bugjax._src.sweep.ray_backend``: Ray is an optional extra, imported here only."""
    try:
        from bugjax._src.sweep import ray_backend
    except ImportError:
        raise BugjaxError("--ray needs Ray: pip install 'bugjax[ray]'") from None
    return ray_backend


def _backend(config: SweepConfig, devices: int | None, ray: str | None, programs: Programs,
             record: int = 0) -> Backend:
    """The backend ``run`` uses; an MJX program records ``record`` episodes of a chunk."""
    if ray is not None:
        return ray_module().RayBackend(config, ray, devices, record)
    if config.backend == "mujoco":
        return MujocoBackend(config, devices)

    return programs.get(config, shard.local_devices(devices), record)
