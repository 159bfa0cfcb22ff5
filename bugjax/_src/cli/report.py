"""`bugjax report DIR`: figures (PNG, PDF) and report.md with our tables beside the paper's."""

from __future__ import annotations

import sys
from pathlib import Path

from bugjax._src import limits
from bugjax._src.api import report


def register(p):
    p.description = ("Write the study's figures, the Appendix D statistics and report.md "
                     "from one or more sweep folders (or a folder of sweeps).")
    p.add_argument("dirs", nargs="+", metavar="DIR", help="sweep folder(s), or a folder holding sweep folders")
    p.add_argument("--out", metavar="OUT", help="report folder (default: DIR/report of the first DIR)")
    p.add_argument("--force", action="store_true", help="replace an existing report folder")
    p.add_argument("--resamples", type=int, default=10_000, help="bootstrap resamples (default 10000)")
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    p.add_argument("--allow-mixed-versions", action="store_true",
                   help="report sweeps run by different code versions together (refused by default)")
    p.set_defaults(func=run)


def run(args) -> int:
    limits.bound(args.resamples, "--resamples", limits.MAX_RESAMPLES, lo=100)
    limits.bound(args.seed, "--seed", 2**32 - 1, lo=0)
    out = Path(args.out) if args.out else Path(args.dirs[0]) / "report"
    report([Path(d) for d in args.dirs], out, force=args.force, n_resamples=args.resamples, seed=args.seed,
           allow_mixed_versions=args.allow_mixed_versions)
    print(f"wrote {out / 'report.md'} and {out / 'figures'}", file=sys.stderr)
    return 0
