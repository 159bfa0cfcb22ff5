"""`bugjax demo`: the README's main command — the embedded `quick` sweep and its report.

Runs `experiments/quick.toml` (20 generated arenas x all six algorithms x odometry sigma {0, 0.1},
300 s episodes, MJX on the local JAX device) into DIR/quick, writes the report (figures, Appendix D
statistics, paper-vs-ours tables) into DIR/report, and prints where everything went. Re-running
resumes the sweep instead of recomputing it.
"""

from __future__ import annotations

from pathlib import Path

from bugjax._src import compile_cache
from bugjax._src.cli.reproduce import reproduce


def register(p):
    p.description = __doc__.splitlines()[0].split(": ", 1)[1]
    p.add_argument("--out", default="bugjax-demo", metavar="DIR", help="output folder (default: ./bugjax-demo)")
    p.add_argument("--config", default="quick", metavar="NAME|TOML",
                   help="built-in config or TOML file to run instead of `quick`")
    p.add_argument("--force", action="store_true", help="replace results of a different config in DIR")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    compile_cache.add_flag(p)
    p.set_defaults(func=run)


def run(args) -> int:
    out = Path(args.out)
    compile_cache.apply(args)
    report = reproduce([args.config], out, force=args.force, progress=not args.quiet)
    print(f"sweep results (Parquet, one folder per config): {out.resolve()}")
    print(f"report: {(report / 'report.md').resolve()}  (figures beside it)")
    return 0
