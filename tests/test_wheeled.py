"""The wheeled FootBot: encoder dead reckoning against its closed form, slip from the floor, and
MuJoCo C vs MJX parity on the scripted wall hit, slide and corner turn.

The square drive (1.05 m legs at 0.35 m/s, in-place quarter turns at 0.785 rad/s, 5 still ticks
between) runs on MuJoCo C, commanded tick by tick as the controller would; the encoder estimate
is ``bugjax._src.noise``'s dead reckoning of the wheel joints' angles with the believed geometry.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax._src import noise as N
from bugjax._src import robot
from bugjax._src.physics import mjx_backend as mb
from bugjax._src.physics import timing
from bugjax._src.physics.mujoco_backend import Episode
from envgen.arena import from_boxes

LEG_TICKS, TURN_TICKS, STILL_TICKS = 30, 20, 5
SPEED, TURN = 0.35, (np.pi / 2) / (TURN_TICKS * robot.CONTROL_DT)


def square_script():
    """(T, 2) commands: four legs, each followed by a counter-clockwise quarter turn."""
    still = [(0.0, 0.0)] * STILL_TICKS
    side = [(SPEED, 0.0)] * LEG_TICKS + still + [(0.0, TURN)] * TURN_TICKS + still
    return np.array(side * 4)


@pytest.fixture(scope="module")
def empty():
    return from_boxes([], start=(0.0, 0.0), target=(5.0, 5.0), heading=0.0, size=14.0)


@jax.jit
def _reckon(noise, angles, start):
    """Dead-reckoned poses (T, 3) from wheel angles (T, 2), as the rollout's encoder model does."""
    key = N.episode_key(0, 0)
    geometry = N.believed_geometry(noise, key)
    counted = jax.vmap(lambda a: N.encoder_angles(noise, a))(angles)

    def step(pose, d):
        pose = N.dead_reckon(pose, d, geometry)
        return pose, pose

    _, poses = jax.lax.scan(step, start, jnp.diff(counted, axis=0))
    return jnp.concatenate([start[None], poses])


def drive(arena, commands, friction):
    """(true poses (T+1, 3), wheel angles (T+1, 2)) of ``commands`` on MuJoCo C."""
    ep = Episode.from_arena(arena, "wheeled")
    ep.set_floor_friction(friction)
    poses, angles = [ep.pose()], [ep.wheels()]
    for command in commands:
        ep.tick(command)
        poses.append(ep.pose())
        angles.append(ep.wheels())
    return np.array(poses), np.array(angles)


def closed_form_end_error(leg, mismatch, base=robot.HALF_WHEEL_BASE):
    """End error (2,) of dead reckoning a closed square (legs ``leg``, quarter turns on the spot,
    counter-clockwise) with the right wheel believed ``1 + m/2`` and the left ``1 - m/2`` times
    the true radius. On a leg both wheels turn leg / r: the estimate travels ``leg`` along an
    arc turning ``a = m leg / (2 b)``, chord ``leg sinc(a/2)`` at half the turn. On a quarter turn
    the wheels turn -/+ b (pi/2) / r: the estimate turns pi/2 exactly and moves ``m b pi / 4``
    along an arc, chord ``(m b pi / 4) sinc(pi/4)`` at 45 degrees. The truth ends where it began."""
    a = mismatch * leg / (2 * base)
    arc = mismatch * base * np.pi / 4
    sinc = lambda x: np.sin(x) / x if x else 1.0  # noqa: E731
    err, heading = np.zeros(2), 0.0
    for _ in range(4):
        err += leg * sinc(a / 2) * np.array([np.cos(heading + a / 2), np.sin(heading + a / 2)])
        heading += a
        err += arc * sinc(np.pi / 4) * np.array([np.cos(heading + np.pi / 4), np.sin(heading + np.pi / 4)])
        heading += np.pi / 2
    return err


@pytest.fixture(scope="module")
def square(empty):
    return drive(empty, square_script(), friction=1.0)


def test_square_drive_closes_on_a_high_friction_floor(square):
    poses, _ = square
    # The physics drives the commanded square: back at the start, heading back at 0.
    assert np.hypot(*poses[-1, :2]) < 0.03
    assert abs(np.angle(np.exp(1j * poses[-1, 2]))) < 0.03


