"""Bug2 against Alg1 per timing variant: ``cd sweeps && python ../summ.py default delay1 period2``."""

from __future__ import annotations

import sys

import bugjax


def main(variants) -> None:
    rows = []
    for v in variants:
        e = bugjax.load_sweep(v).episodes
        for a, g in e.groupby("algorithm"):
            s = g[g.success]
            rows.append([v, a, len(g), f"{100 * g.success.mean():.1f}",
                         *(f"{x:.3f}" for x in (g.normalised_length_study.median(), g.normalised_length_bugjax.median(),
                                                s.normalised_length_study.median(), s.normalised_length_bugjax.median(),
                                                s.normalised_length_study.quantile(0.05)))])
        b, a1 = (e[e.algorithm == n].set_index("arena_index") for n in ("bug2", "alg1"))
        print(v, "alg1 fails where bug2 succeeds:", int((~a1.success & b.success).sum()), "reverse:",
              int((a1.success & ~b.success).sum()), "equal paths:", int(((a1.path_length - b.path_length).abs() < 1e-3).sum()),
              "of", len(a1))
    head = ["variant", "algorithm", "n", "success", "med_study", "med_bugjax", "med_study_succ", "med_bugjax_succ",
            "p5_study_succ"]
    print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
    for r in rows:
        print("| " + " | ".join(map(str, r)) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
