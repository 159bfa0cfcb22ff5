"""Every registered algorithm under every noise model at once against its noise-free episode: the
estimate drifts, the distance and the ranges read noisy, the path changes; reproducible from its
seeds, and (for TangentBug and I-Bug) moved by each kind of noise. MuJoCo C episodes run in
lockstep (the ``lockstep`` fixture), and (slow) one MJX program for a noisy batch mixing them all."""

from __future__ import annotations

import jax
import numpy as np
import pytest

from bugjax._src import metrics as M
from bugjax._src import noise as N
from bugjax._src.robot import RANGE_MAX
from bugjax._src.control import BUILTIN
from envgen.arena import from_boxes

TICKS = 250


def border(size, t=0.1):
    h = size / 2
    return [[0, h - t / 2, h, t / 2], [0, -h + t / 2, h, t / 2], [h - t / 2, 0, t / 2, h], [-h + t / 2, 0, t / 2, h]]


BOX = from_boxes(border(10.0) + [[0.0, 0.0, 1.0, 1.0]], [-4.0, 0.3], [4.0, 0.3], size=10.0)
EXACT = N.make_noise()
ODOMETRY_SIGMA, DISTANCE_SIGMA, RANGE_SIGMA = 0.05, 0.5, 0.05
ALL = N.make_noise(ODOMETRY_SIGMA, "heading", p_fp=0.02, p_fn=0.3, distance_sigma=DISTANCE_SIGMA, range_sigma=RANGE_SIGMA,
                   range_dropout=0.05, range_spurious=0.02)
KINDS = {
    "distance": N.make_noise(distance_sigma=0.5),
    "heading": N.make_noise(0.05, "heading"),
    "isotropic": N.make_noise(0.05, "isotropic"),
    "paper_fp": N.make_noise(0.05, "isotropic", p_fp=0.05, p_fn=0.5, distance_sigma=0.3, fp_model="paper"),
}
ENCODERS = N.make_noise(odometry_model="encoders", wheel_radius_mismatch=0.03, encoder_ticks=100)
EXACT_ENCODERS = N.make_noise(odometry_model="encoders")
NEW = ("tangentbug", "ibug")


MODELS = dict(exact=EXACT, all=ALL, encoders=ENCODERS, exact_encoders=EXACT_ENCODERS, **KINDS)
# The planar episodes of this module (algorithm, noise, seed), run together in lockstep.
PLANAR = ([(a, n, 1) for a in BUILTIN.names for n in ("exact", "all")]
          + [(a, n, 1) for a in NEW for n in KINDS] + [(a, "all", 2) for a in NEW])


@pytest.fixture(scope="module")
def planar(lockstep):
    runs = lockstep([(BOX, a, MODELS[n], seed) for a, n, seed in PLANAR], ticks=TICKS)
    return {key: r.records for key, r in zip(PLANAR, runs)}


# The wheeled robot's episodes, in a lockstep batch of their own.
WHEELED = [(a, n, 1) for a in NEW for n in ("exact_encoders", "encoders")]


@pytest.fixture(scope="module")
def wheeled(lockstep):
    runs = lockstep([(BOX, a, MODELS[n], seed) for a, n, seed in WHEELED], ticks=TICKS, robot="wheeled")
    return {key: r.records for key, r in zip(WHEELED, runs)}


@pytest.fixture(scope="module")
def episode(planar, wheeled):
    """``episode(alg, noise, seed=1, robot="planar")``: the records of one MuJoCo C episode in BOX,
    ``noise`` a name of ``MODELS``, from the module's lockstep batches."""
    def get(alg, noise, seed=1, robot="planar"):
        return (planar if robot == "planar" else wheeled)[(alg, noise, seed)]

    return get


def finite(rec):
    return all(np.isfinite(np.asarray(x, np.float64)).all() for x in (rec.pose, rec.est_xy, rec.command, rec.distance))


def _second_difference(rec):
    """Median ``|r[t+1] - 2 r[t] + r[t-1]|`` of the rays that return at three ticks in a row: about
    0 for exact readings of a smooth path, ``0.67 sqrt(6) range_sigma`` for noisy ones."""
    r = np.asarray(rec.ranges, np.float64)
    back = (r[2:] < RANGE_MAX) & (r[1:-1] < RANGE_MAX) & (r[:-2] < RANGE_MAX)
    assert back.sum() > 300  # the robot sees the walls for a good part of the episode
    return np.median(np.abs(r[2:] - 2 * r[1:-1] + r[:-2])[back])


