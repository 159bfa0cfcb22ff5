"""The public Python API: arenas, one episode, a sweep and its report, in a few calls.

    import bugjax
    arena = bugjax.generate_arena(seed=3)                 # or bugjax.load_arena("map.yaml", ...)
    ep = bugjax.run_episode(arena, "com1", noise=bugjax.Noise(odometry_sigma=0.1), seed=0)
    res = bugjax.sweep("fig11_odometry", out="out/fig11") # resumable, same engine as the CLI
    res.episodes                                          # pandas DataFrame, one row per episode
    bugjax.report(res, out="out/fig11/report")

The CLI is a thin layer over these functions. Everything outside the ``bugjax`` namespace is
private (``bugjax._src``) and may change without notice.
"""

from __future__ import annotations

import dataclasses
import math
from functools import cached_property
from pathlib import Path

import pandas as pd

from bugjax._src import limits
from bugjax._src import robot as R
from bugjax._src.control import ControlParams
from bugjax._src.control import files as algo_files
from bugjax._src.control.spec import algo_params
from bugjax._src.control.user import registry_for
from bugjax._src.episode import rerun_log
from bugjax._src.episode import run as E
from bugjax._src.episode import table
from bugjax._src.errors import BugjaxError, lookup
from bugjax._src.report.build import build_report
from bugjax._src.sweep import engine, storage, toml_config
from bugjax._src.sweep.config import NoisePoint, SweepConfig
from envgen import io_json, rosmap
from envgen.arena import Arena
from envgen.generate import generate
from envgen.spec import ArenaSpec

Noise = NoisePoint
"""The noise of an episode, by the names used everywhere (TOML keys, CLI flags, table columns)."""


def generate_arena(seed: int = 0, spec: ArenaSpec | None = None, **options) -> Arena:
    """The study's generated arena of ``seed`` (Appendix B); ``options`` are ``ArenaSpec`` fields
    (``boxes``, ``pillars``, ``obstacle_yaw``...) and ``size`` scales the arena's side."""
    limits.bound(seed, "seed", limits.SEED_MAX, lo=0)
    spec = ArenaSpec() if spec is None else spec
    size = options.pop("size", None)
    if size is not None:
        spec = spec.with_size(float(size))
    if options:
        known = {f.name for f in dataclasses.fields(ArenaSpec)}
        bad = sorted(set(options) - known)
        if bad:
            raise BugjaxError(f"unknown arena option {bad[0]!r}; known: size, {', '.join(sorted(known))}")
        spec = dataclasses.replace(spec, **options)
    return generate(spec, seed=int(seed))


def load_arena(path, start=None, target=None, heading: float | None = None) -> Arena:
    """An arena from a file: bugjax's arena JSON, or a ROS ``map_server`` YAML map (then
    ``start`` and ``target`` are world positions, unless the YAML names them)."""
    path = Path(path)
    if not path.is_file():
        raise BugjaxError(f"arena file {path} does not exist; write one with `bugjax arena` or give a map .yaml")
    if path.suffix.lower() in (".yaml", ".yml"):
        return rosmap.load_map(path, start, target, heading)
    if start is not None or target is not None or heading is not None:
        raise BugjaxError(f"{path}: an arena JSON holds its own start, target and heading; give them for maps only")
    return io_json.load(path)


@dataclasses.dataclass
class Episode:
    """One finished episode: its metrics (``summary``), its per-tick ``trajectory`` (a DataFrame:
    true and estimated pose, ranges, mode, events), the arena and the settings that made it."""

    arena: Arena
    outcome: E.Outcome
    settings: dict

    @property
    def summary(self) -> dict:
        return self.outcome.summary

    @property
    def success(self) -> bool:
        return bool(self.summary["success"])

    @property
    def ticks(self) -> int:
        return int(self.summary["ticks"])

    @property
    def path_length(self) -> float:
        return float(self.summary["path_length"])

    @cached_property
    def trajectory(self) -> pd.DataFrame:
        return table.frame(self.outcome.records, self.outcome.events)

    def save(self, out, video=None, force: bool = False) -> Path:
        """Write ``trajectory.csv``, ``summary.json``, ``trajectory.png`` and ``transitions.log``
        (and an MP4 if ``video`` names one) into the new folder ``out``."""
        return E.write_outputs(out, self.arena, self.outcome, self.settings, video=video, force=force)

    def save_rerun(self, path, force: bool = False) -> Path:
        """Write a Rerun recording (``.rrd``) of the episode to ``path``: the arena, true and
        estimated poses and paths, rays, mode and transitions on the timelines ``tick`` and
        ``time`` (needs the extra ``bugjax[rerun]``; open it with ``rerun path``)."""
        return rerun_log.write_recording(path, self.arena, self.outcome, self.settings, force=force)


