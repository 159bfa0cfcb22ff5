"""`bugjax bench sweep`: a sweep config's episodes on MJX beside MuJoCo C on the CPU cores.

The workload is a sweep config (default ``fig11_odometry``: 200 arenas x 6 algorithms x 5
odometry noise levels, 3000 ticks) in its canonical episode order (``bugjax._src.sweep.plan``);
``sample`` keeps its first N episodes. Each backend is the sweep engine's own:

* ``mjx``: ``mjx_program.MjxBackend`` (one compiled ``jit(vmap(episode))`` sharded over the local
  devices, chunks padded to one size), timed chunk by chunk as ``bugjax sweep`` runs them.
  ``setup_s`` is building the arenas and the batched model, ``compile_s`` the ahead-of-time
  compile, ``run_s`` the chunks (inputs to the device, run, metrics back to the host).
* ``mujoco-c``: ``mujoco_pool.MujocoBackend``, single-threaded worker processes (one per core by
  default) each running batches of episodes in lockstep (``bugjax._src.rollout.mujoco.run_episodes``:
  one batched controller call per tick), on the first ``cpu_sample`` episodes of the sample
  (default ``mujoco_pool.MUJOCO_BATCH`` per process); ``compile_s`` is the pool's start-up (spawn,
  imports, the compile of the batched controller tick in every worker, done by one warm-up
  task per worker before the clock starts). The row records what the workers' JAX ran on.
* ``mjx-cpu`` (optional): the MJX program sharded over the host CPU devices (one per core when
  the CLI can still ask XLA for them), on the first ``MJX_CPU_PER_DEVICE`` episodes per device
  of the sample: MJX on a CPU is fastest per episode at batches of tens per core, so a
  sample as small as MuJoCo C's would understate it.

Rates: episodes/s = episodes / run_s; control ticks/s = episodes x ticks / run_s for MJX, which
steps every tick of the batch (finished episodes are frozen by masks, not skipped), and the
ticks actually run / run_s for MuJoCo C, which stops an episode at success; ``live_ticks_per_s``
counts only ticks up to success for both; physics steps/s = ticks/s x substeps. The ratio is
MJX's episodes/s over the best CPU path's. ``agreement`` compares the metrics of the episodes
both MJX and MuJoCo C ran (float32 MJX against float64 MuJoCo C: long episodes may part ways at
a near-tie of the controller, so this is reported, not asserted).
"""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import time

import jax
import numpy as np

from bugjax._src import compile_cache, robot
from bugjax._src.bench import host
from bugjax._src.errors import BugjaxError, lookup
from bugjax._src.sweep import mjx_program, mujoco_pool, shard, toml_config
from bugjax._src.sweep import plan as P
from bugjax._src.sweep.config import DEFAULT_CHUNK
from bugjax._src.sweep.mujoco_pool import MUJOCO_BATCH

WORKLOAD = "fig11_odometry"
EXACT = ("success", "ticks", "hit_count", "collision_count")  # compared exactly by ``agreement``
MJX_CPU_PER_DEVICE = 32  # episodes per host CPU device of the mjx-cpu row


def load(name: str = WORKLOAD, ticks: int | None = None, chunk_size: int | None = None, robot_name: str | None = None,
         physics: str | None = None):
    """The sweep config ``name`` (file or built-in) on the MJX backend, ``ticks`` overriding its
    time limit, ``robot_name`` its robot (``bugjax._src.robot.ROBOTS``), ``physics`` its MJX
    implementation. A ``chunk_size = "auto"``
    config is benched at the default chunk (``--chunk-size`` chooses another), as a bench times
    the batches it is given rather than sizing them."""

    config = toml_config.load(name, backend="mjx", chunk_size=chunk_size, physics=physics)
    if config.auto_chunk:
        config = config.resolved(DEFAULT_CHUNK)
    if robot_name is not None:
        lookup(robot.ROBOTS, robot_name, "robot")
        if robot_name != "wheeled" and any(p.odometry_model == "encoders" for p in config.noise):
            raise BugjaxError(f"{config.name} uses the encoders odometry model, which needs --robot wheeled")
        config = dataclasses.replace(config, robot=robot_name)
    if ticks is not None:
        if ticks < 1:
            raise BugjaxError(f"--ticks must be >= 1, got {ticks}")
        config = dataclasses.replace(config, time_limit=ticks * robot.CONTROL_DT)
    return config


