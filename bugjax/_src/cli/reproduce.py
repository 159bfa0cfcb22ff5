"""`bugjax reproduce --out DIR`: the study's three sweeps (Fig. 11, 13, 14) and the report, in one go.

Studies whose programs differ only in their arenas run as one compiled MJX program over the union
of their unfinished episodes (bugjax._src.sweep.union), in batches sized to device memory unless
--batch; each is written into DIR/<name> as `bugjax sweep` writes it (resumable: re-running
continues where it stopped). Others (another robot, time limit, backend mujoco) run one by one.
Then the report is written to DIR/report (regenerated from the sweeps each time).
"""

from __future__ import annotations

import importlib
import sys
import threading
import time
from pathlib import Path

from bugjax._src import compile_cache
from bugjax._src.cli.options import add_run_options
from bugjax._src.cli.sweep import check_devices, header, phases_line, run_sweep
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import engine, shard, toml_config, union
from bugjax._src.sweep.mjx_program import Programs
from bugjax._src.sweep.result import Clock
from bugjax._src.sweep.toml_config import parse_chunk_size

STUDIES = ("fig11_odometry", "fig13_recognition", "fig14_distance")
REPORT = "bugjax._src.report.build"  # the report's module: statsmodels, matplotlib (seconds to import)


def register(p):
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (one sub-folder per study)")
    p.add_argument("--studies", nargs="+", default=list(STUDIES), metavar="NAME",
                   help=f"built-in configs or TOML files to run (default: {' '.join(STUDIES)})")
    add_run_options(p, "episodes per chunk (Parquet file) for every study, as `sweep`")
    p.add_argument("--batch", metavar="K|auto",
                   help="episodes per compiled batch of the studies run as one program (default: auto, the most "
                        "the device's memory holds; on a CPU the studies' largest chunk size, as a bigger batch "
                        "runs no faster there and writes nothing for longer)")
    p.set_defaults(func=run)


def run(args) -> int:
    batch = None if args.batch is None else parse_chunk_size(args.batch, "--batch")
    compile_cache.apply(args)
    reproduce(args.studies, Path(args.out), backend=args.backend, devices=args.devices, force=args.force,
              progress=not args.quiet, chunk_size=args.chunk_size, batch=batch, physics=args.physics)
    return 0


def reproduce(studies, out, backend=None, devices=None, force=False, progress=True, resamples=10_000,
              chunk_size=None, batch=None, programs=None, physics=None):
    """Validate every config first, run them into ``out/<name>`` (as one program where they can
    share one, ``bugjax._src.sweep.union``), then write ``out/report``. ``batch``: the union's batch
    (None: ``union.default_batch``); ``programs``: an ``mjx_program.Programs`` to take compiled programs
    from and keep them in; ``physics``: MJX's implementation for every study (None: each config's)."""

    # All checked before any compute.
    configs = [toml_config.load(s, backend=backend, chunk_size=chunk_size, physics=physics) for s in studies]
    for c in configs:
        check_devices(devices, c.backend)
    names = [c.name for c in configs]
    if len(set(names)) != len(names):
        raise BugjaxError(f"two studies share the name {next(n for n in names if names.count(n) > 1)!r}; "
                          "give each config its own name")
    programs = Programs() if programs is None else programs  # a program the studies share compiles once
    report = Prefetch(REPORT)  # imported while the first launch runs (seconds of statsmodels, matplotlib) ...
    accelerated = any(c.backend == "mjx" for c in configs) and shard.local_devices()[0].platform != "cpu"
    overlap = report.start if accelerated else None  # ... on an accelerator: a CPU's launch computes on the
    # cores that import would take from it
    t0, before = time.perf_counter(), {}
    clock = Clock(before)
    for c in configs:  # every arena built (and checked) before anything runs; once per process
        arena_io.arenas(c, progress=progress)
    clock.lap("arenas")
    groups, notes = union.groups(configs, programs)  # prepares the batched arenas it compares
    clock.lap("program")
    print(phases_line("reproduce", time.perf_counter() - t0, before, "before the sweeps"), file=sys.stderr)
    for note in notes:
        print(note, file=sys.stderr)
    for group in groups:
        if len(group) == 1:
            c = configs[group[0]]
            run_sweep(c, out / c.name, devices=devices, force=force, progress=progress, programs=programs,
                      on_launch=overlap)
        else:
            run_union([configs[i] for i in group], out, devices, force, progress, batch, programs, overlap)
    t0 = time.perf_counter()
    written = report.module().build_report([out / c.name for c in configs], out / "report", force=True,
                                           n_resamples=resamples)
    print(f"wrote {written / 'report.md'} in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return written


class Prefetch:
    """Module ``name``, imported in a background thread from :meth:`start` (called when the first
    launch is on the accelerator: the interpreter waits then, and imports nothing else) until
    :meth:`module` needs it. Never started: imported there. An import that failed in the thread raises
    its error where the module is needed."""

    def __init__(self, name: str):
        self.name, self.thread, self.error = name, None, None

    def start(self) -> None:
        if self.thread is None:
            self.thread = threading.Thread(target=self._import, name=f"import {self.name}", daemon=True)
            self.thread.start()

    def _import(self) -> None:
        try:
            importlib.import_module(self.name)
        except Exception as error:  # noqa: BLE001 (kept for module() to raise in the caller's thread)
            self.error = error

    def module(self):
        if self.thread is not None:
            self.thread.join()
        if self.error is not None:
            raise self.error
        return importlib.import_module(self.name)


def run_union(configs, out, devices, force, progress, batch, programs, on_launch=None):
    """Run ``configs`` as one program (``bugjax._src.sweep.union.run``; ``on_launch`` as its) and
    print what each did."""

    print(f"device: {engine.device_line(configs[0], devices)}", file=sys.stderr)
    for c in configs:
        print(header(c, out / c.name), file=sys.stderr)
    names = ", ".join(c.name for c in configs)
    t0 = time.perf_counter()
    u = union.run(configs, [out / c.name for c in configs], devices=devices, force=force, progress=progress,
                  batch=batch, programs=programs, on_launch=on_launch)
    rate = u.episodes / u.wall_s if u.wall_s > 0 else float("nan")
    print(f"union of {names}: {u.episodes} episodes as one program in {u.batches} batches of {u.batch}, "
          f"{u.wall_s:.1f} s (+ compile {u.compile_s:.1f} s), {rate:.2f} episodes/s on {u.device}; "
          f"{time.perf_counter() - t0:.1f} s end to end", file=sys.stderr)
    if u.phases:
        print(phases_line(f"union of {names}", time.perf_counter() - t0, u.phases), file=sys.stderr)
    for c, r in zip(configs, u.runs):
        left = r.n_chunks - len(r.skipped_chunks) - len(r.ran_chunks)
        print(f"{c.name}: ran {r.ran_episodes} episodes in {len(r.ran_chunks)} chunks in the union; "
              f"{len(r.skipped_chunks)} chunks resumed, {left} left", file=sys.stderr)
    return u
