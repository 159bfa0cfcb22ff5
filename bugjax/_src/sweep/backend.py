"""What the sweep loop runs chunks on: the :class:`Backend` interface and the tables it yields.

A backend turns a plan's chunks into metric columns (``storage.METRIC_COLUMNS``) and its
``[trajectories]`` episodes into a long-format trajectory table; ``bugjax._src.sweep.engine`` writes
both the same way whichever backend ran them. The backends, MJX (``bugjax._src.sweep.mjx_program``),
MuJoCo C (``bugjax._src.sweep.mujoco_pool``) and Ray (``bugjax._src.sweep.ray_backend``), share this
interface and these table builders, so their tables agree column for column.
"""

from __future__ import annotations

import abc
import time

import numpy as np

from bugjax._src.errors import lookup
from bugjax._src.metrics import LENGTH_METRICS
from bugjax._src.sweep import plan as P
from bugjax._src.sweep import storage
from bugjax._src.sweep.config import SweepConfig


def metric_columns(summaries: list[dict], length_metric: str = "bugjax") -> dict[str, np.ndarray]:
    """The result columns (``storage.METRIC_COLUMNS``) of per-episode summaries, one array each;
    ``normalised_length`` is the ``length_metric`` one (``metrics.LENGTH_METRICS``)."""
    names = [name for name, _ in storage.METRIC_COLUMNS]
    chosen = lookup(LENGTH_METRICS, length_metric, "length metric")
    return {n: np.array([s[chosen if n == "normalised_length" else n] for s in summaries]) for n in names}


class Backend(abc.ABC):
    """What the engine runs a sweep on. Every backend has ``device`` (in words) and
    ``compile_s`` (seconds compiled so far), and:

    ``run_chunks(plan, ranges, todo, traced)`` yields ``(chunk, metric columns, wall_s, table)``
    for each chunk of ``todo``, in the order they finish, ``wall_s`` without the compile, ``table``
    the trajectory table of the chunk's episodes among ``traced`` (episode numbers) when the backend
    records them with the chunk, else None; ``trajectories(plan, episodes)`` the table of episodes
    recorded apart (their chunks ran before, or the backend records none with a chunk);
    ``prepare(plan)`` compiles and checks what it can before the folder is written; ``close()``
    frees workers.
    """

    device = ""
    compile_s = 0.0

    @abc.abstractmethod
    def run_chunks(self, plan: P.Plan, ranges: list[range], todo: list[int], traced=()):
        """Yield ``(chunk, metric columns, wall_s, table or None)`` for each chunk of ``todo`` as it finishes."""

    @abc.abstractmethod
    def trajectories(self, plan: P.Plan, episodes: np.ndarray) -> dict[str, np.ndarray]:
        """The long-format trajectory table of ``episodes`` (``plan``: theirs, in order)."""

    def prepare(self, plan: P.Plan) -> None:
        """Get ready to run ``plan``'s chunks (compile, check memory) before anything is written."""

    def close(self) -> None:
        pass


class LocalBackend(Backend):
    """A backend of this process: it computes one chunk at a time with ``chunk``."""

    @abc.abstractmethod
    def metrics(self, plan: P.Plan) -> dict[str, np.ndarray]:
        """Metric columns of ``plan``'s episodes."""

    def chunk(self, plan: P.Plan, rows: np.ndarray, traced: np.ndarray):
        """``(metric columns, trajectory table or None)`` of episodes ``rows`` (consecutive) and
        of ``traced`` among them; here None: the trajectories run apart (``trajectories``)."""
        return self.metrics(plan.take(rows)), None

    def run_chunks(self, plan: P.Plan, ranges: list[range], todo: list[int], traced=()):
        for i in todo:
            rows = np.arange(ranges[i].start, ranges[i].stop)
            compiled_before = self.compile_s
            t0 = time.perf_counter()
            metrics, table = self.chunk(plan, rows, rows[np.isin(rows, traced)])
            yield i, metrics, time.perf_counter() - t0 - (self.compile_s - compiled_before), table


def joined(parts: list[dict]) -> dict[str, np.ndarray]:
    """Trajectory tables of different episodes as one, in episode order (each episode's ticks in order)."""
    table = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    order = np.argsort(table["episode"], kind="stable")
    return {k: v[order] for k, v in table.items()}


def trajectory_table(config: SweepConfig, episodes: np.ndarray, records) -> dict[str, np.ndarray]:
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
