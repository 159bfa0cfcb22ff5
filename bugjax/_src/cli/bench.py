"""`bugjax bench TARGET`: throughput measurements (never asserted by tests).

Targets live in ``TARGETS`` (name -> :class:`Target`): each adds its own options and returns a
JSON-able result after printing its table. ``physics`` times the MJX backend for a list of batch
sizes on the current JAX device and the MuJoCo C backend on this CPU; ``timestep`` reprints the
timestep measurement behind footbot.xml's 0.01 s x 10. ``sweep``, ``scaling`` and ``parts`` (the
whole-sweep benchmark, its scaling tables and the per-part profile) live in ``bugjax._src.bench``.
"""

from __future__ import annotations

import dataclasses
import json
import os
import sys
import tempfile
from pathlib import Path
from typing import Callable

import jax
import mujoco

from bugjax._src import compile_cache, limits
from bugjax._src.bench import commands, host
from bugjax._src.bench import physics as B
from bugjax._src.bench import targets as bench_targets
from bugjax._src.bench.host import BATCHES, CPU_MAX_BATCH
from bugjax._src.errors import BugjaxError, lookup
from bugjax._src.physics import mjx_backend as mb
from bugjax._src.physics import timing
from bugjax._src.sweep import shard


@dataclasses.dataclass(frozen=True)
class Target:
    help: str
    add_arguments: Callable
    run: Callable  # (args) -> dict


def _physics_arguments(p):
    p.add_argument("--batch", metavar="LIST", help="comma-separated batch sizes (default %s; on a CPU capped "
                   "at %d unless --max-batch)" % (",".join(map(str, BATCHES)), CPU_MAX_BATCH))
    p.add_argument("--max-batch", type=int, metavar="N", help="skip batch sizes above N")
    p.add_argument("--ticks", type=int, default=100, help="control ticks per episode (default 100)")
    p.add_argument("--rays", default="cast,mjx", metavar="LIST",
                   help="ray methods to time, from cast,mjx (default both)")
    p.add_argument("--arenas", type=int, default=8, help="generated arenas the episodes cycle over (default 8)")
    p.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo C CPU rate")
    p.add_argument("--sense", action="store_true",
                   help="also time the rangefinder read alone per ray method (reads/s in the ticks/s column)")


def _physics(args) -> dict:
    for option in ("--ticks", "--arenas", "--max-batch"):
        bench_targets.bounded(getattr(args, option[2:].replace("-", "_")), option)
    methods = [lookup(mb.RAY_METHODS, m.strip(), "ray method") for m in args.rays.split(",") if m.strip()]
    if not methods:
        raise BugjaxError("--rays needs at least one of cast,mjx")
    batches = (bench_targets.int_list(args.batch, "--batch", "sizes", hi=limits.MAX_BATCH) if args.batch
               else list(host.BATCHES))
    batches, cap = host.cpu_capped(batches, args.max_batch, args.batch is not None)
    if cap is not None and args.max_batch is None:
        print(f"(cpu device: batch sizes above {cap} skipped; pass --max-batch to change)")
    arenas = B.arenas(args.arenas)
    commands = B.command_script(args.ticks)
    device = host.device_name()
    header = {
        "device": device, "jax": jax.__version__, "mujoco": mujoco.__version__,
        "ticks": args.ticks, "arenas": args.arenas,
    }
    rows = []
    print(f"device {device}  jax {jax.__version__}  mujoco {mujoco.__version__}  "
          f"{args.ticks} ticks/episode  {args.arenas} arenas")
    print(f"{'backend':<9} {'rays':<6} {'batch':>6} {'compile s':>9} {'ticks/s':>12} {'physics steps/s':>16}")

    def show(row):
        rows.append(row)
        steps = f"{row['steps_per_s']:>16,.0f}" if row["steps_per_s"] else f"{'-':>16}"
        print(f"{row['backend']:<9} {row['rays']:<6} {row['batch']:>6} {row['compile_s']:>9.1f} "
              f"{row['ticks_per_s']:>12,.0f} {steps}", flush=True)

    for method in methods:
        batch = mb.build(arenas, rays=method)
        header["substeps"] = batch.substeps
        for size in batches:
            show(B.mjx_rate(batch, size, commands))
        if args.sense:
            for size in batches:
                show(B.sense_rate(batch, size, reads=args.ticks))
    if not args.no_mujoco:
        show(B.mujoco_rate(arenas, commands))
    for method in methods:
        sat = host.saturation([r for r in rows if r["rays"] == method and r["backend"] == "mjx"], "ticks_per_s")
        if sat is not None:
            print(f"mjx rays={method}: throughput within 90% of its best from batch {sat}")
    return {**header, "rows": rows}


