"""The learned-vs-bugs comparison from a sweep folder: success per algorithm and noise point,
the issue's two targets, and replay commands for a few of the policy's failures.

    python experiments/lab/learned_summary.py out/learned_vs_bugs --checkpoint out/train/navigator/policy.npz

Targets (on the test arenas): at odometry sigma 0 the policy succeeds at least as often as I-Bug
and at sigma 0.2 more often than every bug, each judged at distance noise 0 (the noise-free
comparison of Butterworth et al.) and pooled over the distance-noise levels, with Wilson intervals. Failures are listed by arena and noise, each with the ``bugjax episode`` line
that replays it (the same episode: arena seed, episode seed and noise), for its plot and
transition log. Writes ``learned_summary.md`` into the folder.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
from statsmodels.stats.proportion import proportion_confint


def markdown(df: pd.DataFrame) -> str:
    """A DataFrame as a Markdown table (index as the first column)."""
    cols = [" / ".join(map(str, c)) if isinstance(c, tuple) else str(c) for c in df.columns]
    rows = ["| " + " | ".join([str(df.index.name or "")] + cols) + " |", "|" + "---|" * (len(cols) + 1)]
    rows += ["| " + " | ".join([str(i)] + [f"{v:g}" for v in r]) + " |" for i, r in zip(df.index, df.to_numpy())]
    return "\n".join(rows)


def _rate(t: pd.DataFrame) -> str:
    k, n = int(t.success.sum()), len(t)
    lo, hi = proportion_confint(k, n, method="wilson")
    return f"{100 * k / n:.1f} % ({k}/{n}, {100 * lo:.1f}-{100 * hi:.1f})"


def targets(t: pd.DataFrame) -> list:
    """The two targets, judged on the point estimates at each distance-noise level and pooled."""
    lines = []
    levels = [("distance noise 0", t.distance_sigma == 0.0), ("both distance-noise levels", t.distance_sigma >= 0.0)]
    for label, keep in levels:
        for sigma, rival in ((0.0, "ibug"), (0.2, None)):
            s = t[keep & (t.odometry_sigma == sigma)]
            rates = s.groupby("algorithm").success.mean()
            bugs = rates.drop(index="policy")
            best = rival or bugs.idxmax()
            ok = rates["policy"] >= bugs[best] if rival else rates["policy"] > bugs[best]
            lines.append(f"- sigma {sigma:g}, {label}: policy {_rate(s[s.algorithm == 'policy'])} vs "
                         f"{'I-Bug' if rival else 'best bug ' + best} {_rate(s[s.algorithm == best])}: "
                         f"{'met' if ok else 'NOT met'}")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweep", type=Path)
    ap.add_argument("--checkpoint", default="POLICY.npz", help="the policy's checkpoint, for the replay lines")
    ap.add_argument("--failures", type=int, default=8)
    args = ap.parse_args()
    t = pq.read_table(args.sweep / "episodes.parquet").to_pandas()
    table = (t.groupby(["algorithm", "odometry_sigma", "distance_sigma"]).success.mean().unstack([1, 2]) * 100).round(1)
    by_sigma = (t.groupby(["algorithm", "odometry_sigma"]).success.mean().unstack(1) * 100).round(1)
    lines = ["# Learned policy against the bugs", "", f"{len(t)} episodes, {t.arena_seed.nunique()} arenas", "",
             "## Success (%) by odometry sigma and distance noise", "", markdown(table), "",
             "## Success (%) by odometry sigma (both distance-noise levels)", "", markdown(by_sigma), ""]
    if "policy" in by_sigma.index and {0.0, 0.2} <= set(by_sigma.columns) and "ibug" in by_sigma.index:
        lines += ["## Targets (success, 95 % Wilson interval)", ""] + targets(t) + [""]
    if "policy" in by_sigma.index:
        fails = t[(t.algorithm == "policy") & ~t.success].sort_values(["odometry_sigma", "distance_sigma", "arena_seed"])
        lines += [f"## Policy failures: {len(fails)} (first {args.failures})", ""]
        for _, r in fails.head(args.failures).iterrows():
            lines.append(f"- arena {r.arena_seed}, sigma {r.odometry_sigma}, distance noise {r.distance_sigma}: "
                         f"final distance {r.final_distance:.2f} m, path {r.path_length:.1f} m; replay: "
                         f"`bugjax episode --seed {r.arena_seed} --episode-seed {r.seed} --algorithm policy --backend mjx --set "
                         f"policy.checkpoint={args.checkpoint} --odometry-sigma {r.odometry_sigma} --distance-sigma "
                         f"{r.distance_sigma} --time-limit 300 --out replay_{r.arena_seed}_{r.odometry_sigma}_"
                         f"{r.distance_sigma}`")
    text = "\n".join(lines) + "\n"
    (args.sweep / "learned_summary.md").write_text(text)
    print(text)


if __name__ == "__main__":
    pd.set_option("display.width", 200)
    main()
