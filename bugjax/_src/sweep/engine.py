"""The sweep loop: config -> flattened episodes -> chunks -> backend -> Parquet, resumable.

``run(config, out)`` validates the output folder against the config (resume, or refuse a
different config unless ``force``), builds the arenas, then runs the chunks not yet on disk
through a backend (``bugjax._src.sweep.backend``):

* ``mjx``: the sweep's compiled MJX program, sharded over the local devices, recording the
  ``[trajectories]`` episodes with their chunks (``bugjax._src.sweep.mjx_program``), run as a
  union of one sweep (``bugjax._src.sweep.union``): a launch of the program holds as many chunks'
  episodes as the device's memory allows (``batch``: on an accelerator sized from the compiled
  program, which is the one that runs; on a CPU one chunk), and each chunk is written when its
  last episode is back. The chunk stays the unit written and resumed; the launch is the device
  batch. It is compiled (timed separately) and checked against the device's memory before the
  folder is written; ``chunk_size = "auto"`` makes the chunk the launch.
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

import os
import uuid
from pathlib import Path

import numpy as np
from tqdm import tqdm

from bugjax._src import __version__
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import plan as P
from bugjax._src.sweep import resolve, shard, storage, union
from bugjax._src.sweep.backend import Backend, joined
from bugjax._src.sweep.config import SweepConfig
from bugjax._src.sweep.manifest import manifest
from bugjax._src.sweep.mjx_program import Programs, records_per_chunk
from bugjax._src.sweep.mujoco_pool import MujocoBackend
from bugjax._src.sweep.result import (  # noqa: F401
    PHASES,
    Clock,
    SweepRun,
    chunk_columns,
    write_trajectories,
)


def run(config: SweepConfig, out, devices: int | None = None, force: bool = False, progress: bool = True,
        max_chunks: int | None = None, ray: str | None = None, programs: Programs | None = None,
        batch=None, on_launch=None) -> SweepRun:
    """Run (or resume) ``config`` into the folder ``out``; see the module docstring.

    ``devices``: MJX local devices to shard over (default all) or MuJoCo C worker processes
    (default one per core). ``max_chunks`` stops after that many new chunks (an interruption
    on purpose, for tests and for splitting a long sweep over sessions). ``ray``: a Ray cluster
    address (or ``"auto"``) to run the chunks on instead (``bugjax._src.sweep.ray_backend``; then
    ``devices`` is the number of Ray workers). ``programs``: a ``Programs`` cache to take the MJX
    program from and keep it in (default: one for this call). ``batch``: the MJX program's
    episodes per launch (``union.default_batch`` when None). ``on_launch``: called once, with no
    arguments, when the first launch (MJX) or chunk is under way, for work to overlap it.
    """
    if ray is None and config.backend == "mjx":  # launches of several chunks: a union of one sweep
        done = union.run([config], [out], devices=devices, force=force, progress=progress, batch=batch,
                         programs=programs, max_chunks=max_chunks, option="--chunk-size" if batch is None else "--batch",
                         on_launch=on_launch)
        done.runs[0].phases = done.phases
        return done.runs[0]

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
    if on_launch is not None and todo:
        on_launch()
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
    return MujocoBackend(config, devices)
