"""Success and median normalised path length per algorithm for a set of sweeps of the same episodes.

    python experiments/study_code_summary.py DIR [--base NAME] [--csv FILE] [--md FILE]

DIR holds one sweep folder per variant (``bugjax sweep ... --out DIR/NAME``). For each variant and
algorithm: episodes, success %, the median normalised length over all episodes (failed runs
included, at their length when the time ran out, as the study's result files count them) and
over the successful ones, and how many arenas change outcome against the ``--base`` variant.
"""

from __future__ import annotations

import argparse
from pathlib import Path

ORDER = ("wf", "com", "com1", "bug2", "alg1", "alg2")


def summary(root: Path, base: str = "defaults"):
    """A pandas table, one row per (variant, algorithm)."""
    import pandas as pd

    frames = {d.name: pd.read_parquet(d / "episodes.parquet") for d in sorted(root.iterdir())
              if (d / "episodes.parquet").is_file() or any((d / "episodes.parquet").glob("*.parquet"))}
    ref = frames.get(base)
    rows = []
    for name, df in frames.items():
        for alg in ORDER:
            d = df[df.algorithm == alg]
            if d.empty:
                continue
            row = dict(variant=name, algorithm=alg, episodes=len(d), success=100 * d.success.mean(),
                       median_all=d.normalised_length.median(),
                       median_success=d[d.success].normalised_length.median())
            if ref is not None:
                r = ref[ref.algorithm == alg].set_index("arena_seed").success
                s = d.set_index("arena_seed").success.reindex(r.index)
                row["gained"] = int((s & ~r).sum())
                row["lost"] = int((~s & r).sum())
            rows.append(row)
    return pd.DataFrame(rows)


def markdown(table) -> str:
    """``table`` as a Markdown table (floats to 3 decimals; success to 1)."""
    cols = list(table.columns)
    fmt = lambda c, v: f"{v:.1f}" if c == "success" else f"{v:.3f}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(fmt(c, r[c]) for c in cols) + " |" for _, r in table.iterrows()]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir", type=Path)
    ap.add_argument("--base", default="defaults", help="variant the gained/lost counts compare with")
    ap.add_argument("--csv", type=Path)
    ap.add_argument("--md", type=Path)
    args = ap.parse_args(argv)
    table = summary(args.dir, args.base)
    text = table.to_string(index=False, float_format=lambda v: f"{v:.3f}")
    print(text)
    if args.csv:
        table.to_csv(args.csv, index=False, float_format="%.4f")
    if args.md:
        args.md.write_text(markdown(table))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
