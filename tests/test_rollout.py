"""Episodes on real physics, hand-made arenas with known answers, one compiled MJX rollout shared
by every test (module fixture), MuJoCo C for backend parity.

Arenas (each closed by a border wall):
- empty: nothing between start and target;
- box: one 2 x 2 m box across the straight line;
- cup: a U opening toward the start with the target behind it (Com loops inside it);
- doorway: two walls at a corridor entrance copied from generated arena 13, where, with our
  earlier right-sided controller (``OURS``), Alg1/Alg2 meet a stored hit point and reverse (Bug2
  and Com1 go on and succeed);
- wall: one 10 m straight wall for the wall-following band (and repeated FP reversals).
The behaviour batch runs the defaults (the study's code); the variant batch runs per-episode
``ControlParams`` (``OURS`` and single switches) in the same compiled program.
"""

from __future__ import annotations

import dataclasses

import jax
import numpy as np
import pytest

from bugjax._src import metrics as M
from bugjax._src import noise as N
from bugjax._src.control import ALGORITHMS, BUILTIN, ControlParams
from bugjax._src.control import state as S
from bugjax._src.rollout import mjx as R
from bugjax._src.rollout.mujoco import run_episode, run_episodes
from envgen.arena import from_boxes

TICKS = 1200
P = ControlParams()
# Every switch back to ours: the controller before the study-code pass (its doorway arena).
OURS = dataclasses.replace(P, wall_side=1, beta=np.pi / 2 - 0.52, omega_follow=0.3, align_bias=0.0,
                           front_far=100.0, corner_model=1, corner_turn_max=100.0, hit_model=1,
                           hit_margin_bug2=0.1, first_turn=1, wf_start=1, leave_radius_com=0.7,
                           leave_radius_com1=0.7, mline_rotate=1, leave_guard=1, free_box=0.0,
                           mline_model=1, turn_comp=0)
# bug2 with alg1's M-line window and hit margin: alg1 without its memory
BUG2_AS_ALG1 = dataclasses.replace(P, mline_slope_bug2=P.mline_slope_alg1, hit_margin_bug2=P.hit_margin)


def border(size, t=0.1):
    h = size / 2
    return [[0, h - t / 2, h, t / 2], [0, -h + t / 2, h, t / 2], [h - t / 2, 0, t / 2, h], [-h + t / 2, 0, t / 2, h]]


ARENAS = {
    "empty": from_boxes(border(10.0), [-4.0, -4.0], [3.0, 2.5], size=10.0),
    "box": from_boxes(border(10.0) + [[0.0, 0.0, 1.0, 1.0]], [-4.0, -4.0], [4.0, 4.0], size=10.0),
    "cup": from_boxes(border(10.0) + [[1.0, 0.0, 0.05, 2.05], [-0.5, 2.0, 1.5, 0.05], [-0.5, -2.0, 1.5, 0.05]],
                      [-4.0, 0.0], [4.0, -1.0], size=10.0),
    "doorway": from_boxes(border(14.0) + [[-3.45, -5.25, 0.05, 1.75], [-4.55, -2.4, 0.05, 1.0],
                                          [-1.6, -1.45, 3.0, 0.05], [-1.65, -4.2, 0.05, 2.8],
                                          [1.95, -3.45, 5.05, 0.05]],
                          [-5.5, -5.5], [4.0, 4.0], size=14.0),
    "wall": from_boxes(border(14.0) + [[0.0, 0.0, 5.0, 0.05]], [0.0, -1.5], [0.0, 5.0], heading=np.pi / 2,
                       size=14.0),
}
NAMES = list(ARENAS)
LEAVING = ("com", "com1", "bug2", "alg1", "alg2")
# The module's MJX program dispatches to the six study algorithms it runs (ids stay the registry's).
STUDY = BUILTIN.only(("wf",) + LEAVING)

# (arena, algorithm, p_fn) of the behaviour batch: several algorithms and noise levels at once.
EPISODES = (
    [("empty", a, 0.0) for a in ("wf",) + LEAVING]
    + [("box", a, 0.0) for a in LEAVING]
    + [("cup", a, 0.0) for a in ("com", "com1", "alg2", "bug2", "alg1")]
    + [("doorway", a, 0.0) for a in ("alg1", "alg2", "bug2", "com1")]
    + [("doorway", a, 1.0) for a in ("alg1", "alg2")]
    + [("wall", "wf", 0.0), ("box", "wf", 0.0)]
)
BATCH = len(EPISODES)  # every batch of this module has this size: one compiled program