def run_episode(arena: Arena, algorithm: str, noise: NoisePoint | None = None, seed: int = 0, *,
                backend: str = "mujoco", time_limit: float = 300.0, side: str = "left", params: dict | None = None,
                robot: str = "planar", base: Path | None = None, on_tick=None) -> Episode:
    """Run one episode of ``algorithm`` (a built-in name, or ``path.py:NAME`` of a plug-in,
    relative to ``base``) in ``arena`` with ``noise`` and episode ``seed``, on MuJoCo C
    (``backend="mujoco"``, the default) or MJX. ``side``: the wall-following side, ``left`` (the
    study's) or ``right``; ``params``: values of the algorithm's declared parameters by name
    (``AlgorithmSpec.params``; the others keep their defaults) and its file settings
    (``AlgorithmSpec.files``, paths relative to ``base``: ``policy``'s ``checkpoint``)."""
    registry, (name,) = registry_for([algorithm], base)
    backend = lookup(E.BACKENDS, backend, "backend")
    s = lookup({"left": -1, "right": 1}, side, "wall-following side")
    lookup(R.ROBOTS, robot, "robot")
    if not (isinstance(time_limit, (int, float)) and math.isfinite(time_limit) and time_limit > 0):
        raise BugjaxError(f"time limit must be a positive number of seconds, got {time_limit}")
    limits.bound(time_limit, "time limit", limits.MAX_TIME_LIMIT, lo=0, what="seconds per episode")
    limits.bound(seed, "episode seed", limits.SEED_MAX, lo=0)
    noise = NoisePoint() if noise is None else noise
    if noise.odometry_model == "encoders" and robot != "wheeled":
        raise BugjaxError("odometry model encoders reads wheel joints; use the wheeled robot")
    spec = registry.spec(name)
    params = dict(params or {})
    rows = [algo_files.row(spec, k, params.pop(k), "params", base) for k in spec.files if k in params]
    algo_files.missing([spec], rows)
    values = {(name, k): v for k, v in params.items()}
    algo = algo_params([spec], values)
    for alg, arrays in algo_files.arrays([spec], rows).items():
        algo[alg] = {**algo.get(alg, {}), **arrays}
    control = ControlParams(algo=algo)
    ticks = max(1, round(time_limit / R.CONTROL_DT))
    outcome = E.simulate(arena, registry.id(name), backend, noise.params(), int(seed), ticks, cparams=control,
                         side=s, on_tick=on_tick, robot=robot, registry=registry)
    settings = dict(arena_seed=arena.seed, episode_seed=int(seed), time_limit=float(time_limit), side=side,
                    robot=robot, noise=dataclasses.asdict(noise),
                    params=spec.defaults() | {k: float(v) for (_, k), v in values.items()},
                    **({"files": {n: {"path": p, "sha256": h} for _, n, p, h in rows}} if rows else {}))
    return Episode(arena, outcome, settings)


@dataclasses.dataclass
class SweepResult:
    """A sweep folder: its config, manifest and episode table (``episodes``, one row per
    episode, read from the Parquet chunks on first use). ``run`` is what the call that made it
    did (None for a folder loaded with :func:`load_sweep`)."""

    folder: Path
    manifest: dict
    run: engine.SweepRun | None = None

    @cached_property
    def episodes(self) -> pd.DataFrame:
        return storage.read_episodes(self.folder)

    @property
    def config(self) -> dict:
        return self.manifest["config"]


def load_config(config) -> SweepConfig:
    """A sweep config: a TOML file, a built-in name (``quick``, ``fig11_odometry``...) or a
    ``SweepConfig`` (returned as it is)."""
    return config if isinstance(config, SweepConfig) else toml_config.load(config)


def sweep(config, out, *, backend: str | None = None, chunk_size=None, devices: int | None = None,
          force: bool = False, progress: bool = True, max_chunks: int | None = None,
          ray: str | None = None, physics: str | None = None) -> SweepResult:
    """Run (or resume) the sweep ``config`` into the folder ``out``: the engine ``bugjax sweep``
    runs. ``physics`` ("jax" or "warp", as ``--physics``) overrides the config's MJX implementation.
    A folder holding another config's or another code version's results is refused unless ``force``."""
    if isinstance(config, SweepConfig):
        if backend is not None or chunk_size is not None or physics is not None:
            raise BugjaxError("backend, chunk_size and physics override a config read from TOML; "
                              "set them on the SweepConfig")
        cfg = config
    else:
        cfg = toml_config.load(config, backend=backend, chunk_size=chunk_size, physics=physics)
    if max_chunks is not None:
        limits.bound(max_chunks, "max_chunks", limits.MAX_EPISODES)
    done = engine.run(cfg, out, devices=devices, force=force, progress=progress, max_chunks=max_chunks, ray=ray)
    return SweepResult(Path(out), storage.read_manifest(Path(out)), done)


def load_sweep(folder) -> SweepResult:
    """A sweep folder written earlier (by :func:`sweep` or ``bugjax sweep``)."""
    folder = Path(folder)
    if not (folder / "manifest.json").is_file():
        raise BugjaxError(f"{folder} is not a sweep folder (no manifest.json); run `bugjax sweep CONFIG --out {folder}`")
    return SweepResult(folder, storage.read_manifest(folder))


def report(results, out, *, force: bool = False, allow_mixed_versions: bool = False, n_resamples: int | None = None,
           seed: int = 0) -> Path:
    """Write the report (``report.md``, ``findings.json``, figures) of one or more sweeps
    (``SweepResult`` or folders) into ``out``; returns ``out``."""
    items = results if isinstance(results, (list, tuple)) else [results]
    folders = [r.folder if isinstance(r, SweepResult) else Path(r) for r in items]
    extra = {} if n_resamples is None else {"n_resamples": n_resamples}
    return build_report(folders, Path(out), force=force, seed=seed, allow_mixed_versions=allow_mixed_versions,
                        **extra)
