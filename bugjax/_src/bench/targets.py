"""Command-line options and tables of ``bugjax bench sweep``, ``scaling`` and ``parts``.

Registered in ``bugjax._src.cli.bench.TARGETS``; each ``run_*`` validates its options (a one-line
``BugjaxError``), prints a table as rows finish and returns the JSON-able result. jax and
mujoco are imported inside the ``run_*`` functions, so ``bugjax --help`` stays fast.
"""

from __future__ import annotations

import os
import shutil
import tempfile

from bugjax._src import compile_cache, limits
from bugjax._src.bench import host, parts, scaling, workload
from bugjax._src.bench.host import BATCHES, CPU_MAX_BATCH
from bugjax._src.bench.parts import PARTS
from bugjax._src.bench.scaling import SLOTS
from bugjax._src.errors import BugjaxError, lookup
from bugjax._src.limits import format_bytes

# The upper bound of each numeric option (bugjax._src.limits); processes are bounded by the cores.
BOUNDS = {"batch": limits.MAX_BATCH, "max_batch": limits.MAX_BATCH, "slot_batch": limits.MAX_BATCH,
          "chunk_size": limits.MAX_BATCH, "ticks": limits.MAX_TICKS, "warm": limits.MAX_TICKS,
          "sample": limits.MAX_EPISODES, "cpu_sample": limits.MAX_EPISODES, "devices": limits.MAX_BATCH,
          "slots": limits.MAX_WALL_SLOTS, "arenas": limits.MAX_ARENAS}


def int_list(text: str, option: str, noun: str = "values", hi: int | None = None) -> list[int]:
    """Positive integers (at most ``hi``) from a comma-separated option value (``--batch 1,8,64``);
    one-line errors."""
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise BugjaxError(f"{option} must be comma-separated integers like 1,8,64, got {text!r}") from None
    if not values or min(values) < 1:
        raise BugjaxError(f"{option} {noun} must be >= 1, got {text!r}")
    if hi is not None and max(values) > hi:
        raise BugjaxError(f"{option} {noun} must be <= {hi}, got {max(values)}")
    return values


def bounded(value, option: str):
    """``value`` (None passes) in ``[1, bound]``, the bound from :data:`BOUNDS` by option name."""
    name = option.lstrip("-").replace("-", "_")
    hi = limits.max_processes() if name == "processes" else BOUNDS.get(name, limits.MAX_EPISODES)
    what = "2 per CPU core" if name == "processes" else ""
    return limits.bound(value, option, hi, what=what)


def _header(result: dict) -> None:
    print(f"device {result['device']}  jax {result['jax']}  mujoco {result['mujoco']}  "
          f"x64 {'on' if result['x64'] else 'off'}  {result['cpu_count']} cores  load {result['load_start']}")


def _finish(result: dict) -> dict:
    result["load_end"] = host.load()
    return result


# ----------------------------------------------------------------------------------- sweep
def sweep_arguments(p):
    p.add_argument("--config", default="fig11_odometry", metavar="NAME",
                   help="sweep config file or built-in name (default fig11_odometry)")
    p.add_argument("--sample", type=int, metavar="N", help="run only the first N episodes (default all)")
    p.add_argument("--cpu-sample", type=int, metavar="N",
                   help="episodes of the sample MuJoCo C runs (default 32 per process)")
    p.add_argument("--processes", type=int, default=os.cpu_count(), metavar="N",
                   help=f"MuJoCo C worker processes, and host devices for --mjx-cpu (default {os.cpu_count()})")
    p.add_argument("--ticks", type=int, metavar="T", help="control ticks per episode (default the config's)")
    p.add_argument("--chunk-size", type=int, metavar="K", help="MJX episodes per compiled batch (default the config's)")
    p.add_argument("--devices", type=int, metavar="N", help="MJX local devices to shard over (default all)")
    p.add_argument("--mjx-cpu", action="store_true",
                   help="also run MJX on the host CPU (one device per process, 32 episodes each)")
    p.add_argument("--no-mujoco", action="store_true", help="skip the MuJoCo C process pool")
    p.add_argument("--mujoco-batch", metavar="LIST", default="32",
                   help="episodes each MuJoCo C worker runs in lockstep, a row per value (default 32; 1 = one "
                        "episode at a time)")
    p.add_argument("--mujoco-inherited", action="store_true",
                   help="one more MuJoCo C row: one episode at a time in workers that keep this process's JAX "
                        "environment (threads, host devices: the CPU path before its fix)")
    # --no-compile-cache (added by bugjax._src.cli.bench): no cold/warm compile measurement


