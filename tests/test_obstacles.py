"""Free-standing obstacles (turned boxes, round pillars) and larger arenas: geometry and physics.

Rotated boxes and pillars must read the same in bugjax's ray cast as in MuJoCo C's rangefinder,
collide in MJX as in MuJoCo C, and the generator must keep start and target clear and connected
around them; at 28 m the nearest-wall capacity must still cover every point of the free space.
"""

from __future__ import annotations

import dataclasses
import json

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from bugjax._src import robot
from bugjax._src.physics import mjx_backend as mb
from bugjax._src.physics import walls as W
from bugjax._src.physics.mujoco_backend import Episode
from envgen import io_json, mesh, mjcf, obstacles
from envgen.arena import from_boxes
from envgen.errors import ArenaError
from envgen.generate import generate
from envgen.spec import ArenaSpec

ROOM = [[0.0, 2.95, 3.0, 0.05], [0.0, -2.95, 3.0, 0.05], [2.95, 0.0, 0.05, 3.0], [-2.95, 0.0, 0.05, 3.0]]
TURNED = [[1.2, 0.4, 0.4, 0.15, 0.6], [-1.0, 1.3, 0.3, 0.5, -1.1]]
PILLARS = [[0.9, -1.3, 0.25], [-1.2, -0.9, 0.15]]
FURNISHED = dataclasses.replace(ArenaSpec(), boxes=5, pillars=4, obstacle_yaw="any")


@pytest.fixture(scope="module")
def furnished_room():
    return from_boxes(ROOM, start=(-0.2, 0.0), target=(2.0, 2.0), size=6.0, obstacles=TURNED, pillars=PILLARS)


