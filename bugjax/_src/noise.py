"""The study's noise models (paper section 5, DESIGN.md section 5) and the per-tick key schedule.

All draws are per 10 Hz control tick (the ``paper`` FP model's: per second) and come from the
episode's own key:
``episode_key(arena_seed, episode_seed)`` = ``fold_in(PRNGKey(arena_seed), episode_seed)``, and tick
``t`` uses ``fold_in(episode_key, t)`` split into one key per consumer (``tick_keys``), so an
episode is reproducible from its two seeds alone and does not depend on the batch it ran in.

- Odometry (``heading``, the study code): the estimate integrates the tick's true displacement
  plus ``N(0, sigma)`` metres along the true heading (kept as truth + summed drift). ``isotropic``: plus 2-D ``N(0, sigma I)``
  (the paper's Eq. 2 as written). Heading is exact. At sigma = 0 the estimate equals the truth.
- Odometry (``encoders``, the wheeled robot): dead reckoning from the wheel joints' angles, read
  through encoders of ``encoder_ticks`` per revolution (0: exact angles), with the robot's
  *believed* geometry (``believed_geometry``), the UMBmark split of systematic errors: the right
  wheel believed ``1 + wheel_radius_mismatch / 2`` and the left ``1 - wheel_radius_mismatch / 2`` times the
  true radius (mean radius right), the half base ``1 + wheel_base_error`` times the true one; plus
  per-episode calibration errors ``N(0, calibration_sigma)`` (fractions) on each of the three,
  drawn from ``fold_in(episode key, CALIBRATION_TAG)``. Slip is not modelled here: it is the
  physics' (the floor friction ``floor_friction`` and the accelerations), so the estimate drifts
  where the wheels slide. The estimated heading drifts too, and the controller sees it.
- Distance to target: ``N(d, sigma)`` each tick, ``d`` from the position estimate. NLOS
  (UWB-like radio ranging): each wall that the true robot-target segment crosses (a solid stretch
  of the segment through the union of the arena's boxes and pillars, so touching or overlapping
  boxes are one wall) adds a positive bias ``nlos_bias`` and the variance ``nlos_sigma ** 2`` (its
  own draw), so ``k`` walls add ``N(k nlos_bias, k nlos_sigma ** 2)`` (``nlos_error``; the count
  is the physics backend's, ``bugjax._src.physics.crossings``).
- Range sensor (``noisy_ranges``): each ray that returns (reads below ``RANGE_MAX``) gets
  ``N(0, range_sigma)``, clipped to [0, RANGE_MAX]; independently per ray and tick a spurious short
  return (probability ``range_spurious``) reads uniform in [0, true reading), and a dropout
  (``range_dropout``, it wins over both) reads ``RANGE_MAX``, the sensor's "no return".
- Beacon intensity at the target (I-Bug's sensor, ``measured_intensity``): ``beacon_intensity``
  of ``N(d, sigma)`` with ``d`` the *true* distance (a beacon's signal does not depend on the
  odometry) and the distance noise's sigma, drawn from its own stream
  (``intensity_key``), so the other draws are those they always were.
- Hit-point recognition: ``p_fp`` and ``p_fn`` are drawn by the controller
  (``bugjax._src.control``, through ``recognition_draws``), which knows when a hit or a
  wall-following tick happens. False negatives: one draw per obstacle encounter. False
  positives, by ``fp_model`` (``FP_MODELS``):
  ``tick`` (DESIGN.md, the default): a fresh draw every 10 Hz control tick; an FP while wall
  following reverses the direction like a recognised hit point, at most once per obstacle.
  ``paper`` (section 5.3's reading: "p(FP) = 0.005 ... 1-2 times during the runtime of 300 s"):
  one draw per second (control ticks 0, 10, 20, ... of the episode, whatever the mode; a draw
  outside wall following does nothing), so p_fp * 300 FPs are expected in 300 s, and every FP
  while wall following reverses the direction, not limited to once per obstacle (true
  recognitions keep that limit).
  ``aliasing`` (perceptual aliasing, paper section 6.2): as ``tick``, but this tick's draw has
  probability ``p_fp * s``, ``s`` the highest similarity between the current 22 ranges and the
  range signature stored with a hit point, ``exp(-rms difference / alias_scale)``
  (``bugjax._src.control.hitpoints.similarity``): places that look like a stored hit point are taken
  for it, straight featureless walls most of all.

The range, NLOS and any later sensor draws come from ``sensor_keys``, a fold of the tick's key
with ``SENSOR_TAG``, so the odometry, distance and controller draws are the same as without them.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp

from bugjax._src import limits, robot
from bugjax._src.errors import BugjaxError, lookup

ODOMETRY_MODELS: dict[str, int] = {"heading": 0, "isotropic": 1, "encoders": 2}
FP_MODELS: dict[str, int] = {"tick": 0, "paper": 1, "aliasing": 2}
FP_PERIOD = 10  # control ticks between the paper model's FP draws: one per second at 10 Hz
CALIBRATION_TAG = 0x7FFFFFFF  # fold_in tag of the per-episode calibration draw (no tick reaches it)
INTENSITY_TAG = 0x7FFFFFFE  # fold_in tag of the beacon intensity's stream (no tick reaches it)
SENSOR_TAG = 0x53454E53  # fold_in tag, on a tick's key, of the range-noise and NLOS draws


@jax.tree_util.register_dataclass
@dataclasses.dataclass(frozen=True)
class NoiseParams:
    """Noise levels of one episode (each leaf a scalar, or shape (B,) for a batch).

    The field names are the noise's one set of names: ``NoisePoint``'s, the TOML ``[noise]`` keys,
    the Parquet columns and the ``bugjax episode`` flags (``--odometry-sigma``) all use them;
    ``FIELD_DOCS`` says what each is. The models are ids here (``ODOMETRY_MODELS``, ``FP_MODELS``),
    names in ``NoisePoint``.
    """

    odometry_sigma: jax.Array | float = 0.0
    odometry_model: jax.Array | int = 0
    p_fp: jax.Array | float = 0.0
    p_fn: jax.Array | float = 0.0
    distance_sigma: jax.Array | float = 0.0
    fp_model: jax.Array | int = 0
    wheel_radius_mismatch: jax.Array | float = 0.0
    wheel_base_error: jax.Array | float = 0.0
    encoder_ticks: jax.Array | int = 0
    calibration_sigma: jax.Array | float = 0.0
    floor_friction: jax.Array | float = 1.0
    range_sigma: jax.Array | float = 0.0
    range_dropout: jax.Array | float = 0.0
    range_spurious: jax.Array | float = 0.0
    nlos_bias: jax.Array | float = 0.0
    nlos_sigma: jax.Array | float = 0.0
    alias_scale: jax.Array | float = 0.1


# One line per NoiseParams field: its meaning (the CLI's help and the docs read these).
FIELD_DOCS: dict[str, str] = {
    "odometry_sigma": "odometry drift, metres per tick (study: 0, 0.05, 0.10, 0.15, 0.20)",
    "odometry_model": "odometry model: heading (drift along the true heading, study), isotropic, encoders",
    "p_fp": "false-positive hit-point recognition, per draw (study: 0..0.025)",
    "p_fn": "false-negative recognition, per obstacle encounter (study: 0..1)",
    "distance_sigma": "distance-to-target noise, metres (study: 0..5)",
    "fp_model": "false-positive model: tick (DESIGN.md), paper (one draw per second), aliasing",
    "wheel_radius_mismatch": "believed right minus left wheel radius over the true radius (encoders)",
    "wheel_base_error": "believed over true half base, minus 1 (encoders)",
    "encoder_ticks": "encoder ticks per wheel revolution, 0 = exact angles (encoders)",
    "calibration_sigma": "per-episode N(0, sigma) on each believed radius and the base (encoders)",
    "floor_friction": "the floor's sliding friction coefficient (wheeled robot's physics)",
    "range_sigma": "per-ray Gaussian range noise on returns, metres",
    "range_dropout": "per ray and tick: no return (reads RANGE_MAX)",
    "range_spurious": "per ray and tick: a spurious short return, uniform in [0, true reading)",
    "nlos_bias": "distance bias per wall crossed by the robot-target segment, metres",
    "nlos_sigma": "extra distance noise per wall crossed: variance nlos_sigma ** 2 each, metres",
    "alias_scale": "aliasing FP model: rms range difference (m) at which the similarity is 1/e",
}

# dtype of each NoiseParams leaf (model ids and tick counts are integers)
DTYPES = {"odometry_model": jnp.int32, "fp_model": jnp.int32, "encoder_ticks": jnp.int32}


def make_noise(
    odometry_sigma=0.0, odometry_model="heading", p_fp=0.0, p_fn=0.0, distance_sigma=0.0, fp_model="tick",
    wheel_radius_mismatch=0.0, wheel_base_error=0.0, encoder_ticks=0, calibration_sigma=0.0, floor_friction=1.0,
    range_sigma=0.0, range_dropout=0.0, range_spurious=0.0, nlos_bias=0.0, nlos_sigma=0.0, alias_scale=0.1,
) -> NoiseParams:
    """Validated NoiseParams from Python numbers; bad values raise a one-line BugjaxError."""
    for name, value, hi in (("range noise", range_sigma, limits.MAX_RANGE_SIGMA),
                            ("NLOS bias per wall", nlos_bias, limits.MAX_NLOS),
                            ("NLOS noise per wall", nlos_sigma, limits.MAX_NLOS)):
        if not (math.isfinite(value) and 0 <= value <= hi):
            raise BugjaxError(f"{name} must be in [0, {hi:g}] m (got {value}); pass e.g. 0.05")
    if not (math.isfinite(alias_scale) and 1e-3 <= alias_scale <= limits.MAX_ALIAS_SCALE):
        raise BugjaxError(f"aliasing scale must be in [0.001, {limits.MAX_ALIAS_SCALE:g}] m of rms range difference "
                          f"(got {alias_scale}); pass e.g. 0.1")
    for name, value, lo in (("wheel radius mismatch", wheel_radius_mismatch, -0.5), ("base error", wheel_base_error, -0.5)):
        if not (math.isfinite(value) and lo < value < 0.5):
            raise BugjaxError(f"{name} must be a fraction in (-0.5, 0.5) (got {value}); pass e.g. 0.01 for 1 %")
    if not (math.isfinite(calibration_sigma) and 0 <= calibration_sigma < 0.2):
        raise BugjaxError(f"calibration sigma must be a fraction in [0, 0.2) (got {calibration_sigma})")
    if isinstance(encoder_ticks, bool) or int(encoder_ticks) != encoder_ticks or encoder_ticks < 0:
        raise BugjaxError(f"encoder ticks per revolution must be an integer >= 0 (got {encoder_ticks}); 0 = exact")
    if not (math.isfinite(floor_friction) and 0.01 <= floor_friction <= 10):
        raise BugjaxError(f"floor friction must be in [0.01, 10] (got {floor_friction}); pass e.g. 0.5")
    for name, value, hi, unit in (("odometry noise", odometry_sigma, limits.MAX_ODOMETRY_SIGMA, "m per tick"),
                                  ("distance noise", distance_sigma, limits.MAX_DISTANCE_SIGMA, "m")):
        if not (math.isfinite(value) and 0 <= value <= hi):
            raise BugjaxError(f"{name} must be in [0, {hi:g}] {unit} (got {value}); pass e.g. 0.05")
    for name, value in (("false-positive rate", p_fp), ("false-negative rate", p_fn),
                        ("range dropout rate", range_dropout), ("spurious return rate", range_spurious)):
        if not (0.0 <= value <= 1.0):
            raise BugjaxError(f"{name} must be a probability in [0, 1] (got {value})")
    model = lookup(ODOMETRY_MODELS, odometry_model, "odometry model")
    fp = lookup(FP_MODELS, fp_model, "false-positive model")
    f32 = jnp.float32
    return NoiseParams(
        odometry_sigma=jnp.asarray(odometry_sigma, f32),
        odometry_model=jnp.asarray(model, jnp.int32),
        p_fp=jnp.asarray(p_fp, f32),
        p_fn=jnp.asarray(p_fn, f32),
        distance_sigma=jnp.asarray(distance_sigma, f32),
        fp_model=jnp.asarray(fp, jnp.int32),
        wheel_radius_mismatch=jnp.asarray(wheel_radius_mismatch, f32),
        wheel_base_error=jnp.asarray(wheel_base_error, f32),
        encoder_ticks=jnp.asarray(int(encoder_ticks), jnp.int32),
        calibration_sigma=jnp.asarray(calibration_sigma, f32),
        floor_friction=jnp.asarray(floor_friction, f32),
        range_sigma=jnp.asarray(range_sigma, f32),
        range_dropout=jnp.asarray(range_dropout, f32),
        range_spurious=jnp.asarray(range_spurious, f32),
        nlos_bias=jnp.asarray(nlos_bias, f32),
        nlos_sigma=jnp.asarray(nlos_sigma, f32),
        alias_scale=jnp.asarray(alias_scale, f32),
    )


def episode_key(arena_seed, episode_seed):
    """The episode's key: ``fold_in(PRNGKey(arena_seed), episode_seed)`` (works under vmap)."""
    return jax.random.fold_in(jax.random.PRNGKey(arena_seed), episode_seed)