def spread(config, b: int, keep=None):
    """``b`` episodes of ``config`` (a ``bugjax._src.sweep.plan.Plan``), evenly spaced over its canonical
    order (so a small batch still mixes arenas, algorithms and noise levels), over the ones whose
    arena index is in ``keep`` (all arenas when None), cycling when ``b`` is larger."""

    plan = P.flatten(config)
    rows = np.arange(len(plan)) if keep is None else np.flatnonzero(np.isin(plan.arena, list(keep)))
    n = len(rows)
    pick = (np.arange(b) * n) // b if b <= n else np.arange(b) % n
    return plan.take(rows[pick])


def arguments(config, plan, arena_index=None) -> tuple:
    """The episode program's arguments for ``plan`` (``bugjax._src.sweep.mjx_program.program_args``)."""

    return mjx_program.program_args(config, plan, arena_index)


def sample_plan(config, sample: int | None):
    """The first ``sample`` episodes of ``config`` (all when None), as a ``bugjax._src.sweep.plan.Plan``."""

    plan = P.flatten(config)
    if sample is None:
        return plan
    if not 1 <= sample <= len(plan):
        raise BugjaxError(f"--sample must be in 1..{len(plan)} (the workload's episodes), got {sample}")
    return plan.take(np.arange(sample))


def _rates(row: dict, columns: dict, computed_ticks: int, substeps: int) -> dict:
    live = int(np.sum(columns["ticks"]))
    run = row["run_s"]
    row.update(
        episodes_per_s=row["episodes"] / run,
        ticks_per_s=computed_ticks / run,
        live_ticks_per_s=live / run,
        steps_per_s=computed_ticks * substeps / run,
    )
    return row


def run_mjx(config, plan, devices, chunk_size: int | None = None, backend_name: str = "mjx") -> tuple[dict, dict]:
    """Run ``plan`` through the sweep engine's MJX program on ``devices``: (row, metric columns)."""

    chunk = min(chunk_size or config.chunk_size, len(plan))
    with jax.default_device(devices[0]):
        t0 = time.perf_counter()
        backend = mjx_program.MjxBackend(config, devices, size=chunk)
        setup_s = time.perf_counter() - t0
        parts, run_s = [], 0.0
        ranges = P.chunk_ranges(len(plan), backend.size)
        for r in ranges:
            before = backend.compile_s
            t0 = time.perf_counter()
            parts.append(backend.metrics(plan.take(np.arange(r.start, r.stop))))
            run_s += time.perf_counter() - t0 - (backend.compile_s - before)
    columns = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    row = {
        "backend": backend_name, "where": shard.describe(devices), "devices": len(devices),
        "episodes": len(plan), "batch": backend.size, "chunks": len(ranges), "ticks": config.ticks,
        "substeps": backend.arenas.model.substeps, "setup_s": setup_s, "compile_s": backend.compile_s, "run_s": run_s,
        "total_s": setup_s + backend.compile_s + run_s,
        "peak_memory": host.peak_memory(devices),
    }
    return _rates(row, columns, len(plan) * config.ticks, backend.arenas.model.substeps), columns


