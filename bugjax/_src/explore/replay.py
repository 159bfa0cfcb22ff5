"""Replay one row of a sweep's table on MuJoCo C with exactly the settings it recorded.

A row names its arena (seed or file, with the config's spec overrides and size), algorithm and
declared parameters (``params``), noise point (every noise column), episode seed, robot and every
``ControlParams`` value (``control``, the wall side included); the manifest gives the time limit
rule, and the files of an algorithm's file settings (the policy's checkpoint, by path and hash).
From these :func:`settings` builds the episode the sweep ran (the arena through the sweep's
own ``sweep.arenas``, the tick limit through ``TimeLimit.ticks``) and :func:`replay` runs it with
the episode runner of ``bugjax episode`` (``episode.run.simulate``, MuJoCo C) and checks the
result against the row: success, ticks and path length. A sweep run on MJX may differ from its
MuJoCo C replay now and then (float32 contacts), and one of another code version may differ in
anything: :attr:`Replay.warning` says which it is.

Replays are written only under ``DIR/replays/`` of the row's sweep (``trajectory.csv``,
``summary.json``, the PNG and transition log of ``bugjax episode``, the MP4 on request).
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from bugjax._src.control import BUILTIN, ControlParams
from bugjax._src.control import files as algo_files
from bugjax._src.control.spec import algo_params
from bugjax._src.episode import run as E
from bugjax._src.episode import table
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import version
from bugjax._src.sweep.config import ArenaRef, NoisePoint, TimeLimit

REPLAYS = "replays"
LENGTH_TOL = 1e-3  # m: path lengths closer than this (plus 1e-6 relative) agree


@dataclasses.dataclass(frozen=True)
class Settings:
    """Everything one episode of a sweep ran with, rebuilt from its row and manifest."""

    arena_ref: ArenaRef
    spec: tuple
    algorithm: str
    noise: NoisePoint
    seed: int
    ticks: int
    control: ControlParams
    robot: str
    files: tuple = ()  # (algorithm, setting, path, sha256) of the algorithm's file settings

    def record(self) -> dict:
        """What ``summary.json`` records about the episode's settings: its scalar parameters, and
        the file settings (a policy's checkpoint) by path and hash rather than by their arrays."""
        own = self.control.algo.get(self.algorithm, {})
        return {"arena_seed": self.arena_ref.seed, "arena_file": self.arena_ref.file, "episode_seed": self.seed,
                "ticks": self.ticks, "robot": self.robot, "noise": dataclasses.asdict(self.noise),
                "params": {k: float(v) for k, v in own.items() if np.ndim(v) == 0},
                "files": {f"{alg}.{key}": {"path": path, "sha256": sha} for alg, key, path, sha in self.files}}


@dataclasses.dataclass
class Replay:
    """A replayed episode: its arena, outcome (records and summary), the row it replays, the
    checks ``(metric, table value, replay value, agree)`` and a warning when any disagrees."""

    arena: object
    outcome: E.Outcome
    row: dict
    checks: list
    warning: str
    folder: Path
    record: dict

    @property
    def trajectory(self) -> pd.DataFrame:
        return table.frame(self.outcome.records, self.outcome.events)


def _number(value):
    return float(value) if isinstance(value, str) and value in ("inf", "-inf", "nan") else value


def _limit(manifest: dict) -> TimeLimit:
    rule = manifest["config"].get("time_limit", 300.0)
    if isinstance(rule, dict):
        return TimeLimit(float(rule["per_metre"]), float(rule["min"]), float(rule["max"]))
    return TimeLimit(hi=float(rule))


def _found(path: str, near) -> str:
    """``path``, or a file of its name in one of the folders ``near`` when ``path`` is gone (a sweep
    folder moved from the machine that ran it, its checkpoint beside it; the hash still decides)."""
    if Path(path).is_file():
        return path
    return next((str(Path(d) / Path(path).name) for d in near if (Path(d) / Path(path).name).is_file()), path)


def settings(manifest: dict, row: dict, near=()) -> Settings:
    """The settings of ``row``'s episode in the sweep of ``manifest`` (module docstring); ``near``:
    folders to look in for an algorithm file that is no longer at its recorded path."""
    config = manifest["config"]
    if config.get("user_algorithms"):
        raise BugjaxError(f"sweep {manifest['name']} runs plug-in algorithms, whose files the manifest does not "
                          "name; replay its episodes with `bugjax episode --algorithm FILE.py:NAME`")
    if row["algorithm"] not in BUILTIN.ids:
        raise BugjaxError(f"algorithm {row['algorithm']!r} of episode {row['episode']} is not a built-in of this "
                          "bugjax; replay it with the bugjax version that ran the sweep")
    arenas = config.get("arenas", [])
    index = int(row["arena_index"])
    if not 0 <= index < len(arenas):
        raise BugjaxError(f"episode {row['episode']}: arena index {index} is not in the manifest's {len(arenas)} "
                          "arenas; the table and manifest disagree")
    entry = arenas[index]
    if entry.get("file"):
        ref = ArenaRef(file=str(entry["file"]), file_sha256=str(entry.get("file_sha256", "")))
    else:
        ref = ArenaRef(seed=int(row["arena_seed"]), size=float(entry.get("size") or 0.0))
    noise = NoisePoint(**{f.name: row[f.name] for f in dataclasses.fields(NoisePoint)})
    noise = dataclasses.replace(noise, encoder_ticks=int(noise.encoder_ticks))
    known = {f.name for f in dataclasses.fields(ControlParams)} - {"algo"}
    values = {k: _number(v) for k, v in json.loads(row["control"] or "{}").items() if k in known}
    spec = BUILTIN.spec(row["algorithm"])
    params = {(row["algorithm"], k): float(v) for k, v in json.loads(row["params"] or "{}").items()}
    algo = algo_params([spec], params)
    files = [(*key.split(".", 1), _found(str(v["path"]), near), str(v["sha256"]))
             for key, v in config.get("algorithm_files", {}).items()
             if isinstance(v, dict) and key.split(".", 1)[0] == row["algorithm"]]
    algo_files.missing([spec], files)  # the policy's checkpoint, as the sweep read it (refused if it changed)
    for alg, arrays in algo_files.arrays([spec], files).items():
        algo[alg] = {**algo.get(alg, {}), **arrays}
    control = ControlParams(**values, algo=algo)
    spec_items = tuple(sorted(config.get("spec", {}).items()))
    arena = arena_io._arena(ref, spec_items)
    ticks = _limit(manifest).ticks(arena.optimal_length)
    return Settings(ref, spec_items, row["algorithm"], noise, int(row["seed"]), ticks, control, str(row["robot"]),
                    tuple(files))


def folder(sweep_folder: Path, episode: int) -> Path:
    """Where the replay of ``episode`` is written: ``DIR/replays/episode-NNNNNN``."""
    return Path(sweep_folder) / REPLAYS / f"episode-{int(episode):06d}"


def check(row: dict, summary: dict) -> list:
    """``(metric, table, replay, agree)`` for success, ticks and path length."""
    length_row, length_new = float(row["path_length"]), float(summary["path_length"])
    return [
        ("success", bool(row["success"]), bool(summary["success"]), bool(row["success"]) == bool(summary["success"])),
        ("ticks", int(row["ticks"]), int(summary["ticks"]), int(row["ticks"]) == int(summary["ticks"])),
        ("path_length", length_row, length_new,
         math.isclose(length_row, length_new, rel_tol=1e-6, abs_tol=LENGTH_TOL)),
    ]


def warning(row: dict, checks: list) -> str:
    """The page's warning for a replay that disagrees with its row ("" when all agree)."""
    bad = [f"{m} {a:g} in the table, {b:g} replayed" if not isinstance(a, bool) else f"{m} {a} in the table, {b} "
           "replayed" for m, a, b, ok in checks if not ok]
    if not bad:
        return ""
    why = []
    if row.get("code_version") != version.code_version():
        why.append(f"the table is from code version {row.get('code_version')}, this bugjax is "
                   f"{version.code_version()}")
    if row.get("backend") == "mjx":
        why.append("the sweep ran on MJX and the replay on MuJoCo C, which differ now and then")
    return f"replay differs from the table: {'; '.join(bad)}" + (f" ({'; '.join(why)})" if why else "")


def replay(sweep_folder: Path, manifest: dict, row: dict) -> Replay:
    """Run ``row``'s episode on MuJoCo C, write it under ``DIR/replays/`` and check it."""
    s = settings(manifest, row, near=(sweep_folder, Path(sweep_folder) / "training"))
    arena = arena_io._arena(s.arena_ref, s.spec)
    outcome = E.simulate(arena, s.algorithm, "mujoco", s.noise.params(), s.seed, s.ticks, cparams=s.control,
                         side=None, robot=s.robot, registry=BUILTIN)
    checks = check(row, outcome.summary)
    out = folder(sweep_folder, row["episode"])
    record = {**s.record(), "sweep": manifest["name"], "episode": int(row["episode"]),
              "table": {m: a for m, a, _, _ in checks}}
    E.write_outputs(out, arena, outcome, record, force=True)
    return Replay(arena, outcome, row, checks, warning(row, checks), out, record)


def video(rep: Replay) -> Path:
    """The MP4 of a replay, ``replay.mp4`` beside its CSV: ``bugjax episode``'s outputs written
    again with its video (the one renderer)."""
    path = rep.folder / "replay.mp4"
    E.write_outputs(rep.folder, rep.arena, rep.outcome, rep.record, video=path, force=True)
    return path