# (arena, algorithm, p_fp, FP model) of the false-positive batch, padded to BATCH.
FP_EPISODES = [("wall", "alg1", 1.0, "tick"), ("wall", "alg1", 1.0, "paper"), ("wall", "alg2", 1.0, "paper"),
               ("doorway", "alg1", 0.05, "paper"), ("doorway", "alg2", 0.05, "paper")]
FP_EPISODES += [("doorway", a, 1.0, m) for a in ("bug2", "com1") for m in ("tick", "paper")]
FP_EPISODES += [("empty", "com", 0.0, "tick")] * (BATCH - len(FP_EPISODES))

# Tick-model runs with p_FP = 0.05 recorded on MuJoCo C with the study-code defaults (re-recorded
# when those replaced ours, and when the corner arc became the side reading + 0.3 m of bc4fee7):
# (arena, algorithm, episode seed) -> (success, ticks, final pose, nonzero (tick, event)).
RECORDED = {
    ("box", "alg1", 1): (True, 522, [3.3056, 3.2881, 0.7783], [
        (64, 7), (172, 1), (179, 10), (183, 11), (184, 10), (197, 11), (198, 10), (203, 6), (240, 9), (241, 11),
        (242, 12), (248, 11), (249, 12), (262, 11), (265, 12), (267, 11), (270, 12), (273, 11), (278, 12), (281, 10),
        (303, 12), (371, 11), (378, 10), (400, 12), (430, 4), (443, 7)]),
    ("doorway", "alg2", 0): (True, 939, [3.3367, 3.2719, 1.0091], [
        (64, 7), (126, 1), (152, 10), (170, 6), (207, 9), (217, 12), (227, 3), (268, 7), (293, 1), (300, 10), (318, 6),
        (355, 9), (401, 11), (417, 10), (434, 12), (551, 11), (563, 10), (582, 12), (637, 10), (721, 11), (722, 10),
        (732, 11), (733, 10), (782, 3), (793, 7)]),
}


@pytest.fixture(scope="module")
def rollout():
    arenas = R.prepare([ARENAS[n] for n in NAMES], wall_slots=12)
    return arenas, R.make_rollout(arenas, TICKS, trajectories=True, registry=STUDY)


@pytest.fixture(scope="module")
def behaviour(rollout):
    arenas, run = rollout
    idx = [NAMES.index(a) for a, _, _ in EPISODES]
    alg = [ALGORITHMS[g] for _, g, _ in EPISODES]
    noise = N.NoiseParams(odometry_sigma=0.0, odometry_model=0, p_fp=0.0, p_fn=np.array([f for *_, f in EPISODES]),
                          distance_sigma=0.0)
    res = run(idx, alg, noise, np.zeros(len(EPISODES), np.int32))
    rows = M.summarise(res.metrics, arenas.optimal[idx])
    records = jax.tree.map(np.asarray, res.records)
    out = {}
    for i, key in enumerate(EPISODES):
        n = rows[i]["ticks"]
        out[key] = (rows[i], jax.tree.map(lambda x: x[i, :n], records))
    return out


@pytest.mark.slow  # a second compile of the module's batch, and 1200 ticks of it
def test_the_batched_program_is_the_single_episode_program_vmapped(rollout):
    """``program`` (one scan over the vmapped tick) against ``vmap`` of ``episode_fn`` (a scan per
    episode, batched by JAX): final states and every tick's record bit for bit, on noisy episodes."""
    from bugjax._src.control import params as CP

    arenas, run = rollout
    idx = np.arange(BATCH, dtype=np.int32) % len(NAMES)
    alg = np.array([ALGORITHMS[g] for _, g, _ in EPISODES], np.int32)
    noise = R.broadcast_noise(N.NoiseParams(odometry_sigma=0.05, odometry_model=0, p_fp=0.02, p_fn=0.1, distance_sigma=0.2),
                              BATCH)
    seeds = np.arange(BATCH, dtype=np.int32)
    side = np.full(BATCH, ControlParams().wall_side, np.int32)
    got = run(idx, alg, noise, seeds, side)
    want = jax.jit(jax.vmap(R.episode_fn(arenas, TICKS, True, S.HIT_CAPACITY, STUDY)))(
        idx, alg, noise, seeds, side, CP.batched(ControlParams(), BATCH, np))
    assert np.asarray(got.metrics.hit_count).sum() > 0  # the episodes meet walls, not only open floor
    for name, a, b in [("final", got.final, want[0]), ("records", got.records, want[1])]:
        for (path, x), y in zip(jax.tree_util.tree_flatten_with_path(a)[0], jax.tree.leaves(b)):
            x, y = np.asarray(x), np.asarray(y)
            assert np.array_equal(x, y, equal_nan=x.dtype.kind == "f"), (name, jax.tree_util.keystr(path))


