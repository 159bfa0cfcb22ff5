"""The Gaussian distance noise of the same mean absolute error as an NLOS model.

With ``k`` walls between the robot and the target the NLOS distance error is
``N(k bias, sigma0^2 + k sigma^2)`` (``bugjax._src.noise``). Its mean absolute error over a set of wall
counts is the average folded-normal mean ``E|N(mu, s^2)|``; the matched Gaussian ``N(0, sigma_g^2)``
has ``sigma_g sqrt(2/pi)`` equal to it. The counts come from uniform free positions of the arenas,
counted by the rollout's own ``crossings.walls_crossed``. The report and the lab script
``experiments/lab/nlos_match.py`` both use this.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from scipy import ndimage, stats

from bugjax._src.physics import crossings
from bugjax._src.physics import walls as W


def wall_counts(arenas, points: int, seed: int = 0) -> np.ndarray:
    """Walls crossed from ``points`` random free positions per arena to its target, all arenas."""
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
