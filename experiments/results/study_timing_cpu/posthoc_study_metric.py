"""The study metric estimated on a fig11 sweep written before it existed (its tables lack
path_outside and closest): path + final distance over the study A* (exact for a straight approach
to a success; for a failure the final distance stands for the closest approach, an upper bound).

    python experiments/results/study_timing_cpu/posthoc_study_metric.py SWEEP_FOLDER
"""

from __future__ import annotations

import sys

import numpy as np

from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import storage, toml_config


def main(root: str) -> None:
    df = storage.read_episodes(root)
    built = arena_io.arenas(toml_config.load("experiments/fig11_odometry.toml"), workers=1)
    padded = df.groupby("arena_index")["optimal_length"].first()
    regenerated = np.array([a.optimal_length for a in built])
    print("arena check: max |padded optimum - table|", float(np.max(np.abs(regenerated[padded.index] - padded))))
    ref = np.array([a.study_optimal_length for a in built])
    df["study_nl"] = (df["path_length"] + df["final_distance"]) / ref[df["arena_index"].to_numpy()]
    print("| algorithm | median bugjax | median study | median succ bugjax | median succ study "
          "| min succ bugjax | min succ study | p5 succ study |")
    print("|---|---|---|---|---|---|---|---|")
    for a, g in df[df.odometry_sigma == 0.0].groupby("algorithm", sort=False):
        s = g[g.success]
        cells = (g.normalised_length.median(), g.study_nl.median(), s.normalised_length.median(), s.study_nl.median(),
                 s.normalised_length.min(), s.study_nl.min(), s.study_nl.quantile(0.05))
        print(f"| {a} | " + " | ".join(f"{c:.3f}" for c in cells) + " |")


if __name__ == "__main__":
    main(sys.argv[1])
