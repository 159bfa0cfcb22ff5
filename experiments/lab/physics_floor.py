"""The physics floor: which cheaper MJX settings keep the parity and penetration bounds.

    python experiments/lab/physics_floor.py --episodes 48 --json floor.json
    python experiments/lab/physics_floor.py --time-only --batch 1024 --json $OUT/floor_gpu.json

A control tick is mostly its ``substeps`` dependent ``mjx.step`` calls. Each variant of
``VARIANTS`` is a set of robot-MJCF ``<option>`` attributes (``bugjax._src.physics.model.with_options``:
timestep, integrator, solver, iteration limits), given to both backends alike, and the substep
loop's ``unroll`` (``mjx_backend.build(unroll=)``). For each it measures

(a) parity, the variant on MJX against the same variant on MuJoCo C on the scripted wall probe
    (``bugjax._src.physics.timing.SCRIPT`` in ``timing.ROOM``), with the bounds of
    ``tests/test_physics_parity.py``: pose and yaw every tick < 1e-3 (float32), ranges along each
    trajectory < 1e-3 m (float32); pose < 1e-6 m and ranges < 1e-4 m with 64-bit floats;
(b) penetration: the deepest body-wall overlap on the probe and on a full-speed head-on run into
    a 2 cm wall (both backends, every tick), and between ticks on MuJoCo C at every physics step
    (``timing.measure``), against the 1 cm bound; tunnelling fails it;
(c) behaviour: ``--episodes`` episodes of ``--config`` (spread over its arenas, algorithms and
    noise levels, ``--ticks`` long) through the sweep engine's MJX program, against the shipped
    physics: the fraction with the same success, and with the same success, ticks, hit and
    collision counts; "results unchanged" needs >= 99.9 % the same success (only the variants
    that hold (a) and (b) are run, unless ``--behaviour all``);
(d) time per episode-tick of the ``physics`` and ``tick`` parts of ``bugjax bench parts``
    (``--batch`` episodes of the config after ``--warm`` ticks, ``--k`` ticks per run), all
    variants raced against each other by ``bugjax._src.bench.host.race``, on the default JAX device.

``--time-only`` runs (d) alone (no MuJoCo C, no sweep), for a GPU; ``--no-timing`` skips it;
``--behaviour-only`` runs (c) alone for the variants given. A variant ``holds`` when every
bound of (a) and (b) holds; it ``takes`` when (c) is at or above the target too.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import sys
from pathlib import Path

import numpy as np

SAME_SUCCESS_TARGET = 0.999  # "results unchanged": share of episodes with today's success
BOUNDS = {  # tests/test_physics_parity.py
    "pose_f32_m": 1e-3, "yaw_f32_rad": 1e-3, "ranges_f32_m": 1e-3,
    "pose_f64_m": 1e-6, "ranges_f64_m": 1e-4, "penetration_m": 1e-2,
}


@dataclasses.dataclass(frozen=True)
class Variant:
    """MJCF ``<option>`` attributes over footbot.xml's and the substep loop's unroll."""

    options: tuple = ()
    unroll: int = 1

    def xml(self) -> str:
        from bugjax._src.physics import model

        return model.with_options(model.robot_xml(), dict(self.options))

    def build(self) -> dict:
        return {"robot_xml": self.xml(), "unroll": self.unroll}


VARIANTS = {  # name -> (what it is, the variant)
    "shipped": ("10 x 0.01 s, implicitfast, Newton 4/4 (footbot.xml)", Variant()),
    "unroll2": ("substep loop unrolled by 2", Variant(unroll=2)),
    "unroll5": ("substep loop unrolled by 5", Variant(unroll=5)),
    "unroll10": ("substep loop fully unrolled (10 fused steps)", Variant(unroll=10)),
    "dt0.02": ("timestep 0.02 s, 5 substeps", Variant((("timestep", "0.02"),))),
    "dt0.05": ("timestep 0.05 s, 2 substeps", Variant((("timestep", "0.05"),))),
    "euler": ("semi-implicit Euler integrator", Variant((("integrator", "Euler"),))),
    "rk4": ("RK4 integrator", Variant((("integrator", "RK4"),))),
    "cg": ("CG solver, 4/4 iterations", Variant((("solver", "CG"),))),
    "newton2/2": ("Newton, 2 iterations, 2 line-search steps", Variant((("iterations", "2"), ("ls_iterations", "2")))),
    "newton1/1": ("Newton, 1 iteration, 1 line-search step", Variant((("iterations", "1"), ("ls_iterations", "1")))),
}
SHIPPED = next(iter(VARIANTS))


def _yaw_error(a, b):
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


def _arena(walls):
    from envgen.arena import from_boxes

    return from_boxes(walls, start=(0.0, 0.0), target=(-1.0, -1.0), heading=0.0, size=6.0)


def _c_run(variant: Variant, walls, commands):
    from bugjax._src.physics.mujoco_backend import Episode
    from envgen.mjcf import arena_to_mjcf

    return Episode(arena_to_mjcf(_arena(walls), robot=variant.xml())).run(commands)


@functools.cache
def _scripted():
    import jax

    from bugjax._src.physics import mjx_backend as mb

    return jax.jit(mb.scripted)


def _mjx_run(variant: Variant, walls, commands, x64: bool = False):
    import jax
    import jax.numpy as jnp

    from bugjax._src.physics import mjx_backend as mb

    if x64:  # traces cached under float32 (e.g. RK4's inner jits) must not leak into a 64-bit one
        jax.clear_caches()
    with jax.enable_x64(x64):
        model = mb.select_arena(mb.build([_arena(walls)], **variant.build()), 0)
        poses, ranges = _scripted()(model, jnp.asarray(commands))
        out = np.asarray(poses), np.asarray(ranges)
    if x64:
        jax.clear_caches()
    return out


def parity(variant: Variant) -> dict:
    """(a) and (b) for one variant (see the module doc); ``*_m`` in metres."""
    from bugjax._src.physics import timing

    full = np.tile([timing.FULL_SPEED, 0.0], (len(timing.SCRIPT), 1))
    pc, rc = _c_run(variant, timing.ROOM, timing.SCRIPT)
    pm, rm = _mjx_run(variant, timing.ROOM, timing.SCRIPT)
    p64, r64 = _mjx_run(variant, timing.ROOM, timing.SCRIPT, x64=True)
    hc, _ = _c_run(variant, timing.THIN_WALL, full)
    hm, _ = _mjx_run(variant, timing.THIN_WALL, full)
    options = dict(variant.options)
    probe = timing.measure(float(options.pop("timestep", 0.01)), options)
    pen = lambda walls, poses: max(timing.penetration(walls, p[:2]) for p in poses)  # noqa: E731
    face = timing.THIN_WALL[0][0] - timing.THIN_WALL[0][2]
    out = {
        "pose_f32_m": float(np.abs(pm[:, :2] - pc[:, :2]).max()),
        "yaw_f32_rad": float(_yaw_error(pm[:, 2], pc[:, 2]).max()),
        "ranges_f32_m": float(np.abs(rm - rc).max()),
        "pose_f64_m": float(np.abs(p64[:, :2] - pc[:, :2]).max()),
        "ranges_f64_m": float(np.abs(r64 - rc).max()),
        "penetration_m": max(pen(timing.ROOM, pc), pen(timing.ROOM, pm), pen(timing.THIN_WALL, hc),
                             pen(timing.THIN_WALL, hm), 1e-3 * probe["peak_penetration_mm"]),
        "tunnelled": bool(probe["tunnelled"] or hc[:, 0].max() > face or hm[:, 0].max() > face),
        "peak_between_ticks_mm": probe["peak_penetration_mm"],
        "drift_vs_1ms_mm": probe["drift_mm"],
        "final_pose_c": pc[-1].tolist(),
        "final_pose_mjx": pm[-1].tolist(),
        "finite": bool(np.all(np.isfinite(pm)) and np.all(np.isfinite(pc))),
    }
    out["holds"] = bool(out["finite"] and not out["tunnelled"] and all(out[k] < b for k, b in BOUNDS.items()))
    return out


def behaviour(config, variants: dict, episodes: int) -> dict:
    """(c): metric columns of ``episodes`` spread episodes per variant, compared with the first."""
    import jax

    from bugjax._src.bench import workload as W
    from bugjax._src.sweep import mjx_program

    plan = W.spread(config, episodes)
    columns = {}
    for name, variant in variants.items():
        arenas = mjx_program.prepare(config, **variant.build())
        backend = mjx_program.MjxBackend(config, jax.devices()[:1], size=len(plan), arenas=arenas)
        columns[name] = backend.metrics(plan)
        print(f"  behaviour {name}: compile {backend.compile_s:.1f} s", flush=True)
    ref = columns[next(iter(variants))]
    out = {}
    for name, cols in columns.items():
        got = W.agreement(ref, cols, np.arange(len(plan)), pairs=False)
        out[name] = {"episodes": got["episodes"], "same_success": got["same_success"] / got["episodes"],
                     "same_counts": got["same"] / got["episodes"], "identical": got["identical"] / got["episodes"],
                     "success": float(np.mean(cols["success"])), "differ": got["differ"]}
    return out


def timings(config, variants: dict, batch: int, warm: int, k: int, names=("physics", "tick")) -> dict:
    """(d): us per episode-tick of the ``names`` parts of each variant (``physics``, ``tick``), raced."""
    from bugjax._src.bench import parts
    from bugjax._src.rollout import mjx as R
    from bugjax._src.sweep import arenas as arena_io

    snap = parts.snapshot(config, batch, warm, k)
    arena_list = arena_io.arenas(config)
    entries = {}
    for name, variant in variants.items():
        made = parts.programs(R.prepare(arena_list, robot=config.robot, **variant.build()), k)
        for part in names:
            init, program = made[part]
            entries[f"{name}|{part}"] = (program, (snap.ep, init(snap.ep, snap.carry, snap.commands)))
    rows = parts.raced(entries, batch, k)
    out = {name: {} for name in variants}
    for key, row in rows.items():
        name, part = key.split("|")
        out[name][part] = row
    return out


def main(argv=None) -> int:
    from bugjax._src.bench import host
    from bugjax._src.bench import workload as W
    from bugjax._src.errors import BugjaxError, lookup

    ap = argparse.ArgumentParser(prog="physics_floor", description=__doc__.split("\n")[0])
    ap.add_argument("--config", default=W.WORKLOAD, help=f"sweep config of (c) and (d) (default {W.WORKLOAD})")
    ap.add_argument("--variants", nargs="+", help="variant names (default all; the shipped one is always first)")
    ap.add_argument("--episodes", type=int, default=48, help="(c) episodes (default 48)")
    ap.add_argument("--ticks", type=int, help="(c) ticks per episode (default: the config's time limit)")
    ap.add_argument("--batch", type=int, default=64, help="(d) episodes per timed program (default 64)")
    ap.add_argument("--warm", type=int, default=300, help="(d) ticks before the snapshot (default 300)")
    ap.add_argument("--k", type=int, default=20, help="(d) ticks per timed run (default 20)")
    ap.add_argument("--parts", nargs="+", choices=("physics", "tick"), default=["physics", "tick"],
                    help="(d) parts to time (default both)")
    ap.add_argument("--behaviour", choices=("holding", "all"), default="holding",
                    help="(c) for the variants that hold (a) and (b) (default), or for all")
    ap.add_argument("--behaviour-only", action="store_true", help="run (c) alone, for all given variants")
    ap.add_argument("--time-only", action="store_true", help="run (d) alone (no MuJoCo C, no sweep)")
    ap.add_argument("--no-timing", action="store_true", help="skip (d) (run it in another process or on a GPU)")
    ap.add_argument("--json", type=Path, required=True, help="result file (a new file)")
    args = ap.parse_args(argv)
    try:
        if args.json.exists():
            raise BugjaxError(f"{args.json} exists; choose another --json")
        names = list(dict.fromkeys([SHIPPED, *(args.variants or VARIANTS)]))
        variants = {n: lookup(VARIANTS, n, "variant")[1] for n in names}
        for name, value in (("--episodes", args.episodes), ("--ticks", args.ticks), ("--batch", args.batch),
                            ("--k", args.k), ("--warm", args.warm)):
            low = 0 if name == "--warm" else 1
            if value is not None and not low <= value <= 100_000:
                raise BugjaxError(f"{name} must be in {low}..100000, got {value}")
        if args.time_only and args.no_timing:
            raise BugjaxError("--time-only and --no-timing leave nothing to run; pass one of them")
        config = W.load(args.config, ticks=args.ticks)
    except BugjaxError as exc:
        print(f"physics_floor: error: {exc}", file=sys.stderr)
        return 2
    out = {"host": host.describe(), "args": {k: str(v) for k, v in vars(args).items()},
           "variants": {n: {"what": VARIANTS[n][0], "options": dict(v.options), "unroll": v.unroll}
                        for n, v in variants.items()}}
    if args.behaviour_only:
        out["behaviour"] = behaviour(config, variants, args.episodes)
        for name, row in out["behaviour"].items():
            print(f"behaviour {name}: {row}", flush=True)
    elif not args.time_only:
        out["parity"] = {}
        for name, variant in variants.items():
            out["parity"][name] = parity(variant)
            print(f"parity {name}: {out['parity'][name]}", flush=True)
        runs = {n: v for n, v in variants.items()
                if n == SHIPPED or args.behaviour == "all" or out["parity"][n]["holds"]}
        out["behaviour"] = behaviour(config, runs, args.episodes)
        for name, row in out["behaviour"].items():
            print(f"behaviour {name}: {row}", flush=True)
    if not (args.no_timing or args.behaviour_only):
        out["timing"] = timings(W.load(args.config), variants, args.batch, args.warm, args.k, tuple(args.parts))
        for name, row in out["timing"].items():
            print(f"timing {name}: " + ", ".join(f"{p} {r['us_per_episode_tick']:.1f} us" for p, r in row.items()))
    if "parity" in out:
        for name in variants:
            b = out["behaviour"].get(name, {"same_success": 0.0})
            out["parity"][name]["takes"] = bool(out["parity"][name]["holds"] and b["same_success"] >= SAME_SUCCESS_TARGET)
    tmp = args.json.with_name(args.json.name + ".tmp")
    tmp.write_text(json.dumps(out, indent=2, default=str) + "\n")
    tmp.rename(args.json)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
