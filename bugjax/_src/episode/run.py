"""Run one episode on either backend and write its debugging outputs into a fresh folder.

    outcome = simulate(arena, "alg2", backend="mjx", noise=make_noise(odometry_sigma=0.05))
    write_outputs("out/alg2", arena, outcome, config)   # trajectory.csv, summary.json, ...

Outputs are written into a temporary sibling folder and renamed into place at the end, so an
interrupted or failed run never leaves a half-written folder, and an existing folder is only
replaced with ``force``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import shutil
from pathlib import Path

import jax
import numpy as np

from bugjax._src import __version__, metrics
from bugjax._src import noise as N
from bugjax._src.control import BUILTIN, ControlParams, Registry
from bugjax._src.episode import plot, table, transitions
from bugjax._src.errors import BugjaxError
from bugjax._src.rollout import mjx as R
from bugjax._src.rollout.mujoco import run_episode

BACKENDS = {"mujoco": "mujoco", "mjx": "mjx"}


@dataclasses.dataclass
class Outcome:
    """One finished episode: ``summary`` (``bugjax._src.metrics.summarise`` row), ``records``
    (numpy ``TickRecord``, one row per tick run), the algorithm name and backend, and the
    names of the run's event codes."""

    summary: dict
    records: object
    algorithm: str
    backend: str
    events: tuple = BUILTIN.events


def simulate(arena, algorithm, backend: str = "mujoco", noise: N.NoiseParams | None = None,
             episode_seed: int = 0, ticks: int = 3000, cparams: ControlParams | None = None,
             side: int | None = None, on_tick=None, robot: str = "planar",
             registry: Registry = BUILTIN) -> Outcome:
    """Run one episode of ``algorithm`` (name or id of ``registry``) for at most ``ticks`` ticks
    with the ``bugjax._src.robot.ROBOTS`` model ``robot``."""

    alg = registry.id(algorithm) if isinstance(algorithm, str) else int(algorithm)
    registry = registry.only([alg])  # compiles this algorithm only
    noise = N.make_noise() if noise is None else noise
    if backend == "mujoco":
        result = run_episode(arena, alg, noise, episode_seed, ticks, cparams, side, on_tick=on_tick, robot=robot,
                             registry=registry)
        return Outcome(result.summary, result.records, registry.names[alg], backend, registry.events)
    if backend != "mjx":
        raise BugjaxError(f"unknown backend {backend!r}; known: mjx, mujoco")

    arenas = R.prepare([arena], wall_slots=max(8, len(arena.walls) + len(arena.obstacles)), robot=robot)
    run = R.make_rollout(arenas, ticks, trajectories=True, registry=registry)
    res = run([0], [alg], noise, [episode_seed], side=None if side is None else [side], cparams=cparams)
    n = int(res.metrics.ticks[0])
    records = jax.tree.map(lambda x: np.asarray(x[0, :n]), res.records)
    summary = metrics.summarise(res.metrics, arenas.optimal[:1])[0]
    return Outcome(summary, records, registry.names[alg], backend, registry.events)


def _jsonable(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, (np.generic,)):
        return _jsonable(value.item())
    return value


def summary_document(arena, outcome: Outcome, config: dict) -> dict:
    """summary.json: the metrics at the top level, then what produced them."""
    doc = dict(outcome.summary)
    doc.update(
        algorithm=outcome.algorithm,
        backend=outcome.backend,
        arena=dict(seed=arena.seed, source=getattr(arena, "source", None),
                   start=list(map(float, arena.start)), target=list(map(float, arena.target)),
                   heading=float(arena.heading), walls=int(len(arena.walls))),
        bugjax_version=__version__,
    )
    doc.update(config)
    return _jsonable(doc)


def check_target(out: Path, force: bool) -> None:
    """BugjaxError if ``out`` exists (a non-empty folder or a file) and ``force`` is off."""
    if out.exists() and not force and (out.is_file() or any(out.iterdir())):
        raise BugjaxError(f"output folder {out} already exists and is not empty; "
                          "choose another --out or pass --force to replace it")


def write_outputs(out, arena, outcome: Outcome, config: dict, video=None, force: bool = False) -> Path:
    """Write every output for ``outcome`` into folder ``out`` (atomically); returns ``out``."""
    out = Path(out)
    check_target(out, force)
    video = None if video is None else Path(video)
    if video is not None and video.exists() and not force:
        raise BugjaxError(f"video file {video} already exists; choose another path or pass --force")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / f".{out.name}.tmp-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    try:
        records = outcome.records
        table.write_csv(records, tmp / "trajectory.csv", outcome.events)
        doc = summary_document(arena, outcome, config)
        (tmp / "summary.json").write_text(json.dumps(doc, indent=2) + "\n")
        plot.save_png(tmp / "trajectory.png", arena, records,
                      plot.episode_title(outcome.algorithm, outcome.summary))
        log = transitions.format_log(transitions.transitions(records, outcome.events), outcome.summary)
        (tmp / "transitions.log").write_text(log)
        tmp_video = None
        if video is not None:
            from bugjax._src.episode.video import write_video

            tmp_video = tmp / ".video.mp4"
            write_video(arena, records, tmp_video)
        if out.exists():
            old = out.parent / f".{out.name}.old-{os.getpid()}"
            out.rename(old)
            tmp.rename(out)
            shutil.rmtree(old) if old.is_dir() else old.unlink()
        else:
            tmp.rename(out)
        if tmp_video is not None:
            video.parent.mkdir(parents=True, exist_ok=True)
            os.replace(out / ".video.mp4", video)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out