def _sweep_row(row: dict) -> None:
    mem = row["peak_memory"]
    memory = "-" if mem is None else f"{format_bytes(mem['bytes'])} ({mem['source']})"
    print(f"{row['backend']:<9} {row['where']:<28} {row['episodes']:>8} {row['batch']:>6} {row['setup_s']:>7.1f} "
          f"{row['compile_s']:>9.1f} {row['run_s']:>8.1f} {row['episodes_per_s']:>10.2f} {row['ticks_per_s']:>11,.0f} "
          f"{row['steps_per_s']:>15,.0f}  {memory}", flush=True)


def run_sweep(args) -> dict:
    """The sweep benchmark; with the compilation cache on (the default) the MJX compile is timed
    cold, into an empty temporary cache, and then warm, in a fresh process loading that cache."""

    for option in ("sample", "cpu_sample", "processes", "ticks", "chunk_size", "devices"):
        bounded(getattr(args, option), "--" + option.replace("_", "-"))
    args.mujoco_batches = int_list(args.mujoco_batch, "--mujoco-batch", hi=limits.MAX_BATCH)
    if not getattr(args, "compile_cache", True):
        return _run_sweep(args, None)
    folder = tempfile.mkdtemp(prefix="bugjax-bench-cache-")
    try:
        with compile_cache.using(folder) as cache:
            return _run_sweep(args, cache)
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def _run_sweep(args, cache) -> dict:
    if args.mjx_cpu:
        host.host_devices(args.processes)  # before jax starts: MJX on the CPU may use every core

    config = workload.load(args.config, ticks=args.ticks, chunk_size=args.chunk_size)
    result = host.describe()
    sample = args.sample or config.n_episodes
    print(f"workload {config.name}: {config.n_episodes} episodes ({len(config.arenas)} arenas x "
          f"{len(config.algorithms)} algorithms x {len(config.noise)} noise points x {len(config.seeds)} seeds), "
          f"{config.ticks} ticks; running {sample}")
    _header(result)
    print(f"{'backend':<9} {'where':<28} {'episodes':>8} {'batch':>6} {'setup s':>7} {'compile s':>9} {'run s':>8} "
          f"{'episodes/s':>10} {'ticks/s':>11} {'physics steps/s':>15}  peak memory")
    out = workload.bench(config, args.sample, args.cpu_sample, args.processes, args.devices, args.chunk_size,
                         mujoco=not args.no_mujoco, mjx_cpu=args.mjx_cpu, report=_sweep_row,
                         mujoco_batches=args.mujoco_batches,
                         inherited=args.mujoco_inherited)
    mjx = out["rows"][0]
    if out["ratio"] is not None:
        same = " (the main run is on the CPU too: this compares CPU paths)" if result["platform"] == "cpu" else ""
        print(f"mjx / best CPU path ({out['best_cpu']}): {out['ratio']:.2f}x episodes/s{same}")
    a = out["agreement"]
    if a is not None:
        path = "" if a["max_path_rel"] is None else f", max path-length difference {100 * a['max_path_rel']:.3f} %"
        print(f"MuJoCo C vs MJX on {a['episodes']} shared episodes: {a['same_success']} same outcome, {a['same']} same "
              f"success, ticks, hits and collisions{path}" + (f"; differ: {a['differ']}" if a["differ"] else ""))
    if "projected_full_s" in mjx:
        print(f"whole workload at the sample's rate: {mjx['projected_full_s']:,.0f} s of mjx run time "
              f"(+ {mjx['compile_s']:.0f} s compile)")
    out["compile_cache"] = {"cold_s": mjx["compile_s"], "warm_s": None, "warm_cache_hits": None,
                            "entries": None if cache is None else len(compile_cache.entries(cache))}
    if cache is not None:
        warm = workload.warm_compile_in_subprocess(config_name=args.config, ticks=args.ticks,
                                                   chunk_size=args.chunk_size, devices=args.devices,
                                                   sample=args.sample)
        out["compile_cache"].update(warm_s=warm["compile_s"], warm_cache_hits=warm["cache_hits"])
        print(f"mjx compile: cold {mjx['compile_s']:.1f} s (empty cache), warm {warm['compile_s']:.1f} s (a fresh "
              f"process with the cache filled, {warm['cache_hits']} cache hit(s))")
    else:
        print(f"mjx compile: {mjx['compile_s']:.1f} s (compilation cache off: no warm compile measured)")
    return _finish({**result, **out})



# --------------------------------------------------------------------------------- scaling
def scaling_arguments(p):
    p.add_argument("--config", default="fig11_odometry", metavar="NAME",
                   help="workload config (default fig11_odometry)")
    p.add_argument("--batch", metavar="LIST", help="batch sizes (default %s; on a CPU capped at %d unless "
                   "--max-batch)" % (",".join(map(str, BATCHES)), CPU_MAX_BATCH))
    p.add_argument("--max-batch", type=int, metavar="N", help="skip batch sizes above N")
    p.add_argument("--slots", metavar="LIST", help="wall-slot counts (default %s)" % ",".join(map(str, SLOTS)))
    p.add_argument("--slot-batch", type=int, default=64, metavar="N", help="batch of the wall-slot rows (default 64)")
    p.add_argument("--ticks", type=int, default=100, metavar="T", help="control ticks per episode (default 100)")
    p.add_argument("--axis", choices=("both", "batch", "slots"), default="both", help="which table(s) (default both)")
    p.add_argument("--physics", choices=("jax", "warp"), help="MJX's implementation (default: the config's)")


