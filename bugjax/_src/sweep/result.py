"""What one sweep call did (:class:`SweepRun`, its :data:`PHASES`) and how its rows are written.

Shared by the sweep loop (``bugjax._src.sweep.engine``) and the union of sweeps run as one
program (``bugjax._src.sweep.union``), so a chunk's columns and a trajectory table are built once.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bugjax._src import __version__
from bugjax._src.sweep import plan as P
from bugjax._src.sweep import storage
from bugjax._src.sweep.config import SweepConfig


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
    "sizing": "chunk_size auto: the probes' inputs and memory analysis (their programs and compiles are "
              "counted in program and compile)",
    "program": "the batched model and the program (or its worker pool), the sizing probes' among them",
    "compile": "the main program's compile (and the memory check), the sizing probes' among them",
    "chunks": "running the chunks (MJX: the program's launches)",
    "write": "writing the chunks' Parquet files (MJX)",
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