def get(behaviour, arena, alg, p_fn=0.0):
    return behaviour[(arena, alg, p_fn)]


# (arena, algorithm, p_fn, params name) of the variant batch, padded to BATCH.
PARAMS = {"ours": OURS, "bug2_as_alg1": BUG2_AS_ALG1, "default": P}
VARIANTS = [("doorway", a, 0.0, "ours") for a in ("alg1", "alg2", "bug2", "com1")]
VARIANTS += [("doorway", a, 1.0, "ours") for a in ("alg1", "alg2")]
VARIANTS += [("doorway", "alg1", 1.0, "default"), ("doorway", "bug2", 0.0, "bug2_as_alg1"),
             ("box", "alg1", 1.0, "default"), ("box", "bug2", 0.0, "bug2_as_alg1"), ("wall", "wf", 0.0, "ours")]
VARIANTS += [("empty", "com", 0.0, "default")] * (BATCH - len(VARIANTS))


@pytest.fixture(scope="module")
def variants(rollout):
    arenas, run = rollout
    idx = [NAMES.index(a) for a, *_ in VARIANTS]
    alg = [ALGORITHMS[g] for _, g, _, _ in VARIANTS]
    params = [PARAMS[n] for *_, n in VARIANTS]
    cparams = jax.tree.map(lambda *xs: np.stack(xs), *params)
    noise = N.NoiseParams(odometry_sigma=0.0, odometry_model=0, p_fp=0.0, p_fn=np.array([f for _, _, f, _ in VARIANTS]),
                          distance_sigma=0.0)
    res = run(idx, alg, noise, np.zeros(BATCH, np.int32), side=[p.wall_side for p in params], cparams=cparams)
    rows = M.summarise(res.metrics, arenas.optimal[idx])
    records = jax.tree.map(np.asarray, res.records)
    return {key: (rows[i], jax.tree.map(lambda x: x[i, : rows[i]["ticks"]], records))
            for i, key in enumerate(VARIANTS[:11])}


def test_empty_arena_straight_to_target_and_wf_never_leaves_its_first_wall(behaviour):
    for alg in LEAVING + ("wf",):  # wf, too, turns to the target first (study code)
        row, rec = get(behaviour, "empty", alg)
        assert row["success"] and row["hit_count"] == 0, alg
        assert row["normalised_length"] < 1.05, alg  # a near-straight path (optimal is padded)
        assert row["collision_count"] == 0
    row, rec = get(behaviour, "box", "wf")
    assert not row["success"] and row["hit_count"] == 1
    first = np.argmax(rec.mode == S.WALL_FOLLOWING)
    assert first > 0 and np.all(rec.mode[first:] == S.WALL_FOLLOWING)  # never leaves the wall


def test_every_leaving_algorithm_gets_around_one_box(behaviour):
    for alg in LEAVING:
        row, _ = get(behaviour, "box", alg)
        assert row["success"] and row["hit_count"] >= 1 and row["collision_count"] == 0, alg


def test_com_loops_in_the_cup_while_com1_and_alg2_escape(behaviour):
    row, rec = get(behaviour, "cup", "com")
    assert not row["success"] and row["hit_count"] >= 4  # back into the cup again and again
    hits = rec.pose[np.isin(rec.event, (S.EV_HIT, S.EV_HIT_KNOWN)), :2]
    assert np.all(hits[:, 0] < 1.0) and np.all(np.abs(hits[:, 1]) < 2.0)  # every hit inside the cup
    for alg in ("com1", "alg2"):
        row, _ = get(behaviour, "cup", alg)
        assert row["success"] and row["hit_count"] == 1, alg


def test_bug2_and_alg1_leave_only_on_the_m_line(behaviour):
    leaves = 0
    for (arena, alg, _), (row, rec) in behaviour.items():
        if alg not in ("bug2", "alg1"):
            continue
        a = ARENAS[arena]
        assert not np.any(rec.event == S.EV_LEAVE_FREE)
        at = rec.event == S.EV_LEAVE_MLINE
        leaves += at.sum()
        d0 = a.target - a.start
        dn = a.target - rec.est_xy[at]
        window = P.mline_slope_alg1 if alg == "alg1" else P.mline_slope_bug2
        slope = np.abs(dn[:, 1] / dn[:, 0] - d0[1] / d0[0])
        assert np.all(slope < window), (arena, alg, slope)  # the study's slope window
        assert np.all(dn[:, 0] * d0[0] > 0)  # the target still ahead along x
    assert leaves >= 3