@pytest.mark.parametrize("mismatch", [0.01, 0.04])
def test_encoder_estimate_matches_closed_form_dead_reckoning(square, mismatch):
    poses, angles = square
    start = jnp.asarray(poses[0], jnp.float32)
    est = np.asarray(_reckon(N.make_noise(odometry_model="encoders", wheel_radius_mismatch=mismatch), angles, start))
    legs = np.hypot(*np.diff(poses[[0, 55, 110, 165, 220], :2], axis=0).T)  # true leg lengths
    predicted = closed_form_end_error(legs.mean(), mismatch)
    got = est[-1, :2] - poses[-1, :2]
    # Tolerance 2.5 cm + 5 %. With no mismatch the estimate closes the square exactly while the
    # truth ends 1.5 cm off (measured 1.48 cm): the contact's 0.18 mm penetration on friction 1
    # shortens the rolling radius by ~0.3 %, so each true quarter turn falls ~0.3 % (0.27 deg)
    # short of the estimate's, 1.1 deg over the square, ~1.5 cm of position on 1.05 m legs; slip
    # on friction 1 is below that (test_slippery_floor_...). That heading bias also rotates the
    # mismatch error by ~1 deg (5 % covers it). Measured residuals: 1.6 cm (1 %), 1.8 cm (4 %),
    # against closed-form errors of 0.21 m (1 %) and 0.73 m (4 %).
    zero = np.asarray(_reckon(N.make_noise(odometry_model="encoders"), angles, start))
    assert np.hypot(*(zero[-1, :2] - poses[-1, :2])) < 0.025
    assert np.hypot(*(got - predicted)) < 0.025 + 0.05 * np.hypot(*predicted)
    assert np.hypot(*predicted) > 0.1


def test_encoder_resolution_bounds_the_error(square):
    poses, angles = square
    start = jnp.asarray(poses[0], jnp.float32)
    exact = np.asarray(_reckon(N.make_noise(odometry_model="encoders"), angles, start))
    coarse = np.asarray(_reckon(N.make_noise(odometry_model="encoders", encoder_ticks=64), angles, start))
    # 64 ticks per revolution: each reading is floored by < 2 pi / 64 rad, so the estimate's
    # distance per leg is off by < r 2 pi / 64 = 2.8 mm per wheel, not cumulative (counted angles).
    step = robot.WHEEL_RADIUS * 2 * np.pi / 64
    legs = np.hypot(*np.diff(coarse[[0, 55]][:, :2], axis=0).T) - np.hypot(*np.diff(exact[[0, 55]][:, :2], axis=0).T)
    assert np.abs(legs).max() < step
    assert np.abs(coarse[:, :2] - exact[:, :2]).max() > 1e-4  # the quantisation is there


def test_slippery_floor_makes_the_wheels_slip_at_the_start(empty):
    # A full-speed start from rest: 3 m/s^2 of torque. Friction 1 carries it (the wheel arc
    # matches the travel to within 1 %), friction 0.2 cannot (the wheels spin ahead).
    script = np.array([(SPEED, 0.0)] * 10)
    slips = {}
    for mu in (1.0, 0.2):
        poses, angles = drive(empty, script, mu)
        rolled = robot.WHEEL_RADIUS * (angles[-1] - angles[0]).mean()
        slips[mu] = (rolled - poses[-1, 0]) / poses[-1, 0]
    assert abs(slips[1.0]) < 0.01  # 0.3 % of it is the rolling radius (contact penetration)
    assert slips[0.2] > 0.05


# ------------------------------------------------------------------------------ backend parity
@pytest.fixture(scope="module")
def room():
    return from_boxes(timing.ROOM, start=(0.0, 0.0), target=(-1.0, -1.0), heading=0.0, size=6.0)


@pytest.fixture(scope="module")
def c_run(room):
    return Episode.from_arena(room, "wheeled").run(timing.SCRIPT)


@pytest.mark.slow
def test_wheeled_pose_parity_mjx_vs_mujoco_c(c_run, room):
    # The scripted hit, slide and corner turn (tests/test_physics_parity.py) on the wheeled robot,
    # the sweep's MJX program (4 nearest walls, float32) against MuJoCo C.
    model = mb.select_arena(mb.build([room], robot="wheeled"), 0)
    pm, _ = jax.jit(mb.scripted)(model, jnp.asarray(timing.SCRIPT))
    pm, pc = np.asarray(pm), c_run[0]
    assert np.abs(pm[:, :2] - pc[:, :2]).max() < 1e-3
    assert np.abs(np.angle(np.exp(1j * (pm[:, 2] - pc[:, 2])))).max() < 1e-3
    # It touched the wall and never sank a centimetre into it, on either backend.
    for poses in (pm, pc):
        depth = max(timing.penetration(room.walls, p[:2]) for p in poses)
        assert 0 < depth < 0.01


def test_wheeled_robot_never_tunnels_or_sinks_a_centimetre(c_run, room):
    # The room script (wall hit, slide, corner turn) and 30 s at full wheel speed straight at a
    # 2 cm wall, on MuJoCo C (the MJX side is in the slow parity test).
    depth = max(timing.penetration(room.walls, p[:2]) for p in c_run[0])
    assert 0 < depth < 0.01
    thin = from_boxes(timing.THIN_WALL, start=(0.0, 0.0), target=(-1.0, -1.0), heading=0.0, size=6.0)
    poses = Episode.from_arena(thin, "wheeled").run(np.tile([timing.FULL_SPEED, 0.0], (300, 1)))[0]
    face = timing.THIN_WALL[0][0] - timing.THIN_WALL[0][2]
    assert poses[:, 0].max() < face - robot.BODY_RADIUS + 0.01
    assert poses[-1, 0] == pytest.approx(face - robot.BODY_RADIUS, abs=3e-3)  # pressed, stopped


