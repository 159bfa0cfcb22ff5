"""Range-sensor noise and NLOS distance: draw statistics over many seeds, exactness at zero, the
key schedule beside the older draws, and the wall count (solid stretches of the robot-target
segment through the union of the shapes) against a brute-force dense sampling of the segment on
generated and hand-made arenas (junctions, pillars, parked slots; both backends' slots)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax._src import noise as N
from bugjax._src import robot
from bugjax._src.errors import BugjaxError
from bugjax._src.physics import crossings
from bugjax._src.physics import walls as W
from bugjax._src.physics.model import PARK_Z

KEYS = jax.random.split(jax.random.PRNGKey(7), 4000)
RAYS = robot.N_RAYS


_READ = jax.jit(jax.vmap(N.noisy_ranges, in_axes=(None, 0, None)))  # one program: noise and ranges are arguments


def readings(noise, ranges):
    """(len(KEYS), 22) noisy readings of the same true ``ranges``."""
    return np.asarray(_READ(noise, KEYS, jnp.asarray(ranges, jnp.float32)))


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
    r = readings(N.make_noise(range_dropout=p), jnp.full(RAYS, 0.8))
    dropped = r == robot.RANGE_MAX
    assert np.all(r[~dropped] == np.float32(0.8))
    assert binomial_ok(int(dropped.sum()), dropped.size, p)
    per_ray = dropped.mean(axis=0)  # independent per ray: every ray near p
    assert np.all(np.abs(per_ray - p) < 4.5 * np.sqrt(p * (1 - p) / len(KEYS)))


def test_spurious_returns_are_short_and_uniform():
    p, true = 0.2, 1.5
    r = readings(N.make_noise(range_spurious=p), jnp.full(RAYS, true))
    short = r < np.float32(true)
    assert binomial_ok(int(short.sum()), short.size, p)
    s = r[short]
    assert s.min() >= 0.0
    assert abs(s.mean() - true / 2) < 4 * true / np.sqrt(12 * s.size)  # uniform on [0, true)
    assert abs(np.mean(s < true / 4) - 0.25) < 0.03


def test_dropout_wins_over_a_spurious_return():
    r = readings(N.make_noise(range_dropout=1.0, range_spurious=1.0, range_sigma=0.1), jnp.full(RAYS, 1.0))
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
    (dict(range_dropout=1.2), "range dropout rate"),
    (dict(range_spurious=-0.1), "spurious return rate"),
    (dict(nlos_bias=float("nan")), "NLOS bias per wall"),
    (dict(nlos_sigma=20.0), "NLOS noise per wall"),
    (dict(alias_scale=0.0), "aliasing scale"),
])
def test_bad_sensor_noise_is_a_one_line_error(kwargs, match):
    with pytest.raises(BugjaxError, match=match) as info:
        N.make_noise(**kwargs)
    assert "\n" not in str(info.value)


# --- the NLOS wall count -------------------------------------------------------------------------

def brute_count(a, b, walls, obstacles=(), pillars=(), step=1e-3) -> int:
    """Walls crossed from ``a`` to ``b``: points every ``step`` m along the segment tested against
    the union of the boxes (cx, cy, hx, hy), turned boxes (cx, cy, hx, hy, yaw) and pillars
    (cx, cy, r), counting the steps from outside to inside (outside before ``a``)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = max(1, int(np.ceil(np.hypot(*(b - a)) / step)))
    xy = a + (np.arange(n + 1) / n)[:, None] * (b - a)  # (n + 1, 2), both ends
    inside = np.zeros(len(xy), bool)
    rows = [np.append(np.asarray(w, float)[:4], 0.0) for w in walls] + [np.asarray(o, float) for o in obstacles]
    for cx, cy, hx, hy, yaw in rows:
        dx, dy = xy[:, 0] - cx, xy[:, 1] - cy
        c, s = np.cos(yaw), np.sin(yaw)
        inside |= (np.abs(c * dx + s * dy) <= hx) & (np.abs(c * dy - s * dx) <= hy)
    for cx, cy, r in pillars:
        inside |= np.hypot(xy[:, 0] - cx, xy[:, 1] - cy) <= r
    return int(inside[0]) + int(np.sum(inside[1:] & ~inside[:-1]))