def _timestep_arguments(p):
    p.add_argument("--timesteps", default=None, metavar="LIST",
                   help="comma-separated timesteps in s (default 0.02,0.01,0.005,0.0025)")


def _timestep(args) -> dict:
    try:
        steps = [float(v) for v in args.timesteps.split(",")] if args.timesteps else list(timing.CANDIDATES)
    except ValueError:
        raise BugjaxError(f"--timesteps must be comma-separated numbers, got {args.timesteps!r}") from None
    print(f"{'timestep':>8} {'substeps':>8} {'peak pen. mm':>12} {'rest pen. mm':>12} {'tunnelled':>9} {'drift mm':>8}")
    rows = []
    for dt in steps:
        if not 0 < dt <= 0.1:
            raise BugjaxError(f"timestep {dt:g} s is outside (0, 0.1]; pick one dividing 0.1 s")
        r = timing.measure(dt)
        rows.append(r)
        print(f"{r['timestep']:>8g} {r['substeps']:>8d} {r['peak_penetration_mm']:>12.2f} "
              f"{r['resting_penetration_mm']:>12.2f} {str(r['tunnelled']):>9} {r['drift_mm']:>8.2f}", flush=True)
    return {"rows": rows}


def _commands_arguments(p):
    p.add_argument("--commands", metavar="LIST",
                   help=f"comma-separated, from {','.join(commands.COMMANDS)} (default fig11,reproduce; on a CPU demo)")
    p.add_argument("--work", metavar="DIR", help="keep the runs' folders and caches here (default: a temporary one)")


def _commands(args) -> dict:
    default = "demo" if jax.default_backend() == "cpu" else "fig11,reproduce"
    names = [lookup(commands.COMMANDS, n.strip(), "command") and n.strip()
             for n in (args.commands or default).split(",") if n.strip()]
    if not names:
        raise BugjaxError(f"--commands needs at least one of {', '.join(commands.COMMANDS)}")
    return {"device": host.device_name(), "rows": commands.run(names, Path(args.work) if args.work else None)}


TARGETS: dict[str, Target] = {
    "physics": Target("MJX steps/s and ticks/s per batch size, and MuJoCo C's rate", _physics_arguments, _physics),
    "timestep": Target("penetration, tunnelling and drift per physics timestep", _timestep_arguments, _timestep),
    "sweep": Target("a sweep config's episodes (fig11) on MJX beside MuJoCo C on the CPU cores",
                    bench_targets.sweep_arguments, bench_targets.run_sweep),
    "scaling": Target("sweep throughput against batch size and wall slots", bench_targets.scaling_arguments,
                      bench_targets.run_scaling),
    "parts": Target("cost of each part of a control tick (the profile), and of physics levers",
                    bench_targets.parts_arguments, bench_targets.run_parts),
    "targets": Target("each shipped command end to end (fresh processes), cold and warm, beside its targets",
                      _commands_arguments, _commands),
}


def _device_line(target: str) -> str:
    """The ``device:`` line: the JAX device(s) the target ran on (``timestep`` runs MuJoCo C only)."""
    if target == "timestep":
        return f"cpu ({os.cpu_count()} cores), MuJoCo C"

    return shard.device_line(jax.local_devices())


def register(p):
    p.description = "Throughput benchmarks; rates are printed, never asserted."
    targets = p.add_subparsers(dest="target", metavar="TARGET", parser_class=type(p))
    targets.required = True
    for name, target in TARGETS.items():
        t = targets.add_parser(name, help=target.help, description=target.help)
        target.add_arguments(t)
        t.add_argument("--json", metavar="FILE", help="also write the results as JSON")
        t.add_argument("--force", action="store_true", help="overwrite an existing --json file")
        compile_cache.add_flag(t)
        t.set_defaults(func=run)


def run(args) -> int:
    out = Path(args.json) if args.json else None
    if out is not None:
        if out.exists() and not args.force:
            raise BugjaxError(f"{out} exists; pass --force to overwrite it or choose another --json file")
        if not out.parent.is_dir():
            raise BugjaxError(f"folder {out.parent} does not exist; create it or choose another --json file")
    compile_cache.apply(args)
    result = {"target": args.target, **TARGETS[args.target].run(args)}
    print(f"device: {_device_line(args.target)}")
    if out is not None:
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
        with os.fdopen(fd, "w") as f:
            json.dump(result, f, indent=2)
        os.replace(tmp, out)
        print(f"wrote {out}", file=sys.stderr)
    return 0
