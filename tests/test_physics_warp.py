"""MJX's Warp implementation (``physics="warp"``) against MuJoCo C and MJX's JAX implementation,
at the bounds of tests/test_physics_parity.py: the scripted wall hit, slide and corner turn of one
hand-made room, full speed into a thin wall, and a batch of generated arenas stepped as one
program (Warp's shared contact buffer, the walls swapped in every tick).

Needs ``warp-lang`` (the ``bugjax[warp]`` extra); `.ci/run` installs it and runs ``-m warp`` last.
On a CPU Warp compiles its kernels once (minutes; kept in Warp's cache) and runs them slowly.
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
from envgen.generate import generate

pytest.importorskip("warp")
pytestmark = [pytest.mark.warp, pytest.mark.slow]


def _yaw_error(a, b):
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))


@pytest.fixture(scope="module")
def scripted():
    return jax.jit(mb.scripted)


def _run(scripted, arena, physics, commands=timing.SCRIPT):
    model = mb.select_arena(mb.build([arena], physics=physics), 0)
    poses, ranges = scripted(model, jnp.asarray(commands))
    return np.asarray(poses), np.asarray(ranges)


@pytest.fixture(scope="module")
def room():
    return from_boxes(timing.ROOM, start=(0.0, 0.0), target=(-1.0, -1.0), heading=0.0, size=6.0)


def test_scripted_room_matches_mujoco_c_and_the_jax_implementation(scripted, room):
    pc, rc = Episode.from_arena(room).run(timing.SCRIPT)
    pw, rw = _run(scripted, room, "warp")
    pj, _ = _run(scripted, room, "jax")
    assert np.abs(pw[:, :2] - pc[:, :2]).max() < 1e-3
    assert _yaw_error(pw[:, 2], pc[:, 2]).max() < 1e-3
    assert np.abs(rw - rc).max() < 1e-3
    assert np.abs(pw[:, :2] - pj[:, :2]).max() < 1e-4
    depth = max(timing.penetration(room.walls, p[:2]) for p in pw)
    assert 0 < depth < 0.01  # it does touch, it never sinks a centimetre


def test_no_tunnelling_full_speed_head_on(scripted):
    # Full wheel speed straight at a 2 cm wall for 30 s (the script's length: the room's program).
    thin = from_boxes(timing.THIN_WALL, start=(0.0, 0.0), target=(-1.0, -1.0), heading=0.0, size=6.0)
    full = np.tile([timing.FULL_SPEED, 0.0], (len(timing.SCRIPT), 1))
    pw, _ = _run(scripted, thin, "warp", full)
    pc, _ = Episode.from_arena(thin).run(full)
    face = timing.THIN_WALL[0][0] - timing.THIN_WALL[0][2]
    assert pw[:, 0].max() < face - robot.BODY_RADIUS + 0.01
    assert pw[-1, 0] == pytest.approx(face - robot.BODY_RADIUS, abs=2e-3)  # pressed, stopped
    assert np.abs(pw[:, :2] - pc[:, :2]).max() < 1e-3


def test_a_batch_of_arenas_steps_as_one_program_like_the_jax_implementation():
    """Eight generated arenas, 300 ticks of full speed and random turns from each start, vmapped in
    one jit (the walls nearest the robot swapped in every tick): the same poses as MJX's JAX
    implementation, and most of them touch a wall."""
    arenas = [generate(seed=s) for s in range(8)]
    rng = np.random.default_rng(0)
    commands = jnp.asarray(np.stack([np.full(300, 0.35), rng.uniform(-1.0, 1.0, 300)], 1), jnp.float32)

    def batch(physics):
        model = mb.for_batch(mb.build(arenas, physics=physics), len(arenas))
        run = jax.jit(jax.vmap(lambda i: mb.scripted(mb.select_arena(model, i), commands)[0]))
        return model, np.asarray(run(jnp.arange(len(arenas))))

    _, warp = batch("warp")
    model, jaxs = batch("jax")
    assert np.abs(warp[..., :2] - jaxs[..., :2]).max() < 1e-3
    touching = [min(float(mb.clearance(mb.select_arena(model, i), jnp.asarray(p))) for p in warp[i, :, :2]) < 0
                for i in range(len(arenas))]
    assert sum(touching) >= 4