def _scaling_row(row: dict) -> None:
    mem = row["peak_memory"]
    print(f"{row['axis']:<10} {row['batch']:>6} {row['wall_slots']:>5} {row['compile_s']:>9.1f} {row['seconds']:>8.2f} "
          f"{row['episodes_per_s']:>11,.1f} {row['ticks_per_s']:>11,.0f} {row['steps_per_s']:>13,.0f} "
          f"{row['us_per_episode_tick']:>9.1f}  {format_bytes(mem['bytes'])}", flush=True)


def run_scaling(args) -> dict:
    for option in ("max_batch", "slot_batch", "ticks"):
        bounded(getattr(args, option), "--" + option.replace("_", "-"))
    batches = int_list(args.batch, "--batch", hi=limits.MAX_BATCH) if args.batch else None
    slots = int_list(args.slots, "--slots", hi=limits.MAX_WALL_SLOTS) if args.slots else None

    config = workload.load(args.config, physics=args.physics)
    batches, cap = host.cpu_capped(batches or list(host.BATCHES), args.max_batch, batches is not None)
    if cap is not None and args.max_batch is None:
        print(f"(cpu device: batch sizes above {cap} skipped; pass --max-batch to change)")
    result = host.describe()
    _header(result)
    print(f"workload {config.name}, {args.ticks} ticks per episode, physics {config.physics}, default device only")
    print(f"{'axis':<10} {'batch':>6} {'slots':>5} {'compile s':>9} {'run s':>8} {'episodes/s':>11} {'ticks/s':>11} "
          f"{'steps/s':>13} {'us/ep-tick':>9}  peak memory")
    rows = []
    if args.axis in ("both", "batch"):
        rows += scaling.batch_rows(config, batches, args.ticks, report=_scaling_row)
        sat = host.saturation([r for r in rows if r["axis"] == "batch"])
        print(f"throughput within 90% of its best from batch {sat}")
    if args.axis in ("both", "slots"):
        rows += scaling.slot_rows(config, slots or list(scaling.SLOTS), args.slot_batch, args.ticks,
                                  report=_scaling_row)
    return _finish({**result, "config": config.name, "ticks": args.ticks, "rows": rows})


# ----------------------------------------------------------------------------------- parts
def parts_arguments(p):
    p.add_argument("--config", default="fig11_odometry", metavar="NAME",
                   help="workload config (default fig11_odometry)")
    p.add_argument("--batch", type=int, default=64, metavar="N", help="episodes per batch (default 64)")
    p.add_argument("--ticks", type=int, default=50, metavar="K", help="ticks per timed run (default 50)")
    p.add_argument("--warm", type=int, default=300, metavar="W",
                   help="real ticks run before the snapshot the parts start from (default 300)")
    p.add_argument("--parts", metavar="LIST", help="parts to time (default all: %s)" % ",".join(PARTS))
    p.add_argument("--robot", metavar="NAME", help="robot model: planar or wheeled (default the config's)")


def run_parts(args) -> dict:
    for option in ("batch", "ticks", "warm"):
        bounded(getattr(args, option), "--" + option)

    names = [lookup({p: p for p in parts.PARTS}, n.strip(), "part") for n in args.parts.split(",") if n.strip()] \
        if args.parts else list(parts.PARTS)
    config = workload.load(args.config, robot_name=args.robot)
    result = host.describe()
    _header(result)
    print(f"robot {config.robot}")
    snap = parts.snapshot(config, args.batch, args.warm, args.ticks)
    stats = parts.snapshot_stats(snap)
    print(f"workload {config.name}: {args.batch} episodes after {snap.ticks} ticks ({stats['done']} done, "
          f"{stats['touching']} touching a wall, {stats['collisions']} collisions so far); {args.ticks} ticks per "
          f"timed run")
    print(f"{'part':<11} {'compile s':>9} {'run s':>8} {'us/ep-tick':>10}")
    rows = parts.part_rows(snap, args.ticks, names, report=lambda r: print(
        f"{r['part']:<11} {r['compile_s']:>9.1f} {r['seconds']:>8.3f} {r['us_per_episode_tick']:>10.2f}", flush=True))
    if "tick" in names:
        print("share of the whole tick: " + ", ".join(f"{r['part']} {100 * r['share_of_tick']:.0f}%" for r in rows))
    return _finish({**result, "config": config.name, "robot": config.robot, "batch": args.batch, "ticks": args.ticks,
                    "warm_ticks": snap.ticks, "snapshot": stats, "rows": rows})
