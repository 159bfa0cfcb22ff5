"""Device job: run several sweep configs that differ only in ``[control]`` in one process.

    python3 tools/device/variants.py DEADLINE OUT CONFIG.toml [CONFIG.toml ...]

Configs that share arenas, ticks and chunk size share one compiled MJX program
(``bugjax._src.sweep.mjx_program.Programs``: the algorithms, controller parameters and noise are its arguments), so
it is compiled once and each further config costs only its run. A config is skipped when fewer than 40 s are left before DEADLINE (s).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path


def main(argv) -> int:
    from bugjax._src.cli.sweep import run_sweep
    from bugjax._src.sweep import toml_config
    from bugjax._src.sweep.mjx_program import Programs

    t0 = time.time()
    deadline, out, paths = float(argv[0]), Path(argv[1]), argv[2:]
    configs = [toml_config.load(p) for p in paths]
    programs = Programs()  # configs that differ only in arguments ([control], noise) share one program
    for config, path in zip(configs, paths):
        left = deadline - (time.time() - t0)
        if left < 40:
            print(f"skip {config.name}: {left:.0f} s left", file=sys.stderr)
            continue
        r = run_sweep(config, out / Path(path).stem, progress=False, programs=programs)
        print(f"== {config.name}: {r.ran_episodes} episodes, run {r.wall_s:.1f} s, compile {r.compile_s:.1f} s, "
              f"{programs.compiles} program(s) built, {time.time() - t0:.0f} s since start", file=sys.stderr,
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