def _poses(arena, n=40, seed=0):
    """Random free poses at least the body radius from everything."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        x, y = rng.uniform(-2.7, 2.7, 2)
        gap = min(obstacles.clearance(arena.obstacles, arena.pillars, (x, y)),
                  float(np.min(np.hypot(*np.maximum(np.abs([x, y] - arena.walls[:, :2]) - arena.walls[:, 2:], 0).T))))
        if gap > robot.BODY_RADIUS + 0.01:
            out.append((x, y, rng.uniform(-np.pi, np.pi)))
    return np.array(out)


def test_turned_boxes_and_pillars_read_as_in_mujocos_rangefinder(furnished_room):
    episode = Episode.from_arena(furnished_room)
    poses = _poses(furnished_room)
    with jax.enable_x64(True):
        model = mb.select_arena(mb.build([furnished_room]), 0)
        assert model.rotated and len(model.pillar_ids) == 2
        sense = jax.jit(lambda q: mb.sense(model, mb.reset(model).replace(
            qpos=mb.reset(model).qpos.at[:3].set(q))))
        for pose in poses:
            episode.reset(start=pose)
            np.testing.assert_allclose(np.asarray(sense(jnp.asarray(pose))), episode.sense(), atol=1e-6)
    # The obstacles are seen: some ray reads shorter than it would with the walls alone.
    bare = Episode.from_arena(from_boxes(ROOM, start=(-0.2, 0.0), target=(2.0, 2.0), size=6.0))
    shorter = 0
    for pose in poses:
        episode.reset(start=pose)
        bare.reset(start=pose)
        shorter += int(np.any(episode.sense() < bare.sense() - 0.05))
    assert shorter > len(poses) // 2


@pytest.mark.slow  # a long parity run; .ci/run runs it with -m slow
def test_mjx_collides_with_turned_boxes_and_pillars_as_mujoco_c(furnished_room):
    # Drive at full speed into the pillar at (0.9, -1.3) and the turned box at (1.2, 0.4).
    commands = np.tile([[robot.MAX_WHEEL_SPEED * robot.WHEEL_RADIUS, 0.0]], (30, 1))
    for start, shape in (((0.9, -0.2, -np.pi / 2), "pillar"), ((0.0, 0.4, 0.0), "box")):
        episode = Episode.from_arena(furnished_room)
        episode.reset(start=start)
        c_poses, _ = episode.run(commands)
        model = mb.select_arena(mb.build([furnished_room]), 0)
        data = mb.reset(model).replace(qpos=mb.reset(model).qpos.at[:3].set(jnp.asarray(start, jnp.float32)))
        step = jax.jit(lambda d, c: mb.tick(model, d, c))
        poses = []
        for command in commands:
            poses.append(np.asarray(mb.pose(data, model)))
            data = step(data, jnp.asarray(command, jnp.float32))
        poses.append(np.asarray(mb.pose(data, model)))
        np.testing.assert_allclose(np.array(poses)[:, :2], c_poses[:, :2], atol=2e-3, err_msg=shape)
        gaps = [obstacles.clearance(furnished_room.obstacles, furnished_room.pillars, p) for p in c_poses[:, :2]]
        assert min(gaps) < robot.BODY_RADIUS + 0.01, f"the robot never reached the {shape}"
        assert min(gaps) > robot.BODY_RADIUS - 0.01, f"the robot passed into the {shape}"


def test_generated_obstacles_keep_start_and_target_clear_and_connected():
    for size in (10.0, 28.0):
        spec = FURNISHED.with_size(size)
        for seed in range(3):
            a = generate(spec, seed)
            assert len(a.obstacles) + len(a.pillars) > 0
            assert np.all(a.obstacles[:, 4] != 0)
            for point in (a.start, a.target):
                assert obstacles.clearance(a.obstacles, a.pillars, point) >= spec.robot_radius
            assert np.isfinite(a.optimal_length) and a.optimal_length >= np.linalg.norm(a.target - a.start)
            # Obstacles stand obstacle_gap clear of the walls: no wall cell within the gap.
            near = obstacles.rasterise(a.obstacles, a.pillars, a.grid.shape, a.origin, a.resolution,
                                       grow=spec.obstacle_gap - a.resolution)
            walls = generate(dataclasses.replace(spec, boxes=0, pillars=0), seed).grid
            assert not (near & walls).any()
    # Without obstacles the generator draws nothing more: the study's arena is unchanged.
    plain, other = generate(ArenaSpec(), 3), generate(dataclasses.replace(ArenaSpec(), obstacle_yaw="any"), 3)
    assert np.array_equal(plain.grid, other.grid) and np.array_equal(plain.walls, other.walls)


def test_obstacle_arena_round_trips_through_json_mjcf_and_mesh(tmp_path):
    a = generate(FURNISHED, 1)
    path = tmp_path / "a.json"
    io_json.save(a, path)
    assert json.loads(path.read_text())["version"] == 2
    assert io_json.load(path) == a
    model = mujoco.MjModel.from_xml_string(mjcf.arena_to_mjcf(a))
    types = [model.geom_type[model.geom(f"pillar_{i}").id] for i in range(len(a.pillars))]
    assert types == [mujoco.mjtGeom.mjGEOM_CYLINDER] * len(a.pillars)
    turned = model.geom_quat[model.geom(f"obstacle_0").id]
    np.testing.assert_allclose(2 * np.arctan2(turned[3], turned[0]), a.obstacles[0, 4], atol=1e-9)
    walls_only = dataclasses.replace(a, obstacles=np.zeros((0, 5)), pillars=np.zeros((0, 3)))
    extra = mesh.walls_mesh(a).volume - mesh.walls_mesh(walls_only).volume
    expected = a.wall_height * (4 * a.obstacles[:, 2] * a.obstacles[:, 3]).sum()
    expected += a.wall_height * (np.pi * a.pillars[:, 2] ** 2).sum()
    assert extra == pytest.approx(expected, rel=0.01)


@pytest.mark.parametrize("change, message", [
    ({"version": 1}, "'obstacles' needs \"version\": 2"),
    ({"version": 3}, "unsupported version 3"),
    ({"pillars": [[0.0, 0.0]]}, r"'pillars\[0\]' must be 3 finite numbers"),
    ({"obstacles": [[1.0, 1.0, -0.1, 0.2, 0.0]]}, "obstacles 0 has a size <= 0"),
])
def test_bad_obstacle_json_fails_in_one_line(change, message):
    data = io_json.to_dict(generate(FURNISHED, 1))
    data.update(change)
    with pytest.raises(ArenaError, match=message) as info:
        io_json.from_dict(data)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("change, message", [
    ({"boxes": -1}, r"boxes must be in \[0, 256\]"),
    ({"pillar_min": 0.5, "pillar_max": 0.2}, "pillar_min 0.5 must be <= pillar_max 0.2"),
    ({"obstacle_yaw": "tilted"}, "obstacle_yaw must be one of axis, any"),
])
def test_bad_obstacle_specs_fail_in_one_line(change, message):
    with pytest.raises(ArenaError, match=message):
        ArenaSpec(**change)


def _brute_crowding(arena, step=0.05):
    """Most walls (true shapes) within REACH of a lattice point of the free space (exact count)."""
    xmin, xmax, ymin, ymax = arena.extent
    xs, ys = np.meshgrid(np.arange(xmin, xmax, step), np.arange(ymin, ymax, step))
    points = np.stack([xs.ravel(), ys.ravel()], axis=1)
    rows = W.boxes(arena)
    boxes_near = (obstacles.box_distance(rows, points) <= W.REACH).sum(axis=1)
    pillars_near = (obstacles.pillar_distance(arena.pillars, points) <= W.REACH).sum(axis=1)
    return int(boxes_near.max()), int(pillars_near.max()) if len(arena.pillars) else 0


@pytest.mark.parametrize("spec", [ArenaSpec().with_size(28.0), FURNISHED.with_size(28.0)], ids=["walls", "obstacles"])
def test_nearest_wall_capacity_covers_28_m_arenas(spec):
    arenas = [generate(spec, s) for s in range(2)]
    model = mb.build(arenas)
    for arena in arenas:
        walls, pillars = _brute_crowding(arena)
        assert walls <= len(model.active_ids) and pillars <= len(model.pillar_ids)
        W.check_capacity(W.bounds(arena), len(model.active_ids))
    assert model.wall_pos.shape[1] >= max(len(W.boxes(a)) for a in arenas)


@pytest.mark.slow  # minutes of CPU compile; run with -m slow
def test_episodes_freeze_at_their_arenas_time_limit(furnished_room):
    from bugjax._src.control import ALGORITHMS
    from bugjax._src.noise import make_noise
    from bugjax._src.rollout import mjx as R

    arenas = R.prepare([furnished_room, furnished_room], limit=[6, 25])
    run = R.make_rollout(arenas, ticks=25, trajectories=True)
    res = run([0, 1], [ALGORITHMS["wf"]] * 2, make_noise(), [0, 0])
    assert np.asarray(res.metrics.ticks).tolist() == [6, 25]
    done = np.asarray(res.records.done)
    assert not done[0, :6].any() and done[0, 6:].all() and not done[1].any()
    # Frozen where it stood: the limited episode's path is the other's first 6 ticks.
    pose = np.asarray(res.records.pose)
    steps = np.linalg.norm(np.diff(pose[1, :7, :2], axis=0), axis=1).sum()
    assert float(res.metrics.path_length[0]) == pytest.approx(steps, abs=1e-5)
    np.testing.assert_array_equal(np.asarray(res.final.prev_xy[0]), pose[0, 5, :2])


def test_limits_mirror_envgens_bounds():
    from bugjax._src import limits
    from envgen import spec

    assert limits.MAX_ARENA_SIZE == spec.MAX_LENGTH and limits.MAX_OBSTACLES == spec.MAX_OBSTACLES


def test_mujoco_c_sweep_episodes_stop_at_their_arenas_limit():
    """Two arenas of different sizes in one lockstep batch: each episode stops at its own limit."""
    from bugjax._src.control import ControlParams
    from bugjax._src.sweep import mujoco_pool
    from bugjax._src.sweep.config import ArenaRef, NoisePoint, TimeLimit

    limit = TimeLimit(per_metre=0.2, lo=1.0, hi=30.0)
    refs = [ArenaRef(seed=0, size=10.0), ArenaRef(seed=0, size=14.0)]
    out = mujoco_pool._episodes_task((refs, (), ["wf", "wf"], [NoisePoint()] * 2, np.zeros(2, np.int64), limit,
                                      False, ControlParams(), "planar", (), ("wf",)))
    ticks = [summary["ticks"] for summary, _ in out]
    for summary, _ in out:
        assert not summary["success"]
        assert summary["ticks"] == limit.ticks(summary["optimal_length"]) == int(np.ceil(2 * summary["optimal_length"]))
    assert ticks[0] != ticks[1]


def test_mjx_rangefinder_path_refuses_obstacles(furnished_room):
    from bugjax._src.errors import BugjaxError

    with pytest.raises(BugjaxError, match='rays="mjx" reads axis-aligned wall slots only'):
        mb.build([furnished_room], rays="mjx")