def tick_keys(key, tick):
    """``(odometry, distance, controller)`` keys of tick ``tick``; each is used exactly once."""
    k_odo, k_dist, k_ctrl = jax.random.split(jax.random.fold_in(key, tick), 3)
    return k_odo, k_dist, k_ctrl


def sensor_keys(key, tick):
    """``(range noise, NLOS)`` keys of tick ``tick``: from the tick's key folded with
    ``SENSOR_TAG``, so ``tick_keys``' three draws stay as they were."""
    k_range, k_nlos = jax.random.split(jax.random.fold_in(jax.random.fold_in(key, tick), SENSOR_TAG))
    return k_range, k_nlos


def noisy_ranges(noise: NoiseParams, key, ranges):
    """The 22 readings as the noisy sensor gives them (see the module docstring); exact at zero noise."""
    ranges = jnp.asarray(ranges, jnp.float32)
    k_gauss, k_drop, k_spur, k_len = jax.random.split(key, 4)
    shape = ranges.shape
    returned = ranges < robot.RANGE_MAX
    gauss = jnp.clip(ranges + noise.range_sigma * jax.random.normal(k_gauss, shape, jnp.float32), 0.0, robot.RANGE_MAX)
    out = jnp.where(returned, gauss, ranges)
    spurious = jax.random.uniform(k_spur, shape) < noise.range_spurious
    out = jnp.where(spurious, jax.random.uniform(k_len, shape) * ranges, out)
    dropped = jax.random.uniform(k_drop, shape) < noise.range_dropout
    return jnp.where(dropped, jnp.float32(robot.RANGE_MAX), out)


