"""`bugjax sweep CONFIG --out DIR`: run (or resume) a sweep config into a Parquet episode table.

CONFIG is a TOML file or a built-in name (quick, fig11_odometry, fig13_recognition,
fig13_fp_paper, fig14_distance). Re-running the same command skips the chunks already on disk; a folder
holding another config's results, or results of another code version, is refused unless --force.
The JAX compilation cache is on unless --no-compile-cache (bugjax._src.compile_cache). With --ray the
chunks run on a Ray cluster (`ray start --head`, then --ray auto), written into the same table.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

from bugjax._src import compile_cache, limits
from bugjax._src.bench.host import peak_memory
from bugjax._src.cli.options import add_run_options, add_set_option, parse_sets
from bugjax._src.limits import format_bytes
from bugjax._src.sweep import engine, storage, toml_config


def register(p):
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    p.add_argument("config", metavar="CONFIG", help="TOML file or built-in name (quick, fig11_odometry, ...)")
    p.add_argument("--out", metavar="DIR", help="output folder (default: out/<config name>)")
    add_run_options(p, "episodes per compiled batch and Parquet file (default: the config's); 'auto': the most "
                       "the device's memory holds; a resumed sweep keeps its chunk size")
    add_set_option(p)
    p.add_argument("--max-chunks", type=int, metavar="K", help="stop after K new chunks (resume later)")
    p.add_argument("--ray", metavar="ADDRESS",
                   help="run the chunks on the Ray cluster at ADDRESS ('auto': the one `ray start` began on "
                        "this node; 'local': a new one); --devices is then the number of Ray workers (default "
                        "one per GPU, else one per CPU); needs bugjax[ray]")
    p.set_defaults(func=run)


def run(args) -> int:
    limits.bound(args.max_chunks, "--max-chunks", limits.MAX_EPISODES)
    config = toml_config.load(args.config, backend=args.backend, chunk_size=args.chunk_size, physics=args.physics)
    if args.set:
        files = [(a, n) for a in config.algorithms for n in config.registry.spec(a).files]
        config = toml_config.with_params(config, parse_sets(args.set, files))
    check_devices(args.devices, config.backend)
    if args.ray is not None:
        engine.ray_module()  # the extra is installed, before anything is printed or written
    compile_cache.apply(args)
    out = Path(args.out) if args.out else Path("out") / config.name
    storage.check(out, engine.manifest(config), force=args.force)  # a folder it may not write: one line, first
    run_sweep(config, out, args.devices, args.force, not args.quiet, args.max_chunks, ray=args.ray)
    return 0


def check_devices(devices, backend: str) -> None:
    """``--devices``: at least 1; for MuJoCo C at most ``limits.max_processes()`` (an MJX count is
    checked against the local devices when the sweep starts)."""
    hi = limits.max_processes() if backend == "mujoco" else limits.MAX_BATCH
    limits.bound(devices, "--devices", hi, what="worker processes: 2 per core" if backend == "mujoco" else "")


def run_sweep(config, out, devices=None, force=False, progress=True, max_chunks=None, ray=None, programs=None,
              on_launch=None):
    """Run one sweep and print a one-line summary; returns the engine's ``SweepRun``. ``programs``:
    an ``mjx_program.Programs`` shared with other sweeps of this process (one compile per program);
    ``on_launch`` as ``engine.run``'s."""

    print(f"device: {engine.device_line(config, devices)}", file=sys.stderr)
    print(header(config, out), file=sys.stderr)
    t0 = time.perf_counter()
    r = engine.run(config, out, devices=devices, force=force, progress=progress, max_chunks=max_chunks, ray=ray,
                   programs=programs, on_launch=on_launch)
    elapsed = time.perf_counter() - t0
    if not r.ran_chunks:
        print(f"{config.name}: all {len(r.skipped_chunks)} chunks already in {out}; nothing to run", file=sys.stderr)
    elif ray is not None:  # workers run at once: their chunk times add up to more than the run took
        left = r.n_chunks - len(r.skipped_chunks) - len(r.ran_chunks)
        print(f"{config.name}: ran {r.ran_episodes} episodes in {len(r.ran_chunks)} chunks in {elapsed:.1f} s end "
              f"to end on {r.device} ({r.wall_s:.1f} s of chunk time, {r.compile_s:.1f} s of compile, summed "
              f"over workers); {len(r.skipped_chunks)} chunks resumed, {left} left", file=sys.stderr)
    else:
        left = r.n_chunks - len(r.skipped_chunks) - len(r.ran_chunks)
        print(f"{config.name}: ran {r.ran_episodes} episodes in {len(r.ran_chunks)} chunks in {r.wall_s:.1f} s "
              f"(+ compile {r.compile_s:.1f} s), {r.episodes_per_s:.2f} episodes/s on {r.device}; "
              f"{len(r.skipped_chunks)} chunks resumed, {left} left{_peak(config)}", file=sys.stderr)
    if r.phases:
        print(phases_line(config.name, elapsed, r.phases), file=sys.stderr)
    return r


def phases_line(name: str, elapsed: float, phases: dict, where: str = "in the engine") -> str:
    """``'fig11: 40.2 s in the engine: setup 0.0 s, arenas 1.9 s, ...'`` (``engine.PHASES``); ``where``
    says what the phases are of (read back by ``bugjax bench targets``)."""
    return f"{name}: {elapsed:.1f} s {where}: " + ", ".join(f"{k} {v:.1f} s" for k, v in phases.items())


def _peak(config) -> str:
    """``'; peak device memory 12.3 GiB'`` after a local MJX run on devices that report it, else ``''``
    (a CPU reports no allocator statistics; the process's resident size says nothing of one sweep)."""
    if config.backend != "mjx":
        return ""

    peak = peak_memory()
    return f"; peak device memory {format_bytes(peak['bytes'])}" if peak["source"] == "device" else ""


def header(config, out) -> str:
    """The line a sweep starts with: its sizes, ticks, backend and config hash, and the folder."""
    ticks = f"{config.ticks} ticks" if config.scaling is None else (
        f"up to {config.ticks} ticks ({config.scaling.per_metre:g} s per optimal metre)")
    return (f"{config.name}: {config.n_episodes} episodes ({len(config.arenas)} arenas x {len(config.algorithms)} "
            f"algorithms x {len(config.noise)} noise points x {len(config.seeds)} seeds), {ticks}, "
            f"backend {config.backend}, config {config.hash} -> {out}")
