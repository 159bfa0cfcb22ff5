"""The survey's own figures (paper Figs. 2, 3 and 4): every algorithm's path in each environment.

    python experiments/lab/literature_figures.py [--backend mjx] [--out DIR] [--time-limit S]

The paper's Fig. 2 (a simple block), Fig. 3 (a more challenging environment: Com fails there,
Bug1 handles it) and Fig. 4 (where the local-direction rules of DistBug, Rev1 and Rev2 take long
paths) are images; ``experiments/literature/*.json`` approximates the shapes its text and captions
describe (each file's ``source`` says which). Every registered algorithm runs in each at zero noise
(one MJX batch per figure, or one by one on MuJoCo C); the script writes
``<name>.png``/``.pdf`` (one panel per algorithm, as fig10) and ``literature_summary.json``
(per-figure, per-algorithm metrics, the backend and the code version) into ``--out`` (default
``experiments/results/literature``).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from fig10_trajectories import LABELS, PANELS, figure, simulate_all

ARENAS = Path(__file__).parent.parent / "literature"
DEFAULT_OUT = Path("experiments/results/literature")
TITLES = {
    "fig2_simple": "cf. paper Fig. 2: a simple environment",
    "fig3_challenging": "cf. paper Fig. 3: a more challenging environment",
    "fig4_direction": "cf. paper Fig. 4: an environment against the local-direction rules",
}


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="literature_figures", description=__doc__.splitlines()[0])
    p.add_argument("--backend", choices=("mjx", "mujoco"), default="mjx")
    p.add_argument("--time-limit", type=float, default=300.0, help="seconds (default 300)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output folder (default {DEFAULT_OUT})")
    args = p.parse_args(argv)

    from bugjax._src import __version__, robot
    from bugjax._src.episode.run import _jsonable
    from bugjax._src.errors import BugjaxError
    from bugjax._src.limits import MAX_TIME_LIMIT, bound
    from bugjax._src.sweep.version import code_version
    from envgen import io_json

    try:
        bound(args.time_limit, "--time-limit", MAX_TIME_LIMIT, lo=0.1, what="seconds")
    except BugjaxError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    ticks = round(args.time_limit / robot.CONTROL_DT)
    args.out.mkdir(parents=True, exist_ok=True)
    doc = dict(backend=args.backend, time_limit=args.time_limit, bugjax_version=__version__,
               code_version=code_version(), figures={})
    for path in sorted(ARENAS.glob("*.json")):
        arena = io_json.load(path)
        results = simulate_all(arena, args.backend, ticks)
        title = f"{TITLES.get(path.stem, path.stem)} ({arena.source}); zero noise, {args.time_limit:g} s"
        figure(arena, results, args.out / f"{path.stem}.png", args.out / f"{path.stem}.pdf", title)
        doc["figures"][path.stem] = dict(arena=f"experiments/literature/{path.name}",
                                         optimal_length=arena.optimal_length,
                                         algorithms={a: results[a][0] for a in PANELS})
        for a in PANELS:
            s = results[a][0]
            print(f"{path.stem} {LABELS[a]:>10}: success={s['success']!s:<5} time={s['time_to_goal']:.1f} s "
                  f"normalised length={s['normalised_length']:.2f} hits={s['hit_count']}")
    (args.out / "literature_summary.json").write_text(json.dumps(_jsonable(doc), indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