def nlos_error(noise: NoiseParams, key, walls):
    """Distance error of ``walls`` crossed walls: ``N(walls nlos_bias, walls nlos_sigma ** 2)``
    (each wall its own bias and variance); exactly 0 at zero walls."""
    walls = jnp.asarray(walls, jnp.float32)
    z = jax.random.normal(key, dtype=jnp.float32)
    return walls * noise.nlos_bias + jnp.sqrt(walls) * noise.nlos_sigma * z


def odometry_drift(noise: NoiseParams, key, yaw):
    """This tick's odometry error (2,): ``N(0, sigma)`` along heading ``yaw``, or isotropic.

    The estimate is the true position plus the running sum of these drifts, which is the same
    as integrating each tick's true displacement plus the drift, and exact at sigma = 0.
    """
    k_along, k_iso = jax.random.split(key)
    along = noise.odometry_sigma * jax.random.normal(k_along, dtype=jnp.float32)
    heading = jnp.stack([jnp.cos(yaw), jnp.sin(yaw)]).astype(jnp.float32)
    iso = noise.odometry_sigma * jax.random.normal(k_iso, (2,), dtype=jnp.float32)
    return jnp.where(noise.odometry_model == ODOMETRY_MODELS["isotropic"], iso, along * heading)


def measured_distance(noise: NoiseParams, key, est_xy, target_xy):
    """``N(d, distance_sigma)`` with ``d`` the distance from the position estimate to the target."""
    delta = target_xy - est_xy
    d = jnp.sqrt(delta @ delta)
    return d + noise.distance_sigma * jax.random.normal(key, dtype=d.dtype)


