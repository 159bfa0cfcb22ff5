"""Success tables of odometry sweeps side by side, with 95 % cluster-bootstrap intervals over arenas.

    python experiments/lab/seed_tables.py NAME=DIR [NAME=DIR ...] [--resamples N]

Each DIR is an odometry sweep (``bugjax sweep fig11_odometry`` or a variant of it). Prints, as
markdown: success at sigma 0 per algorithm (one column per sweep), success per algorithm and sigma
(the drift table, with the range over episode seeds where a sweep holds several), and Alg1 against
Bug2 paired by arena and episode seed ("Alg1 fails where Bug2 succeeds" and the reverse, and how
often Alg1's path length equals Bug2's). Intervals: ``bugjax._src.report.precision.cluster_bootstrap``
(arenas resampled with replacement, seeded), as the report's precision section.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

ALGORITHMS = ("wf", "com", "com1", "bug2", "alg1", "alg2")
AXIS = "odometry_sigma"


def _rows(folder: Path) -> pd.DataFrame:
    from bugjax._src.report.build import load

    df, _ = load([folder])
    return df[(df["p_fp"] == 0) & (df["p_fn"] == 0) & (df["distance_sigma"] == 0)]


def success_cells(df: pd.DataFrame, resamples: int = 10_000, seed: int = 0) -> pd.DataFrame:
    """Per (algorithm, sigma): success %, its 95 % interval, episodes, and the per-seed min/max."""
    from bugjax._src.report.precision import cluster_bootstrap

    algos = [a for a in ALGORITHMS if a in set(df["algorithm"])]
    levels = sorted(df[AXIS].unique())
    cells = pd.MultiIndex.from_product([algos, levels], names=["algorithm", AXIS])
    boot = cluster_bootstrap(df, AXIS, cells, n_resamples=resamples, seed=seed)
    lo, hi = boot.interval("success")
    per_seed = df.groupby(["algorithm", AXIS, "seed"])["success"].mean().unstack("seed").reindex(cells)
    return pd.DataFrame({"success": 100 * boot.estimate["success"], "lo": 100 * lo, "hi": 100 * hi,
                         "n": boot.n["success"].astype(int), "seed_min": 100 * per_seed.min(axis=1).to_numpy(),
                         "seed_max": 100 * per_seed.max(axis=1).to_numpy(),
                         "seeds": per_seed.notna().sum(axis=1).to_numpy()}, index=cells)


def _cell(r) -> str:
    text = f"{r.success:.1f} [{r.lo:.1f}, {r.hi:.1f}]"
    if r.seeds > 1:
        text += f" (seeds {r.seed_min:.1f}-{r.seed_max:.1f})"
    return text


def paired(df: pd.DataFrame, sigma: float = 0.0) -> dict:
    """Alg1 against Bug2 at ``sigma``, paired by arena, on the first episode seed (at sigma 0 an
    episode does not depend on its seed: ``identical_seeds`` says whether the other seeds agree)."""
    z = df[df[AXIS] == sigma]
    keys = ["arena_seed", "seed"]
    per_seed = z.pivot_table(index=["arena_seed", "algorithm"], columns="seed", values="path_length")
    identical = bool(per_seed.nunique(axis=1).le(1).all())
    z = z[z["seed"] == z["seed"].min()]
    a = z[z["algorithm"] == "alg1"].set_index(keys)
    b = z[z["algorithm"] == "bug2"].set_index(keys)
    a, b = a.align(b, join="inner", axis=0)
    same_path = np.isclose(a["path_length"], b["path_length"], atol=1e-4)
    return {"pairs": len(a), "identical_seeds": identical, "alg1_fails_bug2_succeeds": int((~a["success"] & b["success"]).sum()),
            "bug2_fails_alg1_succeeds": int((a["success"] & ~b["success"]).sum()),
            "same_path": int(same_path.sum()),
            "arenas_alg1_only_fails": sorted({int(k[0]) for k in a.index[~a["success"] & b["success"]]}),
            "arenas_bug2_only_fails": sorted({int(k[0]) for k in a.index[a["success"] & ~b["success"]]})}


def tables(sweeps: dict[str, Path], resamples: int = 10_000) -> str:
    data = {name: _rows(folder) for name, folder in sweeps.items()}
    cells = {name: success_cells(df, resamples) for name, df in data.items()}
    names = list(sweeps)
    out = ["Success % at sigma 0 [95 % cluster-bootstrap interval over arenas]:", "",
           "| algorithm | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    for a in ALGORITHMS:
        row = [_cell(cells[n].loc[(a, 0.0)]) if (a, 0.0) in cells[n].index else "n/a" for n in names]
        out.append(f"| {a} | " + " | ".join(row) + " |")
    for n in names:
        c = cells[n]
        levels = sorted({lv for _, lv in c.index})
        out += ["", f"Drift, `{n}` ({sweeps[n]}): success % per sigma (m per tick) [95 %]"
                + ("; (seeds a-b): the range over episode seeds" if c["seeds"].max() > 1 else "") + ":", "",
                "| algorithm | " + " | ".join(f"{lv:g}" for lv in levels) + " |", "|---|" + "---|" * len(levels)]
        for a in ALGORITHMS:
            if (a, levels[0]) in c.index:
                out.append(f"| {a} | " + " | ".join(_cell(c.loc[(a, lv)]) for lv in levels) + " |")
    out += ["", ("Alg1 against Bug2 at sigma 0, paired by arena (first episode seed; *seeds equal*: whether the "
                 "other seeds' sigma-0 episodes are the same):"), "",
            ("| sweep | arenas | seeds equal | Alg1 fails, Bug2 succeeds | Bug2 fails, Alg1 succeeds | same path length | "
             "arenas (Alg1 only fails) | arenas (Bug2 only fails) |"), "|---|---|---|---|---|---|---|---|"]
    for n in names:
        p = paired(data[n])
        out.append(f"| {n} | {p['pairs']} | {'yes' if p['identical_seeds'] else 'no'} | {p['alg1_fails_bug2_succeeds']} | {p['bug2_fails_alg1_succeeds']} | "
                   f"{p['same_path']} | {', '.join(map(str, p['arenas_alg1_only_fails']))} | "
                   f"{', '.join(map(str, p['arenas_bug2_only_fails']))} |")
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweeps", nargs="+", help="NAME=DIR")
    ap.add_argument("--resamples", type=int, default=10_000)
    a = ap.parse_args(argv)
    sweeps = dict(s.split("=", 1) for s in a.sweeps)
    print(tables({k: Path(v) for k, v in sweeps.items()}, a.resamples))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
