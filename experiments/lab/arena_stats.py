"""Layout statistics of a sweep's generated arenas beside the study's maps (``envgen.stats``).

    python experiments/lab/arena_stats.py [--config TOML] [--out DIR] [--ablate] [--force]

Generates the arenas of the config's ``[arenas] seeds`` (default: fig11_odometry's 200, with the
config's ``[arenas] spec`` overrides) with the shipped generator ("study", the ArenaSpec
defaults) and with bugjax's earlier one ("bugjax_v1", ``envgen.spec.BUGJAX_V1``), and prints the median, quartiles, min and max of each statistic.
``--ablate`` also runs the study generator with one earlier rule at a time, the measured effect
of each row of ``results/generator_diff.md``. With ``--out`` it writes ``arena_stats.json``
(summaries, and per-arena rows of the two generators) and ``arena_stats.png`` (histograms of the raw and padded paths).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

# The study's 209 published maps, start (-5.5, -5.5), target (4, 4): the raw-grid A* and the
# wall fraction, and bugjax's padded optimal path on the same maps imported.
STUDY = {"raw_path": {"median": 15.43, "q1": 14.49, "q3": 16.60, "min": 13.44, "max": 19.52},
         "wall_fraction": {"mean": 0.112}, "optimal_length": {"median": 15.66}}
CONFIG = Path(__file__).parent.parent / "fig11_odometry.toml"
# One other rule at a time: bugjax_v1's (the walk with its tick cap, the door shape with its
# rate), and the study's ARGoS wall width.
ABLATIONS = {"edge": {"edge": "turn"},
             "walk": {"walk": "agents", "max_agent_ticks": 10_000},
             "clear_centre": {"clear_centre": "point"},
             "outline": {"outline": "outer"},
             "room_split": {"room_split": "halve"},
             "doors": {"door_shape": "line", "door_fraction": 0.01},
             "border_width": {"border_width": 0.1},
             "wall_thickness": {"wall_thickness": 0.2}}


def arenas_of(path: Path) -> tuple[list[int], dict]:
    """The generator seeds and ArenaSpec overrides of a sweep config (read as ``bugjax sweep`` does)."""
    from bugjax._src.errors import BugjaxError
    from bugjax._src.sweep import toml_config

    config = toml_config.load(path)
    if any(ref.file for ref in config.arenas):
        raise BugjaxError(f"{path}: arena files have no generator statistics; give a config of seeds")
    return [ref.seed for ref in config.arenas], dict(config.spec)


def run_variant(spec, seeds) -> dict:
    from tqdm import tqdm

    from envgen import stats

    rows = [stats.arena_stats(spec, s) for s in tqdm(seeds, desc="arenas", file=sys.stderr, leave=False)]
    return {"spec": spec.to_dict(), "summary": stats.summary(rows), "rows": rows}


def table(results: dict) -> str:
    """Markdown table of the summaries, the study's numbers first."""
    def cell(s, name):
        v = s.get(name, {})
        if "median" not in v:
            return f"{100 * v['mean']:.1f} %" if "mean" in v and name == "wall_fraction" else ""
        if name == "wall_fraction":
            return f"{100 * v['mean']:.1f} % ({100 * v['min']:.1f}-{100 * v['max']:.1f})"
        if "q1" not in v:
            return f"{v['median']:.2f}"
        if name in ("rooms", "doors", "dead_ends", "walls"):
            return f"{v['median']:g} [{v['q1']:g}, {v['q3']:g}] {v['min']:g}-{v['max']:g}"
        return f"{v['median']:.2f} [{v['q1']:.2f}, {v['q3']:.2f}] {v['min']:.2f}-{v['max']:.2f}"

    names = ("raw_path", "optimal_length", "wall_fraction", "rooms", "doors", "dead_ends", "walls")
    lines = ["| generator | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|",
             "| study maps (209) | " + " | ".join(cell(STUDY, n) for n in names) + " |"]
    for label, result in results.items():
        lines.append(f"| {label} | " + " | ".join(cell(result["summary"], n) for n in names) + " |")
    return "\n".join(lines)


def figure(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), sharey=True)
    bins = np.arange(12.0, 24.01, 0.5)
    for ax, name, title in zip(axes, ("raw_path", "optimal_length"),
                               ("raw 8-connected path (m)", "bugjax padded optimal path (m)")):
        for label in ("bugjax_v1", "study"):
            values = [r[name] for r in results[label]["rows"]]
            ax.hist(values, bins=bins, histtype="step", linewidth=1.5, label=f"{label} generator")
        ax.axvline(STUDY[name]["median"], color="k", linestyle="--", label="study maps, median")
        if "q1" in STUDY[name]:
            for q in ("q1", "q3"):
                ax.axvline(STUDY[name][q], color="k", linestyle=":", linewidth=1)
        ax.set_xlabel(title)
    axes[0].set_ylabel("arenas")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv=None) -> int:
    from envgen.spec import BUGJAX_V1, ArenaSpec

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", type=Path, default=CONFIG, help="sweep config whose [arenas] seeds to use")
    p.add_argument("--out", type=Path, help="folder for arena_stats.json and arena_stats.png")
    p.add_argument("--ablate", action="store_true", help="also one earlier rule at a time")
    p.add_argument("--force", action="store_true", help="overwrite existing outputs")
    args = p.parse_args(argv)
    if args.out and not args.force and any((args.out / f).exists() for f in ("arena_stats.json", "arena_stats.png")):
        print(f"error: {args.out}/arena_stats.* exist; pass --force", file=sys.stderr)
        return 2
    from bugjax._src.errors import BugjaxError
    from envgen.errors import ArenaError

    try:
        seeds, overrides = arenas_of(args.config)
        study = ArenaSpec.from_dict(overrides)
    except (BugjaxError, ArenaError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    variants = {"study": study, "bugjax_v1": ArenaSpec.from_dict({**BUGJAX_V1, **overrides})}
    if args.ablate:
        variants |= {"study, " + ", ".join(f"{f}={x}" for f, x in v.items()): dataclasses.replace(study, **v)
                     for v in ABLATIONS.values()}
    results = {label: run_variant(spec, seeds) for label, spec in variants.items()}
    print(f"{len(seeds)} arenas, seeds of {args.config.name}; median [q1, q3] min-max")
    print(table(results))
    if args.out:
        from envgen.io_json import write_text_atomic

        args.out.mkdir(parents=True, exist_ok=True)
        # Per-arena rows for the two generators; summaries only for the one-rule variants.
        kept = {label: r if label in ("study", "bugjax_v1") else {k: v for k, v in r.items() if k != "rows"}
                for label, r in results.items()}
        write_text_atomic(args.out / "arena_stats.json",
                          json.dumps({"config": args.config.name, "study_maps": STUDY, "results": kept}, indent=1))
        figure(results, args.out / "arena_stats.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