def beacon_intensity(d):
    """Beacon intensity at distance ``d`` (m): ``1 / (1 + d^2)``, 1 at the beacon, falling off
    monotonically (a free-space inverse-square law kept finite at the source)."""
    d = jnp.maximum(d, 0.0)
    return 1.0 / (1.0 + d * d)


def intensity_key(key, tick):
    """The beacon intensity's key of tick ``tick``: a stream of its own, folded from the episode
    key with ``INTENSITY_TAG``, so adding it left ``tick_keys`` and every earlier draw unchanged."""
    return jax.random.fold_in(jax.random.fold_in(key, INTENSITY_TAG), tick)


def measured_intensity(noise: NoiseParams, key, true_xy, target_xy):
    """The beacon intensity read at the true position: ``beacon_intensity`` of
    ``N(d, distance_sigma)``, ``d`` the true distance (noise as the distance model's, clamped at 0)."""
    delta = target_xy - true_xy
    d = jnp.sqrt(delta @ delta)
    return beacon_intensity(d + noise.distance_sigma * jax.random.normal(key, dtype=d.dtype))


def recognition_draws(key, tick, p_fn, p_fp, fp_model):
    """``(false negative, false positive)`` draws (bools) of control tick ``tick`` from ``key``.

    The FN draw counts only where an encounter starts, the FP draw only while wall following
    (the controller decides). The ``paper`` FP model draws on every ``FP_PERIOD``-th tick only;
    all models split ``key`` the same way, so the ``tick`` model's draws are unchanged (the
    ``aliasing`` model passes its scaled ``p_fp``).
    """
    k_fn, k_fp = jax.random.split(key)
    fn = jax.random.uniform(k_fn) < p_fn
    scheduled = (fp_model != FP_MODELS["paper"]) | (tick % FP_PERIOD == 0)
    fp = (jax.random.uniform(k_fp) < p_fp) & scheduled
    return fn, fp


