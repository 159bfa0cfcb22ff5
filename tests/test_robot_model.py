"""The FootBot-like robot model: drive kinematics, sensing geometry, the C backend's behaviour."""

from __future__ import annotations

import jax
import mujoco
import numpy as np
import pytest

from bugjax._src import robot
from bugjax._src.errors import BugjaxError
from bugjax._src.physics import mjx_backend as mb
from bugjax._src.physics import model as robot_model
from bugjax._src.physics import timing
from bugjax._src.physics.mujoco_backend import Episode
from envgen.arena import from_boxes
from envgen.mjcf import arena_to_mjcf


@pytest.fixture(scope="module")
def open_floor():
    return from_boxes([(5.0, 5.0, 0.1, 0.1)], start=(0.0, 0.0), target=(1.0, 1.0), size=12.0)


@pytest.fixture(scope="module")
def wall_ahead():
    return from_boxes(timing.THIN_WALL, start=(0.0, 0.0), target=(-1.0, -1.0), size=6.0)


def _drive(arena, command, ticks, start=None):
    episode = Episode.from_arena(arena)
    if start is not None:
        episode.reset(start)
    poses = [episode.pose()]
    for _ in range(ticks):
        episode.tick(command)
        poses.append(episode.pose())
    return np.array(poses)


def test_rays_follow_the_layout_of_bugjax_robot():
    lay = robot_model.layout(mujoco.MjModel.from_xml_string(robot_model.robot_xml()))
    bearing = np.arctan2(lay.ray_dir[:, 1], lay.ray_dir[:, 0])
    assert np.allclose(bearing, robot.RAY_ANGLES, atol=1e-9)
    assert np.allclose(lay.ray_inset, 0.02, atol=1e-9)
    assert np.allclose(lay.ray_pos[:, 2], 0.25)  # wall mid-height, the collider's equator


def test_forward_speed_turn_rate_and_wheel_limit(open_floor):
    forward = _drive(open_floor, (robot.FORWARD_SPEED, 0.0), 20)
    # 2 s at 0.35 m/s, less the 10 ms actuator lag.
    assert forward[-1, 0] == pytest.approx(robot.FORWARD_SPEED * (2.0 - 0.01), abs=1e-4)
    assert np.abs(forward[:, 1:]).max() < 1e-9
    turn = _drive(open_floor, (0.0, robot.TURN_RATE), 10)
    assert np.abs(turn[:, :2]).max() < 1e-9  # in place
    assert turn[-1, 2] == pytest.approx(robot.TURN_RATE * (1.0 - 0.01), abs=1e-4)
    # 1 m/s asks the wheels for more than their limit: the command is clipped to 0.5 m/s.
    fast = _drive(open_floor, (1.0, 0.0), 10)
    assert fast[-1, 0] == pytest.approx(robot.MAX_WHEEL_SPEED * robot.WHEEL_RADIUS * 0.99, abs=1e-4)


def test_arc_is_a_circle_of_radius_v_over_omega(open_floor):
    v, omega = robot.FORWARD_SPEED, 0.5
    poses = _drive(open_floor, (v, omega), int(round(2 * np.pi / omega / robot.CONTROL_DT)))
    # After the 10 ms start transient the path is a circle of radius v / omega (least-squares fit,
    # residual < 0.1 mm); the start lag only shifts its centre by a few mm.
    xy = poses[5:, :2]
    lhs = np.c_[xy, np.ones(len(xy))]
    (a, b, c), *_ = np.linalg.lstsq(lhs, (xy**2).sum(axis=1), rcond=None)
    centre = np.array([a / 2, b / 2])
    radius = np.sqrt(c + centre @ centre)
    assert np.abs(np.hypot(*(xy - centre).T) - radius).max() < 1e-4
    assert radius == pytest.approx(v / omega, rel=1e-4)
    assert centre == pytest.approx([0.0, v / omega], abs=1e-2)
    assert np.hypot(*poses[-1, :2]) < 0.02  # back where it started after one turn


def test_ranges_against_a_known_wall_on_both_backends(wall_ahead):
    face = timing.THIN_WALL[0][0] - timing.THIN_WALL[0][2]
    yaw = 0.2
    ep = Episode.from_arena(wall_ahead)
    ep.reset((0.0, 0.0, yaw))
    theta = robot.RAY_ANGLES + yaw
    cos = np.cos(theta)
    # From the perimeter point R (cos, sin) along theta to the plane x = face; the wall spans
    # y in [-1, 1], so rays leaving past its ends (or pointing away) read no hit = 2 m.
    t = np.where(cos > 0, (face - robot.BODY_RADIUS * cos) / np.where(cos > 0, cos, 1.0), np.inf)
    y_hit = (robot.BODY_RADIUS + t) * np.sin(theta)
    expected = np.where((cos > 0) & (np.abs(y_hit) <= 1.0), np.minimum(t, robot.RANGE_MAX), robot.RANGE_MAX)
    assert (expected < robot.RANGE_MAX).sum() == 20  # every front ray hits
    assert np.allclose(ep.sense(), expected, atol=1e-9)
    assert ep.sense()[robot.LEFT] == robot.RANGE_MAX and ep.sense()[robot.RIGHT] == robot.RANGE_MAX
    model = mb.select_arena(mb.build([wall_ahead]), 0)
    data = mb.reset(model)
    data = data.replace(qpos=data.qpos.at[2].set(yaw))
    assert np.allclose(np.asarray(jax.jit(mb.sense)(model, data)), expected, atol=1e-5)


def test_pause_inspect_and_resume_changes_nothing(open_floor, wall_ahead):
    commands = timing.SCRIPT[:120]
    watched = Episode.from_arena(wall_ahead)
    poses, _ = watched.run(commands)  # observes (and mj_forward) every tick
    assert watched.ticks == 120 and watched.data.time == pytest.approx(12.0)
    quiet = Episode.from_arena(wall_ahead)
    for command in commands:
        quiet.tick(command)
    assert np.array_equal(quiet.data.qpos, watched.data.qpos)
    assert np.array_equal(quiet.pose(), poses[-1])


def test_reset_to_a_world_pose_with_a_rotated_start(open_floor):
    arena = from_boxes([(5.0, 5.0, 0.1, 0.1)], start=(1.0, -2.0), target=(1.0, 1.0), heading=2.5, size=12.0)
    ep = Episode.from_arena(arena)
    assert ep.pose() == pytest.approx([1.0, -2.0, 2.5])
    ep.reset((-3.0, 0.5, -1.0))
    assert ep.pose() == pytest.approx([-3.0, 0.5, -1.0])
    ep.tick((robot.FORWARD_SPEED, 0.0))
    step = ep.pose()[:2] - np.array([-3.0, 0.5])
    assert np.arctan2(step[1], step[0]) == pytest.approx(-1.0, abs=1e-6)  # drives along its heading


def test_bad_models_and_commands_are_one_line_errors(open_floor, tmp_path):
    cases = [
        ("<mujoco/>", "no body 'robot'"),
        ("<mujoco><worldbody>", "does not load"),
        (str(tmp_path / "missing.xml"), "does not exist"),
        (arena_to_mjcf(open_floor).replace('timestep="0.01"', 'timestep="0.03"'), "does not divide"),
    ]
    for mjcf, message in cases:
        with pytest.raises(BugjaxError, match=message) as info:
            Episode(mjcf)
        assert "\n" not in str(info.value)
    with pytest.raises(BugjaxError, match="not finite"):
        Episode.from_arena(open_floor).tick((float("nan"), 0.0))
    with pytest.raises(BugjaxError, match="footbot.xml"):
        robot_model.robot_xml("wheeled.xml")