@pytest.mark.parametrize("alg", BUILTIN.names)
def test_every_algorithm_under_all_noise_at_once_drifts_reads_noisy_and_goes_elsewhere(episode, alg):
    """All noise at once, fixed seeds, against the noise-free episode: the estimate drifts from the
    truth and accumulates (order ``sigma sqrt(ticks)``), the distance reads
    ``N(|estimate - target|, distance_sigma)``, the ranges jitter by the range sigma, and the robot
    takes another path; the noise-free run has none of it."""
    exact, noisy = episode(alg, "exact"), episode(alg, "all")
    assert finite(noisy) and len(noisy.tick) > 200

    def drift(rec):
        return np.linalg.norm(np.asarray(rec.est_xy, np.float64) - np.asarray(rec.pose, np.float64)[:, :2], axis=1)

    def distance_error(rec):
        est = np.asarray(rec.est_xy, np.float64)
        return np.asarray(rec.distance, np.float64) - np.linalg.norm(est - np.asarray(BOX.target), axis=1)

    walk = ODOMETRY_SIGMA * np.sqrt(len(noisy.tick))
    assert drift(exact).max() < 1e-5 and 0.3 * walk < drift(noisy).max() < 3 * walk
    assert drift(noisy)[:25].mean() < 0.5 * drift(noisy)[-50:].mean()  # it accumulates
    assert np.abs(distance_error(exact)).max() < 1e-4
    err = distance_error(noisy)
    assert abs(err.mean()) < 0.1 and 0.8 * DISTANCE_SIGMA < err.std() < 1.2 * DISTANCE_SIGMA
    assert _second_difference(exact) < 0.01
    assert 0.5 < _second_difference(noisy) / (0.6745 * np.sqrt(6) * RANGE_SIGMA) < 1.5
    m = min(len(exact.tick), len(noisy.tick))
    assert np.abs(np.asarray(noisy.pose[:m]) - np.asarray(exact.pose[:m]))[:, :2].max() > 0.1


@pytest.mark.parametrize("alg", NEW)
def test_new_algorithms_are_reproducible_and_moved_by_each_noise(episode, lockstep, alg):
    base = episode(alg, "exact")
    again = episode(alg, "all")
    other = lockstep([(BOX, alg, ALL, 1)], ticks=TICKS)[0].records  # again, alone in its batch
    assert np.array_equal(again.pose, other.pose) and np.array_equal(again.event, other.event)
    assert not np.array_equal(episode(alg, "all", seed=2).pose, again.pose)  # another seed, other draws
    n = len(base.tick)
    for kind, noise in KINDS.items():
        rec = episode(alg, kind)
        assert finite(rec), kind
        m = min(n, len(rec.tick))
        path = "pose" if alg == "tangentbug" or float(noise.distance_sigma) > 0 else "est_xy"
        # I-Bug reads odometry only through the bearing after a leave (its beacon is read at the true
        # position): its path needs no change from drift in these ticks, its estimate does
        assert not np.allclose(getattr(rec, path)[:m], getattr(base, path)[:m], atol=1e-4), kind


@pytest.mark.parametrize("alg", NEW)
def test_new_algorithms_on_the_wheeled_robot_with_encoder_odometry(episode, alg):
    exact = episode(alg, "exact_encoders", robot="wheeled")
    rec = episode(alg, "encoders", robot="wheeled")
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
    bug = ids != BUILTIN.id("policy")
    assert all(np.array_equal(x[bug], y[bug]) for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(r)))  # layout-free
    # the policy's batched matmuls round in float32 by where a row sits: the same episode to 1e-4
    assert np.array_equal(a.success[~bug], r.success[~bug]) and np.array_equal(a.ticks[~bug], r.ticks[~bug])
    np.testing.assert_allclose(a.path_length[~bug], r.path_length[~bug], rtol=1e-4)
    rows = M.summarise(first.metrics, arenas.optimal[[0] * b])
    assert all(np.isfinite(row["path_length"]) for row in rows)
    new = np.isin(ids, [BUILTIN.id(n) for n in NEW])
    moved = np.asarray(first.final.prev_xy) != np.asarray(exact.final.prev_xy)
    assert moved[new].any(axis=1).all()