def boxes_entered(walls, a, b) -> int:
    """Boxes (cx, cy, hx, hy) whose interior the segment a-b passes through (Liang-Barsky clip),
    each box on its own: more than the walls where the segment goes through a junction."""
    count = 0
    a, d = np.asarray(a, float), np.asarray(b, float) - np.asarray(a, float)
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
    want = np.array([brute_count(p, arena.target, arena.walls) for p in xy])
    assert np.mean(got == want) > 0.99, np.flatnonzero(got != want)  # float32 and sampling at grazing hits
    assert want.max() >= 2  # the arenas have segments through several walls
    boxes = np.array([boxes_entered(arena.walls, p, arena.target) for p in xy])
    assert np.any(boxes > want)  # and through junctions, where the union counts fewer walls than boxes


def test_wall_count_on_a_hand_made_arena_and_the_mjx_slots():
    from bugjax._src.physics import mjx_backend as P
    from envgen.arena import from_boxes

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


_CROSSED = jax.jit(crossings.walls_crossed)  # one program: every case below packs 16 box and 8 pillar slots


def crossed(a, b, walls, obstacles=(), pillars=(), extra=None) -> int:
    """The count on slots packed as the backends pack them: walls then turned boxes, parked slots
    after them (16 box slots in all), pillars in 8 cylinder slots; ``extra`` (pos, size) box slots
    appended as given."""
    rows = [list(w) + [0.0] for w in walls] + [list(o) for o in obstacles]
    slots = 16 - (0 if extra is None else len(extra[0]))
    pos, size = W.pack(rows, 0.5, slots)
    yaw = W.pack_yaw(rows, slots)
    if extra is not None:
        pos, size = np.concatenate([pos, extra[0]]), np.concatenate([size, extra[1]])
        yaw = np.concatenate([yaw, np.zeros(len(extra[0]))])
    p_pos, p_size = W.pack_pillars(pillars, 0.5, 8)
    return int(_CROSSED(jnp.array(a, jnp.float32), jnp.array(b, jnp.float32), pos, size, 0.25, yaw, p_pos, p_size))


BAR = [1.0, 0.0, 1.0, 0.05]  # x in [0, 2], y in [-0.05, 0.05]
JUNCTIONS = {  # name: (walls, turned boxes, pillars, robot, target, walls crossed)
    "collinear boxes touching, crossed at the joint": (
        [[-1, 0, 1, 0.05], [1, 0, 1, 0.05]], [], [], (-0.02, -1.0), (0.02, 1.0), 1),
    "collinear boxes touching, crossed along the joint face": (
        [[-1, 0, 1, 0.05], [1, 0, 1, 0.05]], [], [], (0.0, -1.0), (0.0, 1.0), 1),
    "collinear boxes touching, crossed obliquely over the joint": (
        [[-1, 0, 1, 0.05], [1, 0, 1, 0.05]], [], [], (-0.3, -1.0), (0.3, 1.0), 1),
    "collinear boxes overlapping": (
        [[-0.9, 0, 1, 0.05], [0.9, 0, 1, 0.05]], [], [], (-0.2, -1.0), (0.1, 1.0), 1),
    "L junction of touching boxes, through the corner": (
        [BAR, [0.05, 1.025, 0.05, 0.975]], [], [], (-0.5, -0.5), (0.5, 0.5), 1),
    "L junction of overlapping boxes, through the corner": (
        [BAR, [0.05, 1.0, 0.05, 1.0]], [], [], (-0.4, -0.6), (0.6, 0.4), 1),
    "T junction, through the joint": (
        [[0, 0, 1, 0.05], [0, 0.55, 0.05, 0.5]], [], [], (0.02, -1.0), (-0.02, 1.5), 1),
    "T junction, bar then stem through the free corner": (
        [[0, 0, 1, 0.05], [0, 0.55, 0.05, 0.5]], [], [], (0.5, -0.5), (-0.3, 0.8), 2),
    "two parallel walls 0.5 m apart": (
        [[-0.3, 0, 0.05, 1], [0.3, 0, 0.05, 1]], [], [], (-1.0, 0.1), (1.0, -0.2), 2),
    "target between the two parallel walls": (
        [[-0.3, 0, 0.05, 1], [0.3, 0, 0.05, 1]], [], [], (-1.0, 0.1), (0.0, 0.0), 1),
    "pillar touching a wall": (
        [[0, 0, 0.05, 1]], [], [[0.25, 0, 0.2]], (-1.0, 0.0), (1.0, 0.0), 1),
    "pillar overlapping a wall": (
        [[0, 0, 0.05, 1]], [], [[0.2, 0, 0.2]], (-1.0, 0.1), (1.0, 0.1), 1),
    "pillar with a 5 cm gap to the wall": (
        [[0, 0, 0.05, 1]], [], [[0.3, 0, 0.2]], (-1.0, 0.0), (1.0, 0.0), 2),
    "turned box across a wall": (
        [[0, 0, 1, 0.05]], [[0, 0, 0.8, 0.05, 0.7]], [], (0.05, -1.0), (-0.05, 1.0), 1),
    "turned box and wall apart": (
        [[0, 0, 1, 0.05]], [[0, 0.6, 0.8, 0.05, 0.7]], [], (0.05, -1.0), (-0.05, 1.5), 2),
}


