"""Paper Fig. 10: one generated arena, every algorithm, top-down trajectories side by side.

    python experiments/lab/fig10_trajectories.py [--seed 0] [--backend mjx] [--out DIR]

Runs WF, Com, Com1, Bug2, Alg1 and Alg2 in the same arena at zero noise for 300 s (on MJX all
six are one batch of one compiled program; ``--backend mujoco`` runs them one by one on MuJoCo
C) and writes ``fig10_trajectories.png``/``.pdf`` (panels a-f titled like the paper's, with the
time to the target or the time run) and ``fig10_summary.json`` (per-algorithm metrics and the
configuration) into ``--out`` (default ``experiments/results/fig10``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from bugjax._src.control.registry import (
    ALGORITHM_NAMES as PANELS,  # every registered algorithm
)
from bugjax._src.control.registry import NAMES as LABELS

DEFAULT_OUT = Path("experiments/results/fig10")


def simulate_all(arena, backend: str, ticks: int):
    """{name: (summary, records)} for every panel algorithm."""
    import jax
    import numpy as np

    from bugjax._src import metrics
    from bugjax._src import noise as N
    from bugjax._src.control import ALGORITHMS

    if backend == "mujoco":
        from bugjax._src.episode.run import simulate

        return {a: (o.summary, o.records) for a in PANELS
                for o in [simulate(arena, a, "mujoco", ticks=ticks)]}
    from bugjax._src.rollout import mjx as R

    arenas = R.prepare([arena], wall_slots=max(8, len(arena.walls) + len(arena.obstacles)))
    run = R.make_rollout(arenas, ticks, trajectories=True)
    b = len(PANELS)
    res = run(np.zeros(b, np.int32), [ALGORITHMS[a] for a in PANELS], N.make_noise(), np.zeros(b, np.int32))
    rows = metrics.summarise(res.metrics, np.full(b, arenas.optimal[0]))
    out = {}
    for i, a in enumerate(PANELS):
        n = int(res.metrics.ticks[i])
        out[a] = (rows[i], jax.tree.map(lambda x: np.asarray(x[i, :n]), res.records))
    return out


def figure(arena, results, path_png: Path, path_pdf: Path, title: str | None = None) -> None:
    """One panel per algorithm (every registered one), titled like the paper's."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from bugjax._src.episode import plot

    rows = -(-len(PANELS) // 3)
    fig, axes = plt.subplots(rows, 3, figsize=(12, 4.4 * rows), squeeze=False)
    for ax in axes.ravel()[len(PANELS):]:
        ax.set_visible(False)
    for k, (ax, name) in enumerate(zip(axes.ravel(), PANELS)):
        summary, records = results[name]
        panel = f"{chr(ord('a') + k)}) " + plot.episode_title(LABELS[name], summary)
        plot.draw(ax, arena, records, panel, legend=(k == 0))
    fig.suptitle(title or f"Arena seed {arena.seed}: every algorithm, zero noise, 300 s limit (cf. paper Fig. 10)")
    fig.tight_layout()
    fig.savefig(path_png, dpi=120)
    fig.savefig(path_pdf)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="fig10_trajectories", description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=0, help="generated arena seed (default 0)")
    p.add_argument("--backend", choices=("mjx", "mujoco"), default="mjx")
    p.add_argument("--time-limit", type=float, default=300.0, help="seconds (default 300)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    args = p.parse_args(argv)

    from bugjax._src import __version__, robot
    from bugjax._src.episode.run import _jsonable
    from envgen.generate import generate

    arena = generate(seed=args.seed)
    ticks = round(args.time_limit / robot.CONTROL_DT)
    results = simulate_all(arena, args.backend, ticks)
    args.out.mkdir(parents=True, exist_ok=True)
    figure(arena, results, args.out / "fig10_trajectories.png", args.out / "fig10_trajectories.pdf")
    doc = dict(arena_seed=args.seed, backend=args.backend, time_limit=args.time_limit,
               bugjax_version=__version__, algorithms={a: results[a][0] for a in PANELS})
    (args.out / "fig10_summary.json").write_text(json.dumps(_jsonable(doc), indent=2) + "\n")
    for a in PANELS:
        s = results[a][0]
        print(f"{LABELS[a]:>5}: success={s['success']!s:<5} time={s['time_to_goal']:.1f} s "
              f"normalised length={s['normalised_length']:.2f}")
    print(f"wrote {args.out / 'fig10_trajectories.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
