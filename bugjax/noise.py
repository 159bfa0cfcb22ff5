"""The study's noise models (paper section 5, DESIGN.md section 5) and the per-tick key schedule.

All draws are per 10 Hz control tick (the ``paper`` FP model's: per second) and come from the
episode's own key:
``episode_key(arena_seed, episode_seed)`` = ``fold_in(PRNGKey(arena_seed), episode_seed)``, and tick
``t`` uses ``fold_in(episode_key, t)`` split into one key per consumer (``tick_keys``), so an
episode is reproducible from its two seeds alone and does not depend on the batch it ran in.

- Odometry (``heading``, the study code): the estimate integrates the tick's true displacement
  plus ``N(0, sigma)`` metres along the true heading (kept as truth + summed drift). ``isotropic``: plus 2-D ``N(0, sigma I)``
  (the paper's Eq. 2 as written). Heading is exact. At sigma = 0 the estimate equals the truth.
- Distance to target: ``N(d, sigma)`` each tick, ``d`` from the position estimate.
- Hit-point recognition: ``p_fp`` and ``p_fn`` are drawn by the controller
  (``bugjax.control``, through ``recognition_draws``), which knows when a hit or a
  wall-following tick happens. False negatives: one draw per obstacle encounter. False
  positives, by ``fp_model`` (``FP_MODELS``):
  ``tick`` (DESIGN.md, the default): a fresh draw every 10 Hz control tick; an FP while wall
  following reverses the direction like a recognised hit point, at most once per obstacle.
  ``paper`` (section 5.3's reading: "p(FP) = 0.005 ... 1-2 times during the runtime of 300 s"):
  one draw per second (control ticks 0, 10, 20, ... of the episode, whatever the mode; a draw
  outside wall following does nothing), so p_fp * 300 FPs are expected in 300 s, and every FP
  while wall following reverses the direction, not limited to once per obstacle (true
  recognitions keep that limit).
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp

from bugjax.errors import BugjaxError, lookup

ODOMETRY_MODELS: dict[str, int] = {"heading": 0, "isotropic": 1}
FP_MODELS: dict[str, int] = {"tick": 0, "paper": 1}
FP_PERIOD = 10  # control ticks between the paper model's FP draws: one per second at 10 Hz


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class NoiseParams:
    """Noise levels of one episode (each leaf a scalar, or shape (B,) for a batch).

    odo_sigma   odometry drift, metres per tick (study: 0, 0.05, 0.10, 0.15, 0.20)
    odo_model   ``ODOMETRY_MODELS`` id: 0 along the true heading (study), 1 isotropic
    p_fp        false-positive hit-point recognition, per draw (study: 0..0.025)
    p_fn        false-negative recognition, per obstacle encounter (study: 0..1)
    dist_sigma  distance-to-target noise, metres (study: 0..5)
    fp_model    ``FP_MODELS`` id: 0 a draw every wall-following tick, reversal once per
                obstacle (DESIGN.md); 1 a draw every second, every FP reverses (paper 5.3)
    """

    odo_sigma: jax.Array | float = 0.0
    odo_model: jax.Array | int = 0
    p_fp: jax.Array | float = 0.0
    p_fn: jax.Array | float = 0.0
    dist_sigma: jax.Array | float = 0.0
    fp_model: jax.Array | int = 0


def make_noise(
    odo_sigma=0.0, odo_model="heading", p_fp=0.0, p_fn=0.0, dist_sigma=0.0, fp_model="tick"
) -> NoiseParams:
    """Validated NoiseParams from Python numbers; bad values raise a one-line BugjaxError."""
    for name, value in (("odometry noise", odo_sigma), ("distance noise", dist_sigma)):
        if not (math.isfinite(value) and value >= 0):
            raise BugjaxError(f"{name} must be a finite number >= 0 (got {value}); pass e.g. 0.05")
    for name, value in (("false-positive rate", p_fp), ("false-negative rate", p_fn)):
        if not (0.0 <= value <= 1.0):
            raise BugjaxError(f"{name} must be a probability in [0, 1] (got {value})")
    model = lookup(ODOMETRY_MODELS, odo_model, "odometry model")
    fp = lookup(FP_MODELS, fp_model, "false-positive model")
    f32 = jnp.float32
    return NoiseParams(
        odo_sigma=jnp.asarray(odo_sigma, f32),
        odo_model=jnp.asarray(model, jnp.int32),
        p_fp=jnp.asarray(p_fp, f32),
        p_fn=jnp.asarray(p_fn, f32),
        dist_sigma=jnp.asarray(dist_sigma, f32),
        fp_model=jnp.asarray(fp, jnp.int32),
    )


def episode_key(arena_seed, episode_seed):
    """The episode's key: ``fold_in(PRNGKey(arena_seed), episode_seed)`` (works under vmap)."""
    return jax.random.fold_in(jax.random.PRNGKey(arena_seed), episode_seed)


def tick_keys(key, tick):
    """``(odometry, distance, controller)`` keys of tick ``tick``; each is used exactly once."""
    k_odo, k_dist, k_ctrl = jax.random.split(jax.random.fold_in(key, tick), 3)
    return k_odo, k_dist, k_ctrl


def odometry_drift(noise: NoiseParams, key, yaw):
    """This tick's odometry error (2,): ``N(0, sigma)`` along heading ``yaw``, or isotropic.

    The estimate is the true position plus the running sum of these drifts, which is the same
    as integrating each tick's true displacement plus the drift, and exact at sigma = 0.
    """
    k_along, k_iso = jax.random.split(key)
    along = noise.odo_sigma * jax.random.normal(k_along, dtype=jnp.float32)
    heading = jnp.stack([jnp.cos(yaw), jnp.sin(yaw)]).astype(jnp.float32)
    iso = noise.odo_sigma * jax.random.normal(k_iso, (2,), dtype=jnp.float32)
    return jnp.where(noise.odo_model == ODOMETRY_MODELS["isotropic"], iso, along * heading)


def measured_distance(noise: NoiseParams, key, est_xy, target_xy):
    """``N(d, dist_sigma)`` with ``d`` the distance from the position estimate to the target."""
    delta = target_xy - est_xy
    d = jnp.sqrt(delta @ delta)
    return d + noise.dist_sigma * jax.random.normal(key, dtype=d.dtype)


def recognition_draws(key, tick, p_fn, p_fp, fp_model):
    """``(false negative, false positive)`` draws (bools) of control tick ``tick`` from ``key``.

    The FN draw counts only where an encounter starts, the FP draw only while wall following
    (the controller decides). The ``paper`` FP model draws on every ``FP_PERIOD``-th tick only;
    both models split ``key`` the same way, so the ``tick`` model's draws are unchanged.
    """
    k_fn, k_fp = jax.random.split(key)
    fn = jax.random.uniform(k_fn) < p_fn
    scheduled = (fp_model != FP_MODELS["paper"]) | (tick % FP_PERIOD == 0)
    fp = (jax.random.uniform(k_fp) < p_fp) & scheduled
    return fn, fp
