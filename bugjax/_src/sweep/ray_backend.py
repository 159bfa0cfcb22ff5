"""A sweep's chunks on a Ray cluster: one worker per GPU (one per CPU without GPUs), each
compiling the sweep's program once and running chunk after chunk.

``bugjax sweep CONFIG --ray ADDRESS|auto`` puts :class:`RayBackend` where the local backend
would be; the engine still does everything else (manifest, resume and version checks, the
row columns, the atomic chunk writes), so a Ray run writes the same table as a local one.
A worker is a Ray actor holding a :class:`bugjax._src.sweep.mjx_program.MjxBackend` on the device(s)
Ray gave it, recording the ``[trajectories]`` episodes of its chunks in the same program. The
driver keeps one chunk in flight per worker and hands out the next as each finishes, writing
chunks in the order they finish; so a worker that dies loses only its
chunk in flight. Ray restarts it (``max_restarts``) and runs that chunk again
(``max_task_retries``); a worker that dies more often than :data:`RETRIES` times stops the
sweep, keeping the chunks written (run again to resume).

Every node needs the same bugjax installed (and the arena files, if any, are read by the
driver and shipped, so only the driver needs them). Workers report their package and code
versions and the driver refuses a mismatch, so one table never mixes two versions.
"""

from __future__ import annotations

import os
import socket

import numpy as np
import ray
from ray.exceptions import RayActorError

from bugjax._src import compile_cache
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import mjx_program, shard
from bugjax._src.sweep import plan as P
from bugjax._src.sweep.backend import Backend
from bugjax._src.sweep.config import SweepConfig
from bugjax._src.sweep.manifest import versions

RETRIES = 3  # restarts of a dead worker, and runs again of the chunk it held


class ChunkWorker:
    """One Ray worker: the sweep's MJX program on this process's devices, compiled on first use.

    ``arenas`` are the sweep's ``envgen.arena.Arena`` objects, built once by the driver; ``record``
    the episodes of a chunk the program records (``mjx_program.records_per_chunk``).
    ``cache``: whether the driver runs with the persistent compilation cache; the worker then
    turns it on in its own node's cache folder (``bugjax._src.compile_cache.folder``), unless the
    cluster's environment already names one, so a restarted worker or a second sweep of the same
    shape loads its program instead of compiling it.
    """

    def __init__(self, config: SweepConfig, arenas: list, cache: bool = True, record: int = 0):
        if not cache:
            compile_cache.disable()
        elif not os.environ.get(compile_cache.JAX_ENV):
            compile_cache.enable()

        self.config = config
        self.plan = P.flatten(config)
        self.ranges = P.chunk_ranges(len(self.plan), config.chunk_size)
        devices = shard.local_devices()
        self.backend = mjx_program.MjxBackend(config, devices, record, arenas=mjx_program.prepare(config, arenas))
        self.device = f"{socket.gethostname()}: {shard.describe(devices)}"

    def info(self) -> dict:
        return {"pid": os.getpid(), "device": self.device, "versions": versions(self.config),
                "compile_cache": os.environ.get(compile_cache.JAX_ENV)}

    def chunk(self, index: int, traced=()):
        """``(index, metric columns, wall_s, compile_s, trajectory table or None)`` of chunk ``index``,
        the table of its episodes among ``traced``."""
        before = self.backend.compile_s
        _, metrics, wall, table = next(self.backend.run_chunks(self.plan, self.ranges, [index], traced))
        return index, metrics, wall, self.backend.compile_s - before, table

    def trajectories(self, episodes):
        """The trajectory table of ``episodes`` whose chunks ran before (the same program)."""
        return self.backend.trajectories(self.plan.take(episodes), episodes)