def believed_geometry(noise: NoiseParams, key):
    """``(left radius, right radius, half base)`` the robot believes it has, metres: the
    systematic errors plus this episode's calibration draw (same every tick: ``key`` is the
    episode key, folded with ``CALIBRATION_TAG``)."""
    e = noise.calibration_sigma * jax.random.normal(jax.random.fold_in(key, CALIBRATION_TAG), (3,), jnp.float32)
    r_left = robot.WHEEL_RADIUS * (1.0 - noise.wheel_radius_mismatch / 2 + e[0])
    r_right = robot.WHEEL_RADIUS * (1.0 + noise.wheel_radius_mismatch / 2 + e[1])
    base = robot.HALF_WHEEL_BASE * (1.0 + noise.wheel_base_error + e[2])
    return r_left, r_right, base


def encoder_angles(noise: NoiseParams, angles):
    """Wheel angles (2,) as the encoders count them: whole ticks of ``2 pi / encoder_ticks``
    (floored, as a counter does), or exact at ``encoder_ticks = 0``."""
    angles = jnp.asarray(angles, jnp.float32)
    step = 2 * jnp.pi / jnp.maximum(noise.encoder_ticks, 1).astype(jnp.float32)
    return jnp.where(noise.encoder_ticks > 0, jnp.floor(angles / step) * step, angles)


def dead_reckon(pose, d_angles, geometry):
    """Pose estimate (3,) after the wheels turned by ``d_angles`` (2,) (left, right), rad, with
    the believed ``geometry`` (``believed_geometry``): arc length and turn from the wheels,
    advanced along the mean heading of the step (exact for a constant-curvature step to second order)."""
    r_left, r_right, base = geometry
    s_left, s_right = r_left * d_angles[0], r_right * d_angles[1]
    ds = (s_left + s_right) / 2
    dyaw = (s_right - s_left) / (2 * base)
    mid = pose[2] + dyaw / 2
    return pose + jnp.stack([ds * jnp.cos(mid), ds * jnp.sin(mid), dyaw])