def test_alg1_and_alg2_reverse_at_a_revisited_hit_point(variants):
    for alg in ("alg1", "alg2"):
        row, rec = variants[("doorway", alg, 0.0, "ours")]
        hits = np.nonzero(np.isin(rec.event, (S.EV_HIT, S.EV_HIT_KNOWN)))[0]
        rev = np.nonzero(rec.event == S.EV_REVERSE_KNOWN)[0]
        assert len(rev) >= 1, alg
        t = rev[0]
        earlier = rec.hit_xy[hits[hits < t]]  # hit points recorded before the reversal
        assert len(earlier) >= 2
        near = np.all(np.abs(earlier[:-1] - rec.est_xy[t]) < P.match_box, axis=1)
        assert near.any(), alg  # at a stored (earlier, not the current) hit point
        assert rec.mode[t] == S.ROTATE_180 and rec.side[t] == -1 and rec.side[t - 1] == 1
        ancestor = {"alg1": "bug2", "alg2": "com1"}[alg]
        anc_row, anc_rec = variants[("doorway", ancestor, 0.0, "ours")]
        assert anc_row["success"] and not np.any(anc_rec.event == S.EV_REVERSE_KNOWN)


def test_full_false_negative_rate_makes_alg1_bug2_and_alg2_com1(variants):
    pairs = [(("doorway", "alg1", 1.0, "ours"), ("doorway", "bug2", 0.0, "ours")),
             (("doorway", "alg2", 1.0, "ours"), ("doorway", "com1", 0.0, "ours")),
             # the study's alg1 is bug2 with a tighter M-line window and hit margin, plus the memory
             (("doorway", "alg1", 1.0, "default"), ("doorway", "bug2", 0.0, "bug2_as_alg1")),
             (("box", "alg1", 1.0, "default"), ("box", "bug2", 0.0, "bug2_as_alg1"))]
    for key, ancestor in pairs:
        row, rec = variants[key]
        row0, rec0 = variants[ancestor]
        assert row["success"] == row0["success"] and row["ticks"] == row0["ticks"], key
        np.testing.assert_array_equal(rec.pose, rec0.pose)
        np.testing.assert_array_equal(rec.mode, rec0.mode)
    # ...while at p_FN = 0 the memory changes the episode
    rec0 = variants[("doorway", "bug2", 0.0, "ours")][1]
    assert not np.array_equal(variants[("doorway", "alg1", 0.0, "ours")][1].mode[: len(rec0.mode)], rec0.mode)


def _band(rec):
    gap = np.abs(rec.pose[:, 1]) - 0.05  # centre to the wall's face
    x = rec.pose[:, 0]
    following = (rec.mode == S.WALL_FOLLOWING) & (rec.wf_mode == S.WF_FOLLOW)
    beside = np.abs(x) < 4.3  # along the straight part, not around its ends
    straight = following & beside & (np.arange(len(x)) > np.argmax(following) + 60)
    assert straight.sum() > 200
    return gap[straight]


def test_wall_following_holds_the_band_on_a_long_straight_wall(behaviour, variants):
    lo, hi = P.d_ref - P.t_d, P.d_ref + P.t_d
    # ours: centred on d_ref
    gap = _band(variants[("wall", "wf", 0.0, "ours")][1])
    assert np.all((gap > lo) & (gap < hi)), (gap.min(), gap.max())
    assert abs(np.mean(gap) - P.d_ref) < 0.03
    # the study's: inside the band its alignment test turns away while r_s > r_f cos(beta) - 0.05,
    # so the robot rides the band's outer edge, leaving it only by the slow correction's overshoot
    gap = _band(get(behaviour, "wall", "wf")[1])
    assert np.all((gap > P.d_ref) & (gap < hi + 0.03)), (gap.min(), gap.max())
    assert np.mean(gap) > P.d_ref + 0.05


def test_zero_noise_estimate_is_the_truth(behaviour):
    for row, rec in behaviour.values():
        np.testing.assert_array_equal(rec.est_xy, rec.pose[:, :2])


