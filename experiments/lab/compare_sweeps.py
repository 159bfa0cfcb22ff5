"""Episode-by-episode agreement of two runs of the same episodes (other device, backend or physics).

    python experiments/lab/compare_sweeps.py DIR_A DIR_B [--json FILE]

Episodes are matched on (arena seed or file, algorithm, noise models and values, episode seed);
only episodes present in both are compared (a sweep cut off part-way compares its finished
chunks). Prints, over all matched episodes and over the noise-free ones: the fraction with the
same success, with the same success + ticks + hit count, and with, in addition, path lengths
within 0.1 mm; both success rates; and the same per algorithm. Float32 episodes of 3000 ticks are chaotic (a wall
corner turns a 1e-6 m difference into another route), so agreement is statistical, not exact.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

PATH_TOL = 1e-4  # m
EXACT = ("success", "ticks", "hit_count")  # compared exactly


def _key_columns(df) -> list[str]:
    from bugjax._src.sweep.storage import NOISE_COLUMNS

    cols = ["arena_seed", "arena_file", "algorithm", "odometry_model", *NOISE_COLUMNS, "seed"]
    return cols + (["fp_model"] if "fp_model" in df.columns else [])


def agreement(a, b) -> dict:
    """Agreement of episode tables ``a`` and ``b`` (pandas, ``bugjax._src.sweep.storage.SCHEMA`` rows),
    counted by ``bugjax._src.bench.workload.agreement`` on the matched rows."""
    from bugjax._src.bench import workload

    keys = [c for c in _key_columns(a) if c in b.columns]
    m = a.merge(b, on=keys, suffixes=("_a", "_b"))

    def block(sel) -> dict:
        s = m[sel]
        cols = {side: {k: s[f"{k}_{side}"].to_numpy() for k in (*EXACT, "path_length")} for side in "ab"}
        got = workload.agreement(cols["a"], cols["b"], np.arange(len(s)), exact=EXACT, path_tol=PATH_TOL,
                                 pairs=False)
        n = max(len(s), 1)
        return {"episodes": int(len(s)), "same_success": float(got["same_success"] / n),
                "same_success_ticks_hits": float(got["same"] / n),
                "same_and_path_within_0.1mm": float(got["identical"] / n),
                "success_a": float(s["success_a"].mean()) if len(s) else float("nan"),
                "success_b": float(s["success_b"].mean()) if len(s) else float("nan")}

    from bugjax._src.sweep.storage import NOISE_COLUMNS

    free = np.logical_and.reduce([m[c].to_numpy() == 0 for c in NOISE_COLUMNS])
    by_alg = {a: block((m["algorithm"] == a).to_numpy()) for a in sorted(m["algorithm"].unique())}
    return {"all": block(np.ones(len(m), bool)), "noise_free": block(free), "by_algorithm": by_alg}


def main(argv=None) -> int:
    from bugjax._src.errors import BugjaxError
    from bugjax._src.report.build import load

    p = argparse.ArgumentParser(prog="compare_sweeps", description=__doc__.splitlines()[0])
    p.add_argument("a", type=Path)
    p.add_argument("b", type=Path)
    p.add_argument("--json", type=Path, help="also write the result as JSON (a new file)")
    args = p.parse_args(argv)
    try:
        if args.json is not None and args.json.exists():
            raise BugjaxError(f"{args.json} exists; choose another --json")
        (da, _), (db, _) = load([args.a]), load([args.b])
        out = {"a": str(args.a), "b": str(args.b), **agreement(da, db)}
    except BugjaxError as exc:
        print(f"compare_sweeps: error: {exc}", file=sys.stderr)
        return 2
    for part in ("all", "noise_free"):
        r = out[part]
        print(f"{part}: {r['episodes']} episodes in both; same success {100 * r['same_success']:.2f} %, "
              f"same success+ticks+hits {100 * r['same_success_ticks_hits']:.2f} %, and path within 0.1 mm "
              f"{100 * r['same_and_path_within_0.1mm']:.2f} %; success {100 * r['success_a']:.2f} % vs "
              f"{100 * r['success_b']:.2f} %")
    print("success by algorithm (a vs b): " + ", ".join(
        f"{a} {100 * r['success_a']:.1f} vs {100 * r['success_b']:.1f} %" for a, r in out["by_algorithm"].items()))
    if args.json is not None:
        args.json.write_text(json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
