"""Device job: run several sweep configs that differ only in ``[control]`` in one process.

    python3 tools/device/variants.py DEADLINE OUT CONFIG.toml [CONFIG.toml ...]

The configs must share arenas, algorithms, noise, ticks and chunk size; the compiled MJX program
takes the controller parameters as arguments, so it is compiled once and each further config
costs only its run. A config is skipped when fewer than 40 s are left before DEADLINE (s).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path


def main(argv) -> int:
    from bugjax.cli.sweep import run_sweep
    from bugjax.sweep import config as C
    from bugjax.sweep import engine

    t0 = time.time()
    deadline, out, paths = float(argv[0]), Path(argv[1]), argv[2:]
    configs = [C.load(p) for p in paths]
    first = configs[0]
    same = lambda c: (c.arenas, c.algorithms, c.noise, c.seeds, c.ticks, c.chunk_size)  # noqa: E731
    odd = [c.name for c in configs if same(c) != same(first)]
    if odd:
        print(f"not one program: {', '.join(odd)} differ from {first.name} beyond [control]", file=sys.stderr)
        return 2
    shared = {}
    plain = engine._mjx

    def reuse(config, devs, trajectories=False, size=None):
        key = (tuple(d.id for d in devs), trajectories, size)
        if key not in shared:
            shared[key] = plain(config, devs, trajectories, size)
        shared[key].config = config  # program_args reads the controller parameters from here
        return shared[key]

    engine._mjx = reuse
    for config, path in zip(configs, paths):
        left = deadline - (time.time() - t0)
        if left < 40:
            print(f"skip {config.name}: {left:.0f} s left", file=sys.stderr)
            continue
        r = run_sweep(config, out / Path(path).stem, progress=False)
        print(f"== {config.name}: {r.ran_episodes} episodes, run {r.wall_s:.1f} s, compile {r.compile_s:.1f} s, "
              f"{time.time() - t0:.0f} s since start", file=sys.stderr, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