def run_mujoco(config, plan, processes: int, substeps: int, batch: int | None = None,
               isolate: bool = True) -> tuple[dict, dict]:
    """Run ``plan`` through the sweep engine's MuJoCo C workers: (row, metric columns).
    ``isolate=False``: workers keep this process's JAX environment (the CPU path before the fix)."""

    t0 = time.perf_counter()
    backend = mujoco_pool.MujocoBackend(config, processes, batch or mujoco_pool.MUJOCO_BATCH, isolate)
    try:
        workers = backend.warm(len(plan))
        startup_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        columns = backend.metrics(plan)
        run_s = time.perf_counter() - t0
    finally:
        backend.close()
    row = {
        "backend": "mujoco-c", "where": f"{processes} processes ({os.cpu_count()} cores)",
        "devices": processes, "episodes": len(plan), "batch": backend.batch_size(len(plan)),
        "isolated_workers": isolate,
        "chunks": -(-len(plan) // backend.batch_size(len(plan))),
        "ticks": config.ticks, "substeps": substeps, "setup_s": 0.0, "compile_s": startup_s, "run_s": run_s,
        "total_s": startup_s + run_s, "warmed_workers": len(workers),
        "worker_jax": sorted({f"{w['platform']} x{w['devices']}" for w in workers}),
        "worker_xla_flags": sorted({w["xla_flags"] for w in workers}),
        "peak_memory": None,  # per worker; RUSAGE_CHILDREN would count the parent's pages at fork
    }
    return _rates(row, columns, int(np.sum(columns["ticks"])), substeps), columns


def warm_compile(config_name: str, ticks: int | None, chunk_size: int | None, devices: int | None,
                 sample: int | None) -> dict:
    """Compile the MJX program of :func:`run_mjx` for these options once more, in this process.

    Run in a fresh process whose compilation cache another run filled, it times a warm compile as
    a sweep does it (``MjxBackend.compile``: the kept exported program, compiled from JAX's cache):
    ``{"compile_s", "cache_hits"}``, the hits counted from JAX's monitoring events, so a miss shows as 0.
    """

    hits = []
    jax.monitoring.register_event_listener(
        lambda event, **_: hits.append(event) if event == compile_cache.HITS_EVENT else None)
    config = load(config_name, ticks=ticks, chunk_size=chunk_size)
    plan = sample_plan(config, sample)
    devs = shard.local_devices(devices)
    with jax.default_device(devs[0]):
        backend = mjx_program.MjxBackend(config, devs, size=min(chunk_size or config.chunk_size, len(plan)))
        args = backend.inputs(plan.take(np.arange(min(len(plan), backend.size))))
        backend.compile(args)
    return {"compile_s": backend.compile_s, "cache_hits": len(hits)}


def warm_compile_in_subprocess(**options) -> dict:
    """:func:`warm_compile` in a fresh Python process that inherits this one's environment (the
    compilation cache folder and the XLA flags); ``-P``: the working folder is not on its path, so
    it imports the bugjax this one runs even from inside a source checkout."""
    code = ("import json, sys; from bugjax._src.bench import workload; "
            "print(json.dumps(workload.warm_compile(**json.loads(sys.argv[1]))))")
    done = subprocess.run([sys.executable, "-P", "-c", code, json.dumps(options)], capture_output=True, text=True)
    if done.returncode != 0:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise BugjaxError(f"the warm-compile process failed ({tail}); rerun with --no-compile-cache to skip it")
    return json.loads(done.stdout.strip().splitlines()[-1])


def agreement(reference: dict, other: dict, episodes, names=("mjx", "mujoco-c"), exact=EXACT,
              path_tol: float = 0.0, pairs: bool = True) -> dict:
    """How far ``other``'s metric columns match ``reference``'s on the same episodes (first rows).

    ``same_success``: episodes with the same outcome (reached the target or not);
    ``same``: episodes whose success, ticks, hit and collision counts are all equal;
    ``identical``: those of them whose path length is within ``path_tol`` too (0: bit-identical);
    ``differ``: the episode numbers that are not ``same``; ``max_path_rel``: largest relative
    path-length difference among the ``same`` ones; ``pairs``: per episode, both sides' compared
    metrics under ``names`` (so the JSON shows what was compared; ``pairs=False`` leaves them out).
    ``exact`` names the columns compared exactly.
    """
    n = len(other["success"])
    keys, exact_keys = (*exact, "path_length"), exact
    ref_path = np.asarray(reference["path_length"][:n], np.float64)
    diff = np.abs(np.asarray(other["path_length"], np.float64) - ref_path)
    same_path = diff <= path_tol
    exact = np.ones(n, bool)
    for key in exact_keys:
        exact &= np.asarray(reference[key][:n]) == np.asarray(other[key])
    rel = diff / np.maximum(ref_path, 1e-9)
    pick = lambda cols, i: {k: np.asarray(cols[k][i]).item() for k in keys}  # noqa: E731
    return {
        "episodes": n,
        "pairs": [{"episode": int(e), names[0]: pick(reference, i), names[1]: pick(other, i)}
                  for i, e in enumerate(np.asarray(episodes)[:n])] if pairs else [],
        "same_success": int(np.sum(np.asarray(reference["success"][:n]) == np.asarray(other["success"]))),
        "same": int(exact.sum()),
        "identical": int(np.sum(exact & same_path)),
        "differ": [int(e) for e in np.asarray(episodes)[:n][~exact]],
        "max_path_rel": float(rel[exact].max()) if exact.any() else None,
    }


def bench(config, sample: int | None, cpu_sample: int | None, processes: int, devices: int | None = None,
          chunk_size: int | None = None, mujoco: bool = True, mjx_cpu: bool = False, report=None,
          mujoco_batches=None, inherited: bool = False) -> dict:
    """The whole ``bugjax bench sweep`` measurement (see the module docstring) as a dict.

    ``mujoco_batches``: the MuJoCo C workers' lockstep batch sizes to time, a row each (default
    ``mujoco_pool.MUJOCO_BATCH``; 1 is the one-episode-at-a-time loop); ``inherited``: one more row,
    one episode at a time in workers that keep this process's JAX environment (how the CPU path
    ran before its workers were made single-threaded). ``report(row)`` is called as each row is
    done (the CLI prints it).
    """

    if processes < 1:
        raise BugjaxError(f"--processes must be >= 1, got {processes}")
    plan = sample_plan(config, sample)

    cpu_n = min(len(plan), cpu_sample if cpu_sample is not None else MUJOCO_BATCH * processes)
    if cpu_n < 1:
        raise BugjaxError(f"--cpu-sample must be >= 1, got {cpu_sample}")
    devs = shard.local_devices(devices)
    report = report or (lambda row: None)
    rows = []

    row, mjx_cols = run_mjx(config, plan, devs, chunk_size)
    if len(plan) < config.n_episodes:
        row["projected_full_s"] = config.n_episodes / row["episodes_per_s"]
    rows.append(row)
    report(row)
    cpu_plan = plan.take(np.arange(cpu_n))
    result: dict = {"agreement": None}
    if mujoco:
        for batch in mujoco_batches or (MUJOCO_BATCH,):
            row, c_cols = run_mujoco(config, cpu_plan, processes, rows[0]["substeps"], batch)
            rows.append(row)
            report(row)
            if result["agreement"] is None:
                result["agreement"] = agreement(mjx_cols, c_cols, np.arange(cpu_n))
        if inherited:
            row, _ = run_mujoco(config, cpu_plan, processes, rows[0]["substeps"], 1, isolate=False)
            rows.append({**row, "backend": "mujoco-c-inherited"})
            report(rows[-1])
    if mjx_cpu:
        cpus = jax.devices("cpu")
        cpu_mjx = plan.take(np.arange(min(len(plan), MJX_CPU_PER_DEVICE * len(cpus))))
        row, _ = run_mjx(config, cpu_mjx, cpus, chunk_size, backend_name="mjx-cpu")
        rows.append(row)
        report(row)
    best = max(rows[1:], key=lambda r: r["episodes_per_s"]) if len(rows) > 1 else None
    result.update(
        workload={
            "config": config.name, "description": config.description, "config_hash": config.hash,
            "episodes": config.n_episodes, "arenas": len(config.arenas), "algorithms": list(config.algorithms),
            "noise_points": len(config.noise), "seeds": len(config.seeds), "ticks": config.ticks,
            "substeps": rows[0]["substeps"],
            "sample": len(plan), "cpu_sample": cpu_n,
        },
        rows=rows,
        best_cpu=None if best is None else f"{best['backend']} (batch {best['batch']})",
        ratio=None if best is None else rows[0]["episodes_per_s"] / best["episodes_per_s"],
    )
    return result