def test_odometry_error_grows_like_sigma_sqrt_ticks(rollout, behaviour):
    arenas, run = rollout
    sigma = 0.05
    sq, models = [], []
    for half in range(2):  # 2 x BATCH episodes, half along the heading (study), half isotropic
        model = np.arange(BATCH) % 2
        noise = N.NoiseParams(odometry_sigma=sigma, odometry_model=model, p_fp=0.0, p_fn=0.0, distance_sigma=0.0)
        idx = np.full(BATCH, NAMES.index("wall"))
        res = run(idx, np.full(BATCH, ALGORITHMS["wf"]), noise, np.arange(BATCH) + half * BATCH)
        err = np.asarray(res.records.est_xy - res.records.pose[..., :2])
        sq.append(np.sum(err**2, axis=-1))  # (BATCH, T)
        models.append(model)
        step = np.diff(err, axis=1)[model == 0]  # heading model: each tick's draw
        yaw = np.asarray(res.records.pose[..., 2])[model == 0, 1:]
        along = step[..., 0] * np.cos(yaw) + step[..., 1] * np.sin(yaw)
        across = -step[..., 0] * np.sin(yaw) + step[..., 1] * np.cos(yaw)
        assert np.abs(across).max() < 1e-4  # the draw is along the true heading
        assert abs(along.std() / sigma - 1) < 0.03 and abs(along.mean()) < 0.003
        assert abs(np.corrcoef(along[:, 1:].ravel(), along[:, :-1].ravel())[0, 1]) < 0.03
    sq, models = np.concatenate(sq), np.concatenate(models)
    # Each tick adds an independent N(0, sigma) draw along the heading (per axis, isotropic),
    # so E|e_t|^2 = k t sigma^2 with k = 1 (heading) or 2 (isotropic): pooled, normalised means.
    k = np.where(models == 0, 1.0, 2.0)[:, None]
    for t in (100, 400, 1100):
        ratio = np.mean(sq[:, t] / (k[:, 0] * t * sigma**2))
        assert 0.5 < ratio < 1.55, (t, ratio)
    growth = np.sqrt(np.mean(sq[:, 1100] / k[:, 0]) / np.mean(sq[:, 100] / k[:, 0]))
    assert 2.3 < growth < 4.6  # sqrt(11) = 3.3
    # the behaviour batch and these (other algorithms, noise levels, seeds): one program
    assert run.jitted._cache_size() == 1


@pytest.fixture(scope="module")
def fp_batch(rollout):
    arenas, run = rollout
    idx = [NAMES.index(a) for a, *_ in FP_EPISODES]
    alg = [ALGORITHMS[g] for _, g, _, _ in FP_EPISODES]
    noise = N.NoiseParams(p_fp=np.array([p for *_, p, _ in FP_EPISODES]),
                          fp_model=np.array([N.FP_MODELS[m] for *_, m in FP_EPISODES]))
    res = run(idx, alg, noise, np.zeros(BATCH, np.int32))
    rows = M.summarise(res.metrics, arenas.optimal[idx])
    records = jax.tree.map(np.asarray, res.records)
    assert run.jitted._cache_size() == 1  # the FP model is data: the same program
    return {key: (rows[i], jax.tree.map(lambda x: x[i, : rows[i]["ticks"]], records))
            for i, key in enumerate(FP_EPISODES)}


def test_paper_fp_model_reverses_again_and_again_on_one_wall(fp_batch):
    row, rec = fp_batch[("wall", "alg1", 1.0, "tick")]
    assert np.sum(rec.event == S.EV_REVERSE_FP) == 1 and row["hit_count"] == 1  # once per obstacle
    for alg in ("alg1", "alg2"):
        row, rec = fp_batch[("wall", alg, 1.0, "paper")]
        fp = np.nonzero(rec.event == S.EV_REVERSE_FP)[0]
        assert len(fp) >= 3 and row["hit_count"] == 1, (alg, len(fp))  # many reversals, same obstacle
        assert not row["success"]
        assert np.all(np.diff(rec.side[fp]) != 0)  # each flips the direction


def test_paper_fp_draws_act_only_on_every_tenth_tick(fp_batch):
    seen = 0
    for (arena, alg, p, model), (row, rec) in fp_batch.items():
        if model == "paper":
            ticks = rec.tick[rec.event == S.EV_REVERSE_FP]
            assert np.all(ticks % N.FP_PERIOD == 0), (arena, alg, ticks)
            seen += len(ticks)
    assert seen >= 6


