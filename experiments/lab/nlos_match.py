"""The Gaussian distance noise of the same mean error as an NLOS model, over the study's arenas.

    python experiments/lab/nlos_match.py --arenas 50 --points 400 --nlos 0.1,0.25,0.1 0.1,0.5,0.25

Each NLOS model is ``sigma0,bias,sigma`` (``distance_sigma``, ``nlos_bias``, ``nlos_sigma``):
with ``k`` walls between the robot and the target its distance error is
``N(k bias, sigma0^2 + k sigma^2)`` (``bugjax._src.noise``). The wall count ``k`` is taken at
``--points`` positions per arena drawn uniformly over the free cells at least one cell from a
wall, with the arena's own target, counted by ``bugjax._src.physics.crossings.walls_crossed`` (the
rollout's count). The mean absolute error of the model is then the average over those positions
of the folded-normal mean ``E|N(mu, s^2)| = s sqrt(2/pi) exp(-mu^2 / 2 s^2) + mu (1 - 2 Phi(-mu / s))``,
and the matched Gaussian is ``N(0, sigma_g^2)`` with ``sigma_g sqrt(2/pi)`` equal to it. The
root-mean-square error (``sqrt(E[mu^2 + s^2])``) is printed beside it, with the wall-count
histogram. Uniform positions weigh every free place alike, not where the algorithms drive.
"""

from __future__ import annotations

import argparse

import numpy as np

from bugjax._src.report.nlos_level import matched_sigma, wall_counts
from envgen.generate import generate


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--arenas", type=int, default=50, help="arena seeds 0..N-1 (default 50)")
    ap.add_argument("--points", type=int, default=400, help="positions per arena (default 400)")
    ap.add_argument("--nlos", nargs="+", default=["0.1,0.25,0.1", "0.1,0.5,0.25", "0.1,1.0,0.5"],
                    help="models sigma0,bias,sigma (m)")
    args = ap.parse_args(argv)
    counts = wall_counts([generate(seed=s) for s in range(args.arenas)], args.points)
    hist = np.bincount(counts)
    print(f"{len(counts)} positions in {args.arenas} arenas; walls crossed: mean {counts.mean():.2f}, "
          "histogram " + ", ".join(f"{k}: {n / len(counts):.3f}" for k, n in enumerate(hist)))
    for model in args.nlos:
        sigma0, bias, sigma = (float(x) for x in model.split(","))
        mae, rms, sigma_g = matched_sigma(counts, sigma0, bias, sigma)
        print(f"sigma0 {sigma0:g} bias {bias:g} sigma {sigma:g}: mean abs error {mae:.3f} m, rms {rms:.3f} m "
              f"-> matched Gaussian distance_sigma {sigma_g:.3f} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
