"""Range-sensor noise and NLOS distance: draw statistics over many seeds, exactness at zero, the
key schedule beside the older draws, and the wall count against a brute-force segment-box test
on generated and hand-made arenas (both backends' wall representations)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax import noise as N
from bugjax import robot
from bugjax.errors import BugjaxError
from bugjax.physics import crossings
from bugjax.physics import walls as W

KEYS = jax.random.split(jax.random.PRNGKey(7), 4000)
RAYS = robot.N_RAYS


def readings(noise, ranges):
    """(len(KEYS), 22) noisy readings of the same true ``ranges``."""
    return np.asarray(jax.jit(jax.vmap(lambda k: N.noisy_ranges(noise, k, ranges)))(KEYS))


def binomial_ok(hits: int, n: int, p: float) -> bool:
    return abs(hits - n * p) < 4.5 * np.sqrt(n * p * (1 - p))


def test_zero_range_noise_is_exact():
    true = jnp.linspace(0.0, robot.RANGE_MAX, RAYS)
    np.testing.assert_array_equal(readings(N.make_noise(), true)[:50], np.broadcast_to(true, (50, RAYS)))
    assert float(N.nlos_error(N.make_noise(), KEYS[0], 4)) == 0.0


def test_gaussian_range_noise_mean_and_std_on_returns_only():
    sigma = 0.05
    true = jnp.where(jnp.arange(RAYS) < 11, 1.0, robot.RANGE_MAX)  # 11 returns, 11 rays seeing nothing
    r = readings(N.make_noise(range_sigma=sigma), true)
    ret = r[:, :11].ravel()
    assert abs(ret.mean() - 1.0) < 4 * sigma / np.sqrt(ret.size)
    assert abs(ret.std() / sigma - 1) < 4 / np.sqrt(2 * ret.size)
    assert np.all(r[:, 11:] == robot.RANGE_MAX)  # no return stays "no return"
    near_max = readings(N.make_noise(range_sigma=0.5), jnp.full(RAYS, 1.9))
    assert near_max.min() >= 0.0 and near_max.max() == robot.RANGE_MAX  # clipped to the sensor's range


def test_dropout_rate_is_binomial_and_reads_max_range():
    p = 0.1
    r = readings(N.make_noise(p_dropout=p), jnp.full(RAYS, 0.8))
    dropped = r == robot.RANGE_MAX
    assert np.all(r[~dropped] == np.float32(0.8))
    assert binomial_ok(int(dropped.sum()), dropped.size, p)
    per_ray = dropped.mean(axis=0)  # independent per ray: every ray near p
    assert np.all(np.abs(per_ray - p) < 4.5 * np.sqrt(p * (1 - p) / len(KEYS)))


def test_spurious_returns_are_short_and_uniform():
    p, true = 0.2, 1.5
    r = readings(N.make_noise(p_spurious=p), jnp.full(RAYS, true))
    short = r < np.float32(true)
    assert binomial_ok(int(short.sum()), short.size, p)
    s = r[short]
    assert s.min() >= 0.0
    assert abs(s.mean() - true / 2) < 4 * true / np.sqrt(12 * s.size)  # uniform on [0, true)
    assert abs(np.mean(s < true / 4) - 0.25) < 0.03


def test_dropout_wins_over_a_spurious_return():
    r = readings(N.make_noise(p_dropout=1.0, p_spurious=1.0, range_sigma=0.1), jnp.full(RAYS, 1.0))
    assert np.all(r == robot.RANGE_MAX)


def test_nlos_error_mean_and_variance_grow_per_wall():
    bias, sigma = 0.4, 0.3
    noise = N.make_noise(nlos_bias=bias, nlos_sigma=sigma)
    for walls in (1, 3):
        e = np.asarray(jax.vmap(lambda k: N.nlos_error(noise, k, walls))(KEYS))
        sd = sigma * np.sqrt(walls)
        assert abs(e.mean() - walls * bias) < 4 * sd / np.sqrt(len(e))
        assert abs(e.std() / sd - 1) < 4 / np.sqrt(2 * len(e))


def test_sensor_keys_are_fresh_and_leave_the_tick_keys_alone():
    key = N.episode_key(3, 9)
    old = np.asarray(jax.vmap(lambda t: jnp.stack(N.tick_keys(key, t)))(jnp.arange(200))).reshape(-1, 2)
    new = np.asarray(jax.vmap(lambda t: jnp.stack(N.sensor_keys(key, t)))(jnp.arange(200))).reshape(-1, 2)
    both = {tuple(k) for k in old} | {tuple(k) for k in new}
    assert len(both) == len(old) + len(new)  # 200 ticks x 5 consumers, all distinct


@pytest.mark.parametrize("kwargs, match", [
    (dict(range_sigma=-0.1), "range noise must be in"),
    (dict(range_sigma=5.0), "range noise must be in"),
    (dict(p_dropout=1.2), "range dropout rate"),
    (dict(p_spurious=-0.1), "spurious return rate"),
    (dict(nlos_bias=float("nan")), "NLOS bias per wall"),
    (dict(nlos_sigma=20.0), "NLOS noise per wall"),
    (dict(alias_scale=0.0), "aliasing scale"),
])
def test_bad_sensor_noise_is_a_one_line_error(kwargs, match):
    with pytest.raises(BugjaxError, match=match) as info:
        N.make_noise(**kwargs)
    assert "\n" not in str(info.value)


# --- the NLOS wall count -------------------------------------------------------------------------

def brute_count(walls, a, b) -> int:
    """Boxes (cx, cy, hx, hy) whose interior the segment a-b passes through (Liang-Barsky clip)."""
    count = 0
    d = b - a
    for cx, cy, hx, hy in walls:
        lo, hi = 0.0, 1.0
        for p, q in ((-d[0], a[0] - (cx - hx)), (d[0], (cx + hx) - a[0]),
                     (-d[1], a[1] - (cy - hy)), (d[1], (cy + hy) - a[1])):
            if p == 0:
                if q < 0:
                    lo, hi = 1.0, 0.0
            elif p < 0:
                lo = max(lo, q / p)
            else:
                hi = min(hi, q / p)
        count += hi - lo > 1e-9
    return count


_count = jax.jit(jax.vmap(crossings.walls_crossed, in_axes=(0, None, None, None, None)))


def free_points(arena, n, rng):
    """``n`` random points in free cells of ``arena``, away from walls by one cell."""
    from scipy import ndimage

    free = ~ndimage.binary_dilation(arena.grid, iterations=1)
    rows, cols = np.nonzero(free)
    pick = rng.choice(len(rows), n)
    cell = np.stack([cols[pick], rows[pick]], axis=1) + rng.uniform(0, 1, (n, 2))
    return np.asarray(arena.origin) + cell * arena.resolution


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_wall_count_matches_brute_force_on_generated_arenas(seed):
    from envgen.generate import generate

    arena = generate(seed=seed)
    rng = np.random.default_rng(seed)
    xy = free_points(arena, 300, rng)
    pos, size = W.pack(arena.walls, arena.wall_height, len(arena.walls) + 5)  # with parked slots
    got = np.asarray(_count(jnp.asarray(xy, jnp.float32), jnp.asarray(arena.target, jnp.float32),
                            pos, size, 0.05))
    want = np.array([brute_count(arena.walls, p, np.asarray(arena.target)) for p in xy])
    assert np.mean(got == want) > 0.99, np.flatnonzero(got != want)  # float32 vs float64 at grazing hits
    assert want.max() >= 2  # the arenas have segments through several walls


def test_wall_count_on_a_hand_made_arena_and_the_mjx_slots():
    from envgen.arena import from_boxes
    from bugjax.physics import mjx_backend as P

    walls = [[0, 6.95, 7, 0.05], [0, -6.95, 7, 0.05], [6.95, 0, 0.05, 7], [-6.95, 0, 0.05, 7],
             [-2, 0, 0.1, 3], [2, 0, 0.1, 3], [5.5, 0, 0.1, 3]]
    arena = from_boxes(walls, [-5.0, 0.0], [4.0, 0.0])
    model = P.build([arena])
    height = model.ray_pos[0, 2]
    count = lambda a, b: int(crossings.walls_crossed(jnp.array(a), jnp.array(b), model.wall_pos[0],  # noqa: E731
                                                     model.wall_size[0], height))
    assert count([-5.0, 0.0], [4.0, 0.0]) == 2  # the two walls between; not the one past the target
    assert count([-5.0, 0.0], [-4.0, 0.0]) == 0  # line of sight
    assert count([-5.0, 4.0], [4.0, 4.0]) == 0  # passes above the walls' ends
    assert count([4.0, 0.0], [4.0, 0.0]) == 0  # at the target
    assert count([0.0, 0.0], [6.5, 0.0]) == 2


@pytest.mark.slow
def test_mujoco_episode_distance_carries_the_bias_of_each_wall_crossed():
    from envgen.generate import generate
    from bugjax.rollout.mujoco import run_episode

    arena = generate(seed=1)
    bias = 0.7
    r = run_episode(arena, "com", noise=N.make_noise(nlos_bias=bias), episode_seed=0, ticks=300)
    xy = np.asarray(r.records.pose)[:, :2]
    excess = np.asarray(r.records.distance) - np.hypot(*(np.asarray(arena.target) - xy).T)
    want = np.array([brute_count(arena.walls, p, np.asarray(arena.target)) for p in xy]) * bias
    assert np.mean(np.abs(excess - want) < 1e-3) > 0.99
    assert want.max() > 0