# --------------------------------------------------------------------------------- sweep configs
def test_config_robot_and_wheel_axes():
    from bugjax._src.errors import BugjaxError
    from bugjax._src.sweep import toml_config

    base = {"algorithms": ["com"], "arenas": {"seeds": [0]}}
    plain = toml_config.parse(base)
    # Wheel axes at their defaults and robot = "planar" leave the hash of older configs alone.
    same = toml_config.parse({**base, "robot": "planar",
                              "noise": {"floor_friction": 1.0, "wheel_radius_mismatch": 0.0}})
    assert same.hash == plain.hash
    wheeled = toml_config.parse({**base, "robot": "wheeled", "noise": {"odometry_model": "encoders",
                                                                       "wheel_radius_mismatch": [0.0, 0.02],
                                                                       "floor_friction": [1.0, 0.2]}})
    assert wheeled.hash != plain.hash and len(wheeled.noise) == 4
    assert {(p.wheel_radius_mismatch, p.floor_friction) for p in wheeled.noise} == {
        (0.0, 1.0), (0.0, 0.2), (0.02, 1.0), (0.02, 0.2)}
    with pytest.raises(BugjaxError, match='robot = "wheeled"'):
        toml_config.parse({**base, "noise": {"odometry_model": "encoders"}})
    with pytest.raises(BugjaxError, match="did you mean 'wheeled'"):
        toml_config.parse({**base, "robot": "wheel"})
    with pytest.raises(BugjaxError, match="floor_friction"):
        toml_config.parse({**base, "robot": "wheeled", "noise": {"floor_friction": 0.0}})


# ------------------------------------------------------------------------------ rollout parity
BOX = from_boxes([[0, 4.95, 5, 0.05], [0, -4.95, 5, 0.05], [4.95, 0, 0.05, 5], [-4.95, 0, 0.05, 5],
                  [0.0, 0.0, 1.0, 1.0]], [-4.0, -4.0], [4.0, 4.0], size=10.0)
ROLLOUT = [("com", 0.02, 0.5), ("bug2", 0.02, 0.5), ("com1", 0.0, 1.0), ("wf", 0.04, 0.2)]


@pytest.mark.slow
def test_wheeled_episodes_agree_on_mjx_and_mujoco_c():
    from bugjax._src import metrics as M
    from bugjax._src.control import ALGORITHMS
    from bugjax._src.rollout import mjx as R
    from bugjax._src.rollout.mujoco import run_episode

    # In float64 the two backends step the same physics (MJX vs MuJoCo C to 1e-7 m, as
    # physics.mjx_backend says). In float32 the encoder estimate and the wheels slipping
    # against walls amplify rounding: Wall Following on the slippery floor drifts 0.3 m apart
    # over its 900 ticks (3e-6 m at tick 100, 0.4 mm at 300, 1.4 cm at 500), so float32 shows
    # no backend difference a bound could name.
    with jax.enable_x64(True):
        ticks = 900
        arenas = R.prepare([BOX], wall_slots=8, robot="wheeled")
        run = R.make_rollout(arenas, ticks, trajectories=True)
        noise = N.NoiseParams(odometry_model=N.ODOMETRY_MODELS["encoders"], wheel_radius_mismatch=np.array([m for _, m, _ in ROLLOUT]),
                              floor_friction=np.array([f for *_, f in ROLLOUT]))
        res = run(np.zeros(len(ROLLOUT), np.int32), [ALGORITHMS[a] for a, _, _ in ROLLOUT], noise,
                  np.zeros(len(ROLLOUT), np.int32))
        rows = M.summarise(res.metrics, arenas.optimal[[0] * len(ROLLOUT)])
        records = jax.tree.map(np.asarray, res.records)
        for i, (alg, m, mu) in enumerate(ROLLOUT):
            n = rows[i]["ticks"]
            rec = jax.tree.map(lambda x: x[i, :n], records)
            c = run_episode(BOX, alg, N.make_noise(odometry_model="encoders", wheel_radius_mismatch=m, floor_friction=mu),
                            ticks=ticks, robot="wheeled")
            assert c.summary["success"] == rows[i]["success"] and c.summary["hit_count"] == rows[i]["hit_count"]
            # The same modes tick for tick, the same episode length, the same path to 10 um.
            assert len(c.records.mode) == n and np.array_equal(np.asarray(c.records.mode), rec.mode)
            deviation = np.abs(rec.pose[:, :2] - c.records.pose[:, :2]).max()
            print(f"{alg} mismatch {m} friction {mu}: {n} ticks, path deviation {deviation:.2e} m")
            assert deviation < 1e-5
            # The path length is the true path (the physics' poses), not the estimate's.
            true_path = np.hypot(*np.diff(rec.pose[:, :2], axis=0).T).sum()
            assert rows[i]["path_length"] == pytest.approx(true_path, rel=0.02)
            if m > 0:
                assert np.abs(rec.est_xy - rec.pose[:, :2]).max() > 0.05  # the estimate drifted
        # Com1 (exact wheels) gets around the box; Com, with its 2 % radius mismatch, drifts onto the
        # arena wall and reaches the target only at tick 1,210 (MuJoCo C), after this test's 900.
        assert rows[2]["success"] and not rows[0]["success"]
