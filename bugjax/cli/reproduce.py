"""`bugjax reproduce --out DIR`: the study's three sweeps (Fig. 11, 13, 14) and the report, in one go.

Each study runs into DIR/<name> (resumable: re-running continues where it stopped), then the
report is written to DIR/report (regenerated from the sweeps each time).
"""

from __future__ import annotations

from bugjax import compile_cache

STUDIES = ("fig11_odometry", "fig13_recognition", "fig14_distance")


def register(sub):
    p = sub.add_parser("reproduce", help="run fig11, fig13 and fig14 and write the report",
                       description=__doc__.splitlines()[0].split(": ", 1)[1])
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (one sub-folder per study)")
    p.add_argument("--studies", nargs="+", default=list(STUDIES), metavar="NAME",
                   help=f"built-in configs or TOML files to run (default: {' '.join(STUDIES)})")
    p.add_argument("--backend", choices=("mjx", "mujoco"), help="override the configs' backend")
    p.add_argument("--devices", type=int, metavar="N", help="devices (mjx) or processes (mujoco), as `sweep`")
    p.add_argument("--chunk-size", type=int, metavar="K", help="episodes per chunk for every study, as `sweep`")
    p.add_argument("--force", action="store_true", help="replace results of different configs")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    compile_cache.add_flag(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    compile_cache.apply(args)
    reproduce(args.studies, Path(args.out), backend=args.backend, devices=args.devices, force=args.force,
              progress=not args.quiet, chunk_size=args.chunk_size)
    return 0


def reproduce(studies, out, backend=None, devices=None, force=False, progress=True, resamples=10_000,
              chunk_size=None):
    """Validate every config first, run each into ``out/<name>``, then write ``out/report``."""
    import sys

    from bugjax.cli.sweep import run_sweep
    from bugjax.errors import BugjaxError
    from bugjax.report.build import build_report
    from bugjax.sweep import config as C

    from bugjax.cli.sweep import check_devices

    configs = [C.load(s, backend=backend, chunk_size=chunk_size) for s in studies]  # all configs checked before any compute
    for c in configs:
        check_devices(devices, c.backend)
    names = [c.name for c in configs]
    if len(set(names)) != len(names):
        raise BugjaxError(f"two studies share the name {next(n for n in names if names.count(n) > 1)!r}; "
                          "give each config its own name")
    from bugjax.sweep.engine import Programs

    programs = Programs()  # studies that share a program (same arenas, ticks, ...) compile it once
    for c in configs:
        run_sweep(c, out / c.name, devices=devices, force=force, progress=progress, programs=programs)
    report = build_report([out / c.name for c in configs], out / "report", force=True, n_resamples=resamples)
    print(f"wrote {report / 'report.md'}", file=sys.stderr)
    return report
