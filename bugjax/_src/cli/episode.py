"""`bugjax episode`: run one episode on MuJoCo C or MJX and write its debugging outputs.

Writes ``DIR/trajectory.csv`` (one row per tick), ``summary.json`` (success, time to goal, path,
optimal and normalised length, hit count, and the configuration), ``trajectory.png`` (top-down,
paper Fig. 10 style), ``transitions.log`` (tick, from-mode, to-mode, reason); ``--video`` adds a
MuJoCo-rendered MP4 (offscreen: MUJOCO_GL=egl or osmesa) and ``--viewer`` opens MuJoCo's
interactive viewer (needs a display) and ``--rerun FILE.rrd`` writes a Rerun recording (extra
``bugjax[rerun]``). An existing non-empty DIR (or video, or recording) is refused unless ``--force``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
from pathlib import Path

from bugjax._src import compile_cache, limits, robot
from bugjax._src import noise as N
from bugjax._src.api import generate_arena, load_arena, run_episode
from bugjax._src.cli.arena import add_obstacle_options, obstacle_spec
from bugjax._src.cli.options import add_set_option, parse_sets
from bugjax._src.control.user import registry_for
from bugjax._src.episode import rerun_log
from bugjax._src.episode import run as E
from bugjax._src.episode import viewer as V
from bugjax._src.errors import BugjaxError, lookup
from bugjax._src.sweep.config import NoisePoint
from envgen.spec import MAX_LENGTH, ArenaSpec


def register(p):
    p.description = ("Run one bug-algorithm episode and write trajectory.csv, summary.json, "
                     "trajectory.png and transitions.log into --out (optionally an MP4 video and a Rerun "
                     "recording).")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--arena", metavar="FILE.json", help="arena file (bugjax arena ... writes one)")
    src.add_argument("--seed", type=int, metavar="S", help="generate the arena of this seed")
    p.add_argument("--size", type=float, default=None, metavar="M",
                   help="with --seed: arena side in metres (default 14; start, target, clear squares scale)")

    add_obstacle_options(p)
    p.add_argument("--algorithm", required=True, metavar="NAME",
                   help="a registered algorithm (wf, com, com1, bug2, alg1, alg2, ...; an unknown name lists "
                        "them), or FILE.py:SPEC for an AlgorithmSpec in your own file")
    p.add_argument("--backend", default="mujoco", help="mujoco (C, CPU; default) or mjx")
    add_noise_options(p)
    add_set_option(p)
    p.add_argument("--robot", default="planar", metavar="NAME",
                   help="planar (default: the study's kinematic base) or wheeled (two wheels on a floor)")
    p.add_argument("--episode-seed", type=int, default=0, metavar="K", help="episode seed (noise draws)")
    p.add_argument("--side", default="left", metavar="SIDE",
                   help="wall-following direction: left (s_WF=-1, the study's, default) or right")
    p.add_argument("--time-limit", type=float, default=300.0, metavar="SECONDS", help="episode length (default 300)")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (must be new or empty)")
    p.add_argument("--video", metavar="FILE.mp4", help="also render an MP4 video of the episode")
    p.add_argument("--viewer", action="store_true", help="show the episode in MuJoCo's viewer")
    p.add_argument("--rerun", metavar="FILE.rrd",
                   help="also write a Rerun recording of the episode (pip install 'bugjax[rerun]'; open it with "
                        "`rerun FILE.rrd`)")
    p.add_argument("--force", action="store_true", help="replace an existing output folder / video / recording")
    compile_cache.add_flag(p)
    p.set_defaults(func=run)  # envgen ArenaErrors are reported by bugjax._src.cli.main like BugjaxError


# The flags of the releases before the noise had one set of names: hidden, still accepted.
_OLD_FLAGS = {"odometry_sigma": "--odometry-noise", "p_fp": "--fp", "p_fn": "--fn", "distance_sigma": "--distance-noise",
              "range_sigma": "--range-noise", "wheel_radius_mismatch": "--wheel-mismatch",
              "wheel_base_error": "--base-error"}


def add_noise_options(p):
    """One flag per ``NoisePoint`` field, ``--<field-name-with-dashes>``, its help the field's
    ``bugjax._src.noise.FIELD_DOCS`` line (the names are the TOML keys and Parquet columns)."""
    for f in dataclasses.fields(NoisePoint):
        kind = type(f.default)
        metavar = {float: "X", int: "N", str: "NAME"}[kind]
        flag = "--" + f.name.replace("_", "-")
        p.add_argument(flag, dest=f.name, type=kind, default=f.default, metavar=metavar,
                       help=f"{N.FIELD_DOCS[f.name]} (default {f.default})")
        if f.name in _OLD_FLAGS:
            p.add_argument(_OLD_FLAGS[f.name], dest=f.name, type=kind, default=f.default, help=argparse.SUPPRESS)


def noise_point(args) -> NoisePoint:
    """The episode's ``NoisePoint`` from the noise flags (validated by ``NoisePoint.params``)."""
    return NoisePoint(**{f.name: getattr(args, f.name) for f in dataclasses.fields(NoisePoint)})