def test_fp_models_leave_algorithms_without_memory_alone(behaviour, fp_batch):
    for alg in ("bug2", "com1"):
        row0, rec0 = get(behaviour, "doorway", alg)
        for model in ("tick", "paper"):
            row, rec = fp_batch[("doorway", alg, 1.0, model)]
            keys = ("success", "ticks", "hit_count")
            assert [row[k] for k in keys] == [row0[k] for k in keys], (alg, model)
            np.testing.assert_array_equal(rec.pose, rec0.pose)
            np.testing.assert_array_equal(rec.event, rec0.event)


PARITY = [("box", "bug2"), ("box", "com"), ("cup", "alg2"), ("doorway", "alg1")]


@pytest.fixture(scope="module")
def c_runs(lockstep):
    """The module's MuJoCo C episodes, run together in lockstep (each as run alone): the recorded
    tick-FP runs, keyed (arena, algorithm, seed), and the noise-free parity runs, (arena, algorithm)."""
    keys = list(RECORDED) + PARITY
    items = [(ARENAS[a], g, N.make_noise(p_fp=0.05), seed) for a, g, seed in RECORDED]
    items += [(ARENAS[a], g, None, 0) for a, g in PARITY]
    return dict(zip(keys, lockstep(items, ticks=TICKS)))


@pytest.mark.parametrize("arena, alg, seed", list(RECORDED))
def test_tick_fp_model_is_the_recorded_behaviour(c_runs, arena, alg, seed):
    success, ticks, final, events = RECORDED[(arena, alg, seed)]
    c = c_runs[(arena, alg, seed)]
    assert (c.summary["success"], c.summary["ticks"]) == (success, ticks)
    nz = np.nonzero(c.records.event)[0]
    assert [(int(t), int(c.records.event[t])) for t in nz] == events
    assert np.abs(c.records.pose[-1] - final).max() < 1e-3
    assert S.EV_REVERSE_FP in [e for _, e in events]  # an FP acted


@pytest.mark.parametrize("arena, alg", PARITY)
def test_mujoco_c_and_mjx_run_the_same_episode(behaviour, c_runs, arena, alg):
    row, rec = get(behaviour, arena, alg)
    c = c_runs[(arena, alg)]
    assert c.summary["success"] == row["success"] and c.summary["hit_count"] == row["hit_count"]
    assert len(c.records.mode) == len(rec.mode)
    np.testing.assert_array_equal(c.records.mode, rec.mode)
    # the same mode changes in the same order; a threshold crossing may fall one tick apart
    # (float32 MJX vs float64 C: the slow wall-following correction grazes its thresholds)
    ec, em = np.nonzero(c.records.event)[0], np.nonzero(rec.event)[0]
    np.testing.assert_array_equal(c.records.event[ec], rec.event[em])
    assert np.abs(ec - em).max() <= 2
    # a toggle of the 0.052 rad/s correction a tick apart bends the path by 0.005 rad: after 1200
    # ticks along walls the two backends are up to ~0.1 m apart on the same route
    assert np.abs(rec.pose[:, :2] - c.records.pose[:, :2]).max() < 0.15


@pytest.mark.slow  # the MuJoCo C batch is checked against the runner by the engine's mujoco backend test
def test_mujoco_c_lockstep_batch_runs_each_episode_as_alone():
    """Episodes run in lockstep (one batched controller call per tick) end exactly as run alone,
    the one that reaches its target early included: its physics stops and its state freezes
    while the others go on."""
    names = ["empty", "box", "cup"]
    algs, seeds = ["com", "bug2", "alg2"], [0, 5, 2]
    noise = N.NoiseParams(**{f.name: np.stack([np.asarray(getattr(p, f.name)) for p in (
        N.make_noise(), N.make_noise(odometry_sigma=0.05), N.make_noise(p_fp=0.02, distance_sigma=0.3))])
        for f in dataclasses.fields(N.NoiseParams)})
    together = run_episodes([ARENAS[n] for n in names], algs, noise, seeds, ticks=400, records=True)
    ticks = [r.summary["ticks"] for r in together]
    assert together[0].summary["success"] and ticks[0] < min(ticks[1:])  # one ends first
    for i, (name, alg) in enumerate(zip(names, algs)):
        alone = run_episode(ARENAS[name], alg, jax.tree.map(lambda x: x[i], noise), seeds[i], ticks=400)
        np.testing.assert_equal(together[i].summary, alone.summary)  # NaN fields equal too
        np.testing.assert_array_equal(together[i].records.pose, alone.records.pose)
        np.testing.assert_array_equal(together[i].records.event, alone.records.event)
