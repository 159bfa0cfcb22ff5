"""``bugjax train CONFIG``: evolve a navigator (``bugjax._src.learn.train``) into a run folder."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from bugjax._src import compile_cache, limits
from bugjax._src.errors import BugjaxError
from bugjax._src.learn import config as train_config
from bugjax._src.learn import train


def register(p) -> None:
    p.add_argument("config", help="training config (TOML; see docs/tutorials/learned.md)")
    p.add_argument("--out", metavar="DIR", help="run folder (default out/train/NAME)")
    p.add_argument("--resume", action="store_true", help="go on from the folder's last checkpoint")
    p.add_argument("--force", action="store_true", help="start over in a folder that holds a run")
    p.add_argument("--generations", type=int, metavar="G", help="run at most G more generations (resume later)")
    p.add_argument("--time-budget", type=float, metavar="S",
                   help="start no new generation after S seconds (checkpointed; resume later)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    compile_cache.add_flag(p)
    p.set_defaults(func=run)


def run(args) -> int:
    if args.resume and args.force:
        raise BugjaxError("--resume and --force: choose one (go on, or start over)")
    if args.generations is not None:
        limits.bound(args.generations, "--generations", train_config.MAX_GENERATIONS, lo=1)
    if args.time_budget is not None:
        limits.bound(args.time_budget, "--time-budget", 7 * 24 * 3600.0, lo=1.0, what="seconds")
    config = train_config.load(args.config)
    if importlib.util.find_spec("evosax") is None:
        raise BugjaxError("bugjax train needs evosax: pip install 'bugjax[learn]'")
    compile_cache.apply(args)
    out = Path(args.out) if args.out else Path("out") / "train" / config.name
    summary = train.train(config, out, resume=args.resume, force=args.force, progress=not args.quiet,
                          generations=args.generations, budget_s=args.time_budget)
    final = summary["final"]
    print(f"{out}/policy.npz: generation {summary['generations']} of {config.generations}, policy fitness {final['policy']:.3f} "
          f"(success {final['policy_success']:.0%} on its training episodes), {summary['episodes']} episodes "
          f"in {summary['wall_s']:.0f} s on {summary['device']}")
    return 0