def _check_reachable(address: str) -> None:
    """Fail fast on a ``host:port`` where nothing listens (Ray itself retries for minutes)."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not port.isdigit():
        return
    try:
        socket.create_connection((host, int(port)), timeout=5).close()
    except OSError as exc:
        raise BugjaxError(f"--ray {address}: nothing answers there ({exc.strerror or exc}); start the head with "
                          "`ray start --head` and pass the address it prints, or --ray auto on that node") from None


def connect(address: str) -> bool:
    """Join the Ray cluster at ``address`` (``auto``: the one started on this node by ``ray start``;
    ``local``: a new one for this run). Keeps an existing connection; True when it made one."""
    if ray.is_initialized():
        return False
    _check_reachable(address)
    try:
        ray.init(address=address, log_to_driver=False, logging_level="WARNING")
    except (ConnectionError, ValueError, RuntimeError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise BugjaxError(f"--ray {address}: cannot join a Ray cluster ({first}); start one with "
                          "`ray start --head` and pass --ray auto, or pass its address") from None
    return True


class RayBackend(Backend):
    """The engine's backend for ``--ray``: chunks fanned out over Ray workers (see the module doc).

    ``workers``: how many (default one per GPU of the cluster, else one per CPU), never more
    than the sweep has chunks; ``record``: the episodes of a chunk their program records.
    """

    def __init__(self, config: SweepConfig, address: str, workers: int | None = None, record: int = 0):
        if config.backend != "mjx":
            raise BugjaxError(f"--ray runs the mjx backend, this sweep asks for {config.backend}; "
                              "pass --backend mjx or drop --ray")
        if workers is not None and workers < 1:
            raise BugjaxError(f"--devices must be >= 1 Ray workers, got {workers}")

        self.config = config
        self.compile_s = 0.0
        self.traced = ()
        self.owns_connection = connect(address)
        resources = ray.cluster_resources()
        gpus, cpus = int(resources.get("GPU", 0)), int(resources.get("CPU", 1))
        n = min(workers or gpus or cpus, config.n_chunks)
        actor = ray.remote(num_gpus=1 if gpus else 0, num_cpus=1, max_restarts=RETRIES,
                           max_task_retries=RETRIES)(ChunkWorker)
        try:
            self._arenas = ray.put(arena_io.arenas(config))  # kept alive for restarted workers

            cache = bool(os.environ.get(compile_cache.JAX_ENV))  # the driver's choice (--no-compile-cache)
            self.workers = [actor.remote(config, self._arenas, cache, record) for _ in range(n)]
            infos = ray.get([w.info.remote() for w in self.workers])
            mine = versions(config)
            for info in infos:
                if info["versions"] != mine:
                    raise BugjaxError(f"Ray worker on {info['device']} runs {info['versions']}, this driver "
                                      f"{mine}; install the same bugjax on every node")
        except BaseException:
            self.close()
            raise
        kinds = sorted({i["device"].split(": ", 1)[1] for i in infos})
        self.device = f"Ray, {n} workers of {' / '.join(kinds)} ({len(ray.nodes())} nodes)"

    def _submit(self, worker, index: int):
        r = self.ranges[index]
        return worker.chunk.remote(index, self.traced[(self.traced >= r.start) & (self.traced < r.stop)])

    def run_chunks(self, plan: P.Plan, ranges: list[range], todo: list[int], traced=()):
        """The engine's ``run_chunks`` on the workers: ``(chunk, metric columns, wall_s, table)`` in
        the order chunks finish; ``wall_s`` is the worker's time on the chunk, compile excluded."""
        if len(ranges) != self.config.n_chunks:
            raise ValueError(f"{len(ranges)} chunk ranges for a sweep of {self.config.n_chunks} chunks")
        queue, flight = list(todo), {}
        self.ranges, self.traced = ranges, np.asarray(traced, np.int64)

        def hand_out(worker):
            if queue:
                i = queue.pop(0)
                flight[self._submit(worker, i)] = (i, worker)

        for w in self.workers:
            hand_out(w)
        while flight:
            (ref,), _ = ray.wait(list(flight), num_returns=1)
            i, worker = flight.pop(ref)
            try:
                _, metrics, wall, compile_s, table = ray.get(ref)
            except RayActorError as exc:
                raise BugjaxError(f"chunk {i}: its Ray worker died more than {RETRIES} times "
                                  f"({type(exc).__name__}); the chunks written are kept, run again to resume") from None
            self.compile_s += compile_s
            hand_out(worker)
            yield i, metrics, wall, table

    def trajectories(self, plan: P.Plan, episodes):
        return ray.get(self.workers[0].trajectories.remote(episodes))

    def close(self):
        """Stop the workers (and leave the cluster when this backend joined it)."""
        for w in self.workers if hasattr(self, "workers") else []:
            ray.kill(w, no_restart=True)
        if self.owns_connection:
            ray.shutdown()
