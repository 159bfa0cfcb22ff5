"""The sweep engine's MuJoCo C backend: a pool of single-threaded CPU worker processes.

Each task is a batch of episodes that a worker runs in lockstep
(``bugjax._src.rollout.mujoco.run_episodes``: MuJoCo C physics per episode, one vmapped controller
call per tick for the whole batch). Workers are spawned with JAX on the CPU, one XLA device and
one thread (``worker_environment``): a worker is one core's share, and many JAX processes each
with a machine-sized thread pool, or with host devices inherited from a parent, oversubscribe
the cores (``experiments/results/cpu_baseline.md`` measured it).
"""

from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor

import jax
import numpy as np

from bugjax._src.control.user import registry_of
from bugjax._src.rollout.mujoco import run_episodes
from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import plan as P
from bugjax._src.sweep.backend import LocalBackend, metric_columns, trajectory_table
from bugjax._src.sweep.config import SweepConfig
from envgen.arena import from_boxes

MUJOCO_BATCH = 32  # episodes a MuJoCo C worker runs in lockstep (one batched controller call per tick)
SINGLE_THREAD_FLAGS = ("--xla_cpu_multi_thread_eigen=false", "intra_op_parallelism_threads=1")


def _episodes_task(task):
    """Worker side of the MuJoCo C backend: a batch of episodes in lockstep
    (``bugjax._src.rollout.mujoco.run_episodes``) -> [(summary dict, records or None)]."""
    refs, spec, algorithms, points, seeds, limit, keep_records, control, robot, users, dispatched = task

    noise = jax.tree.map(lambda *x: np.stack([np.asarray(v) for v in x]), *[p.params() for p in points])
    arenas = [arena_io._arena(r, spec) for r in refs]
    ticks = [limit.ticks(a.optimal_length) for a in arenas]  # each arena's own limit when it scales
    results = run_episodes(arenas, algorithms, noise, seeds, ticks,
                           control, robot=robot,
                           registry=registry_of(users).only(dispatched),
                           records=keep_records)
    return [(r.summary, r.records) for r in results]


def worker_environment(environ=None) -> dict:
    """The environment of a CPU worker process: JAX on the CPU only, one XLA device and one
    thread (a worker is one core's share; many JAX processes each with a thread pool the size
    of the machine, or with forced host devices inherited from a parent, oversubscribe the cores)."""
    environ = dict(os.environ if environ is None else environ)
    flags = [f for f in environ.get("XLA_FLAGS", "").split()
             if not f.startswith(("--xla_force_host_platform_device_count", "--xla_cpu_multi_thread_eigen",
                                  "intra_op_parallelism_threads"))]
    return {**environ, "JAX_PLATFORMS": "cpu", "XLA_FLAGS": " ".join([*flags, *SINGLE_THREAD_FLAGS])}


def _worker_init():
    for key in ("JAX_PLATFORMS", "XLA_FLAGS"):
        os.environ[key] = worker_environment()[key]


def _inherit_init():
    os.environ.setdefault("JAX_PLATFORMS", "cpu")


def warm_worker(size: int) -> dict:
    """Compile a worker's controller tick for batches of ``size`` (one tick of a small hand-made
    arena) and say what it runs on: pid, JAX platform and device count, XLA flags."""

    box = [[0.0, 1.9, 2.0, 0.1], [0.0, -1.9, 2.0, 0.1], [1.9, 0.0, 0.1, 2.0], [-1.9, 0.0, 0.1, 2.0]]
    run_episodes([from_boxes(box, (-1.0, -1.0), (1.0, 1.0), size=4.0)] * size, ["com"] * size, ticks=1)
    return {"pid": os.getpid(), "platform": jax.devices()[0].platform, "devices": jax.device_count(),
            "xla_flags": os.environ.get("XLA_FLAGS", "")}


class MujocoBackend(LocalBackend):
    """MuJoCo C over a spawn-context pool of single-threaded CPU workers, each running batches of
    ``batch`` episodes in lockstep (``bugjax._src.rollout.mujoco.run_episodes``). Batches are padded to
    one size (repeating their last episode), so each worker compiles its controller tick once.
    ``isolate=False`` leaves the workers this process's JAX environment but the platform
    (``worker_environment`` says why not: only ``bugjax bench`` uses it, to measure the difference)."""

    def __init__(self, config: SweepConfig, workers: int | None = None, batch: int = MUJOCO_BATCH,
                 isolate: bool = True):

        self.config = config
        self.workers = workers or os.cpu_count() or 1
        self.batch = batch
        self.pool = ProcessPoolExecutor(self.workers, mp_context=mp.get_context("spawn"),
                                        initializer=_worker_init if isolate else _inherit_init)
        self.compile_s = 0.0
        self.device = f"{self.workers} x MuJoCo C process ({os.cpu_count()} cores)"

    def warm(self, n: int, tries: int = 3) -> list[dict]:
        """Warm every worker for chunks of ``n`` episodes (``warm_worker``: one task each; spawned
        workers pick one each, so a few rounds reach them all); their ``warm_worker`` infos."""

        seen: dict = {}
        for _ in range(tries):
            for info in self.pool.map(warm_worker, [self.batch_size(n)] * self.workers):
                seen[info["pid"]] = info
            if len(seen) >= self.workers:
                break
        return list(seen.values())

    def batch_size(self, n: int) -> int:
        """Episodes per task for ``n`` episodes: ``batch``, fewer when that would idle workers."""
        return max(1, min(self.batch, -(-n // self.workers)))

    def _map(self, plan: P.Plan, keep_records: bool) -> list:
        c = self.config
        n = len(plan)
        size = self.batch_size(n)
        tasks = []
        for start in range(0, n, size):
            rows = np.minimum(np.arange(start, start + size), n - 1)  # the last batch padded
            tasks.append(([c.arenas[a] for a in plan.arena[rows]], c.spec,
                          [c.algorithms[g] for g in plan.algorithm[rows]], [c.noise[k] for k in plan.noise[rows]],
                          plan.seed[rows], c.limit, keep_records, c.episode_control(plan.variant[rows]), c.robot,
                          c.user_algorithms,
                          tuple(c.algorithms)))
        done = [r for batch in self.pool.map(_episodes_task, tasks) for r in batch]
        return done[:n]

    def metrics(self, plan: P.Plan) -> dict[str, np.ndarray]:
        return metric_columns([summary for summary, _ in self._map(plan, False)], self.config.length_metric)

    def trajectories(self, plan: P.Plan, episodes: np.ndarray) -> dict[str, np.ndarray]:
        parts = []
        for e, (_, rec) in zip(episodes, self._map(plan, True)):
            parts.append(trajectory_table(self.config, np.array([e]), jax.tree.map(lambda x: x[None], rec)))
        return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}

    def close(self):
        self.pool.shutdown(wait=True, cancel_futures=True)
