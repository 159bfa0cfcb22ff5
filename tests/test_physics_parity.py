"""MJX backend vs MuJoCo C on one hand-made room: the scripted wall hit, slide and corner turn.

The script (``bugjax._src.physics.timing.SCRIPT``, 300 ticks) drives into the wall at x = 2, turns,
slides along that wall into the corner, turns in the corner and arcs away. Both backends run it
from the same start; the MJX program is compiled once per module (float32, as in sweeps) and once
more with 64-bit floats for the strict per-tick range check (float32 integration alone drifts the
pose by ~1e-5 m over 300 ticks, which grazing rays amplify past 1e-4 m).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax._src import robot
from bugjax._src.physics import mjx_backend as mb
from bugjax._src.physics import timing
from bugjax._src.physics.mujoco_backend import Episode
from envgen.arena import from_boxes

WALL_X = 2.0 - 0.05  # inner face of the wall the script drives into


def _yaw_error(a, b):
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


@pytest.fixture(scope="module")
def room():
    return from_boxes(timing.ROOM, start=(0.0, 0.0), target=(-1.0, -1.0), heading=0.0, size=6.0)


@pytest.fixture(scope="module")
def thin():
    return from_boxes(timing.THIN_WALL, start=(0.0, 0.0), target=(-1.0, -1.0), heading=0.0, size=6.0)


@pytest.fixture(scope="module")
def c_run(room):
    return Episode.from_arena(room).run(timing.SCRIPT)


@pytest.fixture(scope="module")
def scripted():
    return jax.jit(mb.scripted)


@pytest.fixture(scope="module", params=["cast", "mjx"])
def mjx_model(request, room):
    return mb.select_arena(mb.build([room], rays=request.param), 0)


@pytest.fixture(scope="module")
def mjx_run(scripted, room):
    model = mb.select_arena(mb.build([room]), 0)
    poses, ranges = scripted(model, jnp.asarray(timing.SCRIPT))
    return np.asarray(poses), np.asarray(ranges)


def test_script_hits_slides_and_turns_in_the_corner(c_run, room):
    poses, ranges = c_run
    # Pressed against the wall at x = 2 after the first drive, still there after the slide.
    assert poses[70, 0] == pytest.approx(WALL_X - robot.BODY_RADIUS, abs=2e-3)
    assert poses[202, :2] == pytest.approx([WALL_X - robot.BODY_RADIUS] * 2, abs=2e-3)
    # It slid 1.86 m along the wall (y), not through it, and turned 140 deg in the corner.
    assert poses[202, 1] - poses[82, 1] > 1.8
    # (short by omega x 10 ms: the velocity actuators' time constant)
    turned = poses[202, 2] - 40 * robot.TURN_RATE * robot.CONTROL_DT
    assert _yaw_error(poses[242, 2], turned) == pytest.approx(robot.TURN_RATE * 0.01, abs=1e-3)
    # The ray straight ahead reads 0 against the wall.
    assert ranges[70, 11] == pytest.approx(0.0, abs=2e-3)


def test_pose_parity_every_tick_float32(c_run, mjx_run):
    (pc, _), (pm, _) = c_run, mjx_run
    assert np.abs(pm[:, :2] - pc[:, :2]).max() < 1e-3
    assert np.abs(pm[-1, :2] - pc[-1, :2]).max() < 1e-3
    assert _yaw_error(pm[:, 2], pc[:, 2]).max() < 1e-3


def test_ranges_along_each_trajectory_float32(c_run, mjx_run):
    # Each backend senses on its own trajectory; the float32 pose drift (< 3e-5 m) is all that
    # separates them, amplified at grazing incidence, so 1e-3 m here; the strict 1e-4 m is below.
    assert np.abs(mjx_run[1] - c_run[1]).max() < 1e-3


def test_ray_methods_match_mujoco_rangefinder_at_every_tick(c_run, mjx_model):
    # MJX's sensing at MuJoCo C's state, every tick of the script, every ray: the condition for
    # either ray method to be used (rays="cast" is the default, see bench physics).
    poses, ranges = c_run
    data0 = mb.reset(mjx_model)

    @jax.jit
    def at(pose):
        return mb.sense(mjx_model, data0.replace(qpos=data0.qpos.at[:3].set(pose)))

    got = np.asarray(jax.vmap(at)(jnp.asarray(poses, dtype=data0.qpos.dtype)))
    assert np.abs(got - ranges).max() < 1e-4
    assert (ranges < robot.RANGE_MAX).mean() > 0.3  # the check is not all no-hits


@pytest.mark.slow  # a 64-bit MJX compile of its own; float32 parity every tick is in the default suite
def test_strict_parity_float64(c_run, room):
    # With 64-bit floats the two backends are the same simulation: pose and every range agree
    # at every tick to far below the requirement (1e-3 m, 1e-4 m).
    with jax.enable_x64(True):
        model = mb.select_arena(mb.build([room]), 0)
        poses, ranges = jax.jit(mb.scripted)(model, jnp.asarray(timing.SCRIPT))
        poses, ranges = np.asarray(poses), np.asarray(ranges)
    assert poses.dtype == np.float64
    pc, rc = c_run
    assert np.abs(poses[:, :2] - pc[:, :2]).max() < 1e-6
    assert np.abs(ranges - rc).max() < 1e-4


def test_penetration_below_1cm(c_run, mjx_run, room):
    for poses in (c_run[0], mjx_run[0]):
        depth = max(timing.penetration(room.walls, p[:2]) for p in poses)
        assert 0 < depth < 0.01  # it does touch, it never sinks a centimetre


def test_no_tunnelling_full_speed_head_on(scripted, thin):
    # Full wheel speed straight at a 2 cm wall for 30 s, on both backends (same compiled program
    # as the room: same slots, same script length).
    full = np.tile([timing.FULL_SPEED, 0.0], (len(timing.SCRIPT), 1))
    model = mb.select_arena(mb.build([thin]), 0)
    pm = np.asarray(scripted(model, jnp.asarray(full))[0])
    pc = Episode.from_arena(thin).run(full)[0]
    face = timing.THIN_WALL[0][0] - timing.THIN_WALL[0][2]
    for poses in (pm, pc):
        assert poses[:, 0].max() < face - robot.BODY_RADIUS + 0.01
        assert poses[-1, 0] == pytest.approx(face - robot.BODY_RADIUS, abs=2e-3)  # pressed, stopped
    assert np.abs(pm[:, :2] - pc[:, :2]).max() < 1e-3


def test_peak_penetration_between_ticks_at_chosen_timestep():
    # Every physics step of a full-speed hit, on the shipped timestep.
    result = timing.measure(0.01)
    assert not result["tunnelled"]
    assert result["peak_penetration_mm"] < 10.0
    assert result["resting_penetration_mm"] < result["peak_penetration_mm"]