@pytest.mark.parametrize("name", list(JUNCTIONS))
def test_wall_count_merges_touching_and_overlapping_shapes(name):
    walls, turned, pillars, a, b, want = JUNCTIONS[name]
    assert brute_count(a, b, walls, turned, pillars) == want  # the case is what its name says
    assert crossed(a, b, walls, turned, pillars) == want
    assert crossed(b, a, walls, turned, pillars) == want  # from the other side


def test_parked_slots_never_count_nor_join_two_walls():
    walls = [[-0.3, 0, 0.05, 1], [0.3, 0, 0.05, 1]]
    # a slot parked below the floor that would fill the gap between the walls at the ray height
    bridge = (np.array([[0.0, 0.0, PARK_Z]]), np.array([[0.5, 1.0, 0.05]]))
    for a, b in [((-1.0, 0.0), (1.0, 0.0)), ((0.0, -1.0), (0.0, 1.0)), ((-1.0, 0.5), (1.0, -0.5))]:
        want = brute_count(a, b, walls)
        assert crossed(a, b, walls, extra=bridge) == want
    assert crossed((-1.0, 0.0), (1.0, 0.0), walls, extra=bridge) == 2
    assert crossed((0.0, -1.0), (0.0, 1.0), walls, extra=bridge) == 0  # through the parked slots' place
    assert crossed((0.0, -1.0), (0.0, 1.0), [], extra=bridge) == 0  # no shape at all but parked ones


def test_wall_count_is_zero_at_the_target():
    walls, _, pillars, *_ = JUNCTIONS["pillar touching a wall"]
    for b in [(1.0, 0.0), (-0.5, 0.3), (0.06 + 1e-3, 0.9)]:
        assert crossed(b, b, walls, (), pillars) == 0
    assert crossed((-1.0, 0.0), (-0.0501, 0.0), walls, (), pillars) == 0  # up to the wall's face


def test_both_backends_count_the_same_walls_turned_boxes_and_pillars():
    import dataclasses

    from bugjax._src.physics import mjx_backend as P
    from bugjax._src.rollout import mjx as rollout_mjx
    from bugjax._src.rollout import mujoco as rollout_mujoco
    from envgen.generate import generate
    from envgen.spec import ArenaSpec

    arena = generate(dataclasses.replace(ArenaSpec(), boxes=5, pillars=4, obstacle_yaw="any"), seed=3)
    assert len(arena.obstacles) and len(arena.pillars)
    xy = free_points(arena, 200, np.random.default_rng(5)).astype(np.float32)
    target = np.asarray(arena.target, np.float32)
    model = P.select_arena(P.build([arena]), 0)
    mjx_count = np.asarray(jax.jit(jax.vmap(lambda p: rollout_mjx.walls_crossed(model, p, target)))(xy))
    height = float(model.ray_pos[0, 2])
    slots = [np.repeat(x, len(xy), axis=0) for x in rollout_mujoco._nlos_slots([arena], height)]
    mujoco_count = np.asarray(rollout_mujoco._crossed(xy, np.repeat(target[None], len(xy), 0), slots[0], slots[1],
                                                      height, *slots[2:]))
    np.testing.assert_array_equal(mjx_count, mujoco_count)
    want = np.array([brute_count(p, target, arena.walls, arena.obstacles, arena.pillars) for p in xy])
    assert np.mean(mjx_count == want) > 0.99, np.flatnonzero(mjx_count != want)
    assert want.max() >= 2


@pytest.mark.slow
def test_mujoco_episode_distance_carries_the_bias_of_each_wall_crossed():
    from bugjax._src.rollout.mujoco import run_episode
    from envgen.generate import generate

    arena = generate(seed=1)
    bias = 0.7
    r = run_episode(arena, "com", noise=N.make_noise(nlos_bias=bias), episode_seed=0, ticks=300)
    xy = np.asarray(r.records.pose)[:, :2]
    excess = np.asarray(r.records.distance) - np.hypot(*(np.asarray(arena.target) - xy).T)
    want = np.array([brute_count(p, arena.target, arena.walls) for p in xy]) * bias
    assert np.mean(np.abs(excess - want) < 1e-3) > 0.99
    assert want.max() > 0
