"""Every registered algorithm under every noise model: finite, reproducible from its seeds, and (for
TangentBug and I-Bug) moved by each kind of noise; MuJoCo C with the runner's one compiled tick,
and (slow) one MJX program for a noisy batch mixing them all."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from bugjax._src import metrics as M
from bugjax._src import noise as N
from bugjax._src.control import BUILTIN
from bugjax._src.rollout.mujoco import run_episode
from envgen.arena import from_boxes

TICKS = 250


def border(size, t=0.1):
    h = size / 2
    return [[0, h - t / 2, h, t / 2], [0, -h + t / 2, h, t / 2], [h - t / 2, 0, t / 2, h], [-h + t / 2, 0, t / 2, h]]


BOX = from_boxes(border(10.0) + [[0.0, 0.0, 1.0, 1.0]], [-4.0, 0.3], [4.0, 0.3], size=10.0)
EXACT = N.make_noise()
ALL = N.make_noise(0.05, "heading", p_fp=0.02, p_fn=0.3, distance_sigma=0.5)
KINDS = {
    "distance": N.make_noise(distance_sigma=0.5),
    "heading": N.make_noise(0.05, "heading"),
    "isotropic": N.make_noise(0.05, "isotropic"),
    "paper_fp": N.make_noise(0.05, "isotropic", p_fp=0.05, p_fn=0.5, distance_sigma=0.3, fp_model="paper"),
}
ENCODERS = N.make_noise(odometry_model="encoders", wheel_radius_mismatch=0.03, encoder_ticks=100)
NEW = ("tangentbug", "ibug")


def episode(alg, noise, seed=1, robot="planar"):
    r = run_episode(BOX, alg, noise=noise, episode_seed=seed, ticks=TICKS, robot=robot)
    return r.records


def finite(rec):
    return all(np.isfinite(np.asarray(x, np.float64)).all() for x in (rec.pose, rec.est_xy, rec.command, rec.distance))


@pytest.mark.parametrize("alg", BUILTIN.names)
def test_every_algorithm_runs_finite_under_all_noise_at_once(alg):
    rec = episode(alg, ALL)
    assert len(rec.tick) > 100 and finite(rec)


@pytest.mark.parametrize("alg", NEW)
def test_new_algorithms_are_reproducible_and_moved_by_each_noise(alg):
    base = episode(alg, EXACT)
    again, other = episode(alg, ALL), episode(alg, ALL)
    assert np.array_equal(again.pose, other.pose) and np.array_equal(again.event, other.event)
    assert not np.array_equal(episode(alg, ALL, seed=2).pose, again.pose)  # another seed, other draws
    n = len(base.tick)
    for kind, noise in KINDS.items():
        rec = episode(alg, noise)
        assert finite(rec), kind
        m = min(n, len(rec.tick))
        path = "pose" if alg == "tangentbug" or float(noise.distance_sigma) > 0 else "est_xy"
        # I-Bug reads odometry only through the bearing after a leave (its beacon is read at the true
        # position): its path needs no change from drift in these ticks, its estimate does
        assert not np.allclose(getattr(rec, path)[:m], getattr(base, path)[:m], atol=1e-4), kind


@pytest.mark.parametrize("alg", NEW)
def test_new_algorithms_on_the_wheeled_robot_with_encoder_odometry(alg):
    exact = episode(alg, N.make_noise(odometry_model="encoders"), robot="wheeled")
    rec = episode(alg, ENCODERS, robot="wheeled")
    assert finite(rec) and finite(exact)
    m = min(len(rec.tick), len(exact.tick))
    assert not np.allclose(rec.est_xy[:m], exact.est_xy[:m], atol=1e-3)


@pytest.mark.slow
def test_one_mjx_program_runs_a_noisy_batch_of_every_algorithm():
    from bugjax._src.rollout import mjx as R

    arenas = R.prepare([BOX], wall_slots=8)
    run = R.make_rollout(arenas, 300)
    ids = np.array([BUILTIN.id(a) for a in BUILTIN.names] * 2, np.int32)
    b = len(ids)
    noise = N.NoiseParams(odometry_sigma=np.full(b, 0.05), odometry_model=np.tile([0, 1], b // 2), p_fp=np.full(b, 0.02),
                          p_fn=np.full(b, 0.3), distance_sigma=np.full(b, 0.5), fp_model=np.repeat([0, 1], b // 2))
    seeds = np.arange(b, dtype=np.int32)
    first = run(np.zeros(b, np.int32), ids, noise, seeds)
    flipped = N.NoiseParams(**{k: np.asarray(v)[::-1].copy() for k, v in vars(R.broadcast_noise(noise, b)).items()})
    again = run(np.zeros(b, np.int32), ids[::-1].copy(), flipped, seeds[::-1].copy())
    exact = run(np.zeros(b, np.int32), ids, N.NoiseParams(), seeds)
    assert run.jitted._cache_size() == 1  # one compile for every mix, order and noise
    a = jax.tree.map(np.asarray, first.final.metrics)
    r = jax.tree.map(lambda x: np.asarray(x)[::-1], again.final.metrics)
    assert all(np.array_equal(x, y) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(r)))  # layout-free
    rows = M.summarise(first.metrics, arenas.optimal[[0] * b])
    assert all(np.isfinite(row["path_length"]) for row in rows)
    new = np.isin(ids, [BUILTIN.id(n) for n in NEW])
    moved = np.asarray(first.final.prev_xy) != np.asarray(exact.final.prev_xy)
    assert moved[new].any(axis=1).all()
