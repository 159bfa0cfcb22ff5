"""Batched MJX over 8 generated arenas equals MuJoCo C on each arena's own MJCF.

One jitted program runs all 8 episodes (``vmap`` over the arena index, ``select_arena`` inside),
so a wrong per-arena geometry gather, a swapped slot or a stale nearest-wall set shows up as a
mismatch with MuJoCo C, which knows nothing of slots and simply loads ``arena_to_mjcf(arena)``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax._src.bench.physics import command_script
from bugjax._src.errors import BugjaxError
from bugjax._src.physics import mjx_backend as mb
from bugjax._src.physics import timing
from bugjax._src.physics.mujoco_backend import Episode
from envgen.generate import generate
from envgen.spec import BUGJAX_V1, ArenaSpec

N_ARENAS = 8


SCRIPT = command_script(300)  # straight runs and in-place turns: every arena gets wall hits


@pytest.fixture(scope="module")
def arenas():
    # The bugjax_v1 generator's arenas, on which the scripted runs hit walls and end apart; the
    # study generator's 4 m clear square around the start keeps most of them in one place.
    return [generate(ArenaSpec(**BUGJAX_V1), seed) for seed in range(N_ARENAS)]


@pytest.fixture(scope="module")
def batch(arenas):
    return mb.build(arenas)


@pytest.fixture(scope="module")
def c_runs(arenas):
    return [Episode.from_arena(arena).run(SCRIPT) for arena in arenas]


@pytest.fixture(scope="module")
def mjx_runs(batch):
    run = jax.jit(jax.vmap(lambda i: mb.scripted(mb.select_arena(batch, i), jnp.asarray(SCRIPT))))
    poses, ranges = run(jnp.arange(N_ARENAS))
    return np.asarray(poses), np.asarray(ranges)


@pytest.fixture(scope="module")
def sense_at(batch):
    """Batched sensing at given poses: (arena index (E,), pose (E, 3)) -> ranges (E, 22)."""
    data0 = mb.reset(mb.select_arena(batch, 0))

    def one(i, pose):
        data = data0.replace(qpos=data0.qpos.at[:3].set(pose))
        return mb.sense(mb.select_arena(batch, i), data)

    return jax.jit(jax.vmap(one))


def test_every_arena_is_different_and_gets_wall_contact(arenas, c_runs):
    assert len({arena.walls.tobytes() for arena in arenas}) == N_ARENAS
    for arena, (poses, _) in zip(arenas, c_runs):
        assert max(timing.penetration(arena.walls, p[:2]) for p in poses) > 0
    ends = np.array([poses[-1, :2] for poses, _ in c_runs])
    assert len({tuple(np.round(e, 2)) for e in ends}) > N_ARENAS // 2  # the walls steer them apart


@pytest.mark.slow  # a long parity run (its own batched physics program); .ci/run runs it with -m slow
def test_batched_poses_and_ranges_match_mujoco_per_arena(c_runs, mjx_runs):
    """Each arena's scripted run, stepped by MJX in the batch, against MuJoCo C's: the pose every
    tick, and the readings each backend takes on its own trajectory. By default the batched
    geometry is checked at MuJoCo C's states (below) and the batched physics by test_rollout's
    backend parity over five arenas in one program."""
    for i, (poses, ranges) in enumerate(c_runs):
        assert np.abs(mjx_runs[0][i, :, :2] - poses[:, :2]).max() < 1e-3, f"arena {i}"
        assert np.abs(mjx_runs[1][i] - ranges).max() < 1e-3, f"arena {i}"


def test_batched_ranges_match_mujoco_per_arena(batch, c_runs, sense_at):
    ticks = len(SCRIPT) + 1
    index = np.repeat(np.arange(N_ARENAS), ticks)
    poses = np.concatenate([p for p, _ in c_runs])
    got = np.asarray(sense_at(jnp.asarray(index), jnp.asarray(poses, dtype=jnp.float32)))
    want = np.concatenate([r for _, r in c_runs])
    assert np.abs(got - want).max() < 1e-4  # same state: the batched geometry is right
    # The in_axes form (batch passed through vmap, no gather) reads the same at each arena's
    # state after 150 ticks.
    data0 = mb.reset(mb.select_arena(batch, 0))
    qpos = jnp.tile(data0.qpos, (N_ARENAS, 1)).at[:, :3].set(jnp.asarray(poses[150::ticks], jnp.float32))
    datas = jax.vmap(lambda q: data0.replace(qpos=q))(qpos)
    direct = jax.jit(jax.vmap(mb.sense, in_axes=(mb.in_axes(batch), 0)))(batch, datas)
    assert np.abs(np.asarray(direct) - want[150::ticks]).max() < 1e-4
    # The check can tell arenas apart: arena i's geometry does not reproduce arena i+1's readings.
    shifted = np.asarray(sense_at(jnp.asarray((index + 1) % N_ARENAS), jnp.asarray(poses, dtype=jnp.float32)))
    assert np.abs(shifted - want).max() > 0.1


def test_wall_slots_and_capacity_are_checked(arenas):
    with pytest.raises(BugjaxError, match="wall slots"):
        mb.build(arenas[:1], wall_slots=len(arenas[0].walls) - 1, active_walls=4)
    # A point with 6 walls 0.15 m around it cannot be stepped with 4 nearest walls.
    ring = [(0.2 * np.cos(a), 0.2 * np.sin(a), 0.05, 0.05) for a in np.arange(6) * np.pi / 3]
    crowded = type("Arena", (), dict(walls=np.array(ring),
                                     wall_height=0.5, start=(0.0, 0.0), heading=0.0, seed=None))
    with pytest.raises(BugjaxError, match="active_walls"):
        mb.build([crowded], active_walls=4)
    # Left to itself, build steps as many nearest walls as the most crowded point can touch ...
    assert len(mb.build([crowded]).active_ids) == 6
    assert len(mb.build([crowded, *arenas]).active_ids) == 6
    # ... and the floor of 4 on generated arenas (no point of them is in reach of more).
    assert len(mb.build(arenas).active_ids) == 4
    with pytest.raises(BugjaxError, match="ray method"):
        mb.build(arenas[:1], rays="mjx_sensor")
    with pytest.raises(BugjaxError, match="no arenas"):
        mb.build([])
