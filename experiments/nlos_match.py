"""The Gaussian distance noise of the same mean error as an NLOS model, over the study's arenas.

    python -m experiments.nlos_match --arenas 50 --points 400 --nlos 0.1,0.25,0.1 0.1,0.5,0.25

Each NLOS model is ``sigma0,bias,sigma`` (``distance_sigma``, ``nlos_bias``, ``nlos_sigma``):
with ``k`` walls between the robot and the target its distance error is
``N(k bias, sigma0^2 + k sigma^2)`` (``bugjax.noise``). The wall count ``k`` is taken at
``--points`` positions per arena drawn uniformly over the free cells at least one cell from a
wall, with the arena's own target, counted by ``bugjax.physics.crossings.walls_crossed`` (the
rollout's count). The mean absolute error of the model is then the average over those positions
of the folded-normal mean ``E|N(mu, s^2)| = s sqrt(2/pi) exp(-mu^2 / 2 s^2) + mu (1 - 2 Phi(-mu / s))``,
and the matched Gaussian is ``N(0, sigma_g^2)`` with ``sigma_g sqrt(2/pi)`` equal to it. The
root-mean-square error (``sqrt(E[mu^2 + s^2])``) is printed beside it, with the wall-count
histogram. Uniform positions weigh every free place alike, not where the algorithms drive.
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy import ndimage, stats


def wall_counts(arenas, points: int, seed: int = 0) -> np.ndarray:
    """Walls crossed from ``points`` random free positions per arena to its target, all arenas."""
    import jax
    import jax.numpy as jnp

    from bugjax.physics import crossings
    from bugjax.physics import walls as W

    count = jax.jit(jax.vmap(crossings.walls_crossed, in_axes=(0, None, None, None, None)))
    rng = np.random.default_rng(seed)
    out = []
    for arena in arenas:
        free = ~ndimage.binary_dilation(arena.grid, iterations=1)
        rows, cols = np.nonzero(free)
        pick = rng.choice(len(rows), points)
        xy = np.asarray(arena.origin) + (np.stack([cols[pick], rows[pick]], 1) + rng.uniform(0, 1, (points, 2))) \
            * arena.resolution
        pos, size = W.pack(arena.walls, arena.wall_height, -(-len(arena.walls) // 64) * 64)
        out.append(np.asarray(count(jnp.asarray(xy, jnp.float32), jnp.asarray(arena.target, jnp.float32),
                                    pos, size, arena.wall_height / 2)))
    return np.concatenate(out)


def folded_mean(mu, s):
    """``E|X|`` for ``X ~ N(mu, s^2)`` (s > 0)."""
    mu, s = np.asarray(mu, float), np.asarray(s, float)
    return s * np.sqrt(2 / np.pi) * np.exp(-mu**2 / (2 * s**2)) + mu * (1 - 2 * stats.norm.cdf(-mu / s))


def matched_sigma(counts, sigma0: float, bias: float, sigma: float) -> tuple[float, float, float]:
    """``(mean absolute error, rms error, matched Gaussian sigma)`` of an NLOS model over ``counts``."""
    k = np.asarray(counts, float)
    mu = k * bias
    s = np.sqrt(np.maximum(sigma0**2 + k * sigma**2, 1e-12))
    mae = float(np.mean(folded_mean(mu, s)))
    rms = float(np.sqrt(np.mean(mu**2 + s**2)))
    return mae, rms, mae * np.sqrt(np.pi / 2)


def main(argv=None) -> int:
    from envgen.generate import generate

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