def _arena(args):
    """The episode's arena and its file (None for a generated one)."""
    if args.arena is not None:
        if args.size is not None or args.boxes or args.pillars:
            raise BugjaxError("--size, --boxes and --pillars apply to --seed (a generated arena), not to --arena")
        return load_arena(args.arena), str(args.arena)
    if args.size is not None and not 0 < args.size <= MAX_LENGTH:
        raise BugjaxError(f"--size must be in (0, {MAX_LENGTH:g}] m, got {args.size:g}")
    spec = ArenaSpec() if args.size is None else ArenaSpec().with_size(args.size)
    limits.bound(args.seed, "--seed", limits.SEED_MAX, lo=0)
    return generate_arena(args.seed, obstacle_spec(spec, args)), None


def run(args) -> int:
    if args.video is not None:
        os.environ.setdefault("MUJOCO_GL", "egl")  # MuJoCo picks its GL backend at import
    registry, (name,) = registry_for([args.algorithm])
    params = {}
    for (alg, k), v in parse_sets(args.set, [(name, f) for f in registry.spec(name).files]).items():
        lookup({name: None}, alg, "algorithm of --set (this episode runs)")
        params[k] = v
    if not (math.isfinite(args.time_limit) and args.time_limit > 0):
        raise BugjaxError(f"--time-limit must be a positive number of seconds, got {args.time_limit}")
    limits.bound(args.time_limit, "--time-limit", limits.MAX_TIME_LIMIT, lo=0, what="seconds per episode")
    limits.bound(args.episode_seed, "--episode-seed", limits.SEED_MAX, lo=0)
    if args.odometry_model == "encoders" and args.robot != "wheeled":
        raise BugjaxError("--odometry-model encoders reads wheel joints; pass --robot wheeled")
    out = Path(args.out)
    E.check_target(out, args.force)
    if args.video is not None and Path(args.video).exists() and not args.force:
        raise BugjaxError(f"video file {args.video} already exists; choose another path or pass --force")
    if args.rerun is not None:
        rerun_log.check_target(args.rerun, args.force)
        rerun_log.rerun_module()
    viewer = None
    if args.viewer:
        V.require_display()
        viewer = V.LiveViewer() if args.backend == "mujoco" else None
    arena, arena_file = _arena(args)
    compile_cache.apply(args)
    try:
        ep = run_episode(arena, args.algorithm, noise_point(args), args.episode_seed, backend=args.backend,
                         time_limit=args.time_limit, side=args.side, params=params, robot=args.robot,
                         on_tick=viewer)
    finally:
        if viewer is not None:
            viewer.close()
    if args.viewer and args.backend == "mjx":
        V.replay(arena, ep.outcome.records)
    ep.settings.update(arena_file=arena_file, arena_seed=args.seed if arena_file is None else arena.seed,
                       arena_size=args.size, boxes=args.boxes, pillars=args.pillars, obstacle_yaw=args.obstacle_yaw)
    ep.save(out, video=args.video, force=args.force)
    if args.rerun is not None:
        ep.save_rerun(args.rerun, force=args.force)
    s = ep.summary
    result = (f"reached the target in {s['time_to_goal']:.1f} s" if s["success"]
              else f"stopped after {s['ticks'] * robot.CONTROL_DT:.1f} s, target not reached" if s.get("stopped")
              else "did not reach the target")
    print(f"{ep.outcome.algorithm} on {ep.outcome.backend}: {result}; path {s['path_length']:.2f} m "
          f"(optimal {s['optimal_length']:.2f} m), {s['hit_count']} hits -> {out}"
          + ("" if args.rerun is None else f", {args.rerun}"))
    return 0
