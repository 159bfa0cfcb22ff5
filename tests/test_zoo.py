"""The survey's algorithms beyond the study's six (Bug1, DistBug, Rev1, Rev2) and the fused loop
detection: their defining rules on synthetic readings (one compiled step) and on hand-made
arenas (MuJoCo C, one module fixture), and all eleven in one compiled MJX batch under noise.

Arenas (each closed by a border wall):
- box: one 2 x 2 m box, the target a little off the start's line, so that Bug1's closest point
  Q lies more than half its loop on (it goes back the other way);
- ring: the target inside a closed square (built open, then closed: ``from_boxes`` refuses an
  unreachable target), so Bug1 must find it unreachable;
- wall: a 5 m wall across the way with the target 2 m behind it; DistBug sees the target past
  the wall's end, Bug2 goes on to the M-line (``wall_mirror``: approached from the other side);
- two: two short walls in a row on the start-target line (Rev1/Rev2 alternate between them);
- diag: test_rollout's box across the diagonal (false positives on the way round it).
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax._src import metrics as M
from bugjax._src import noise as N
from bugjax._src import robot
from bugjax._src.control import BUILTIN, ControlParams, init_state, make_obs
from bugjax._src.control import state as S
from bugjax._src.rollout import mjx as R
from envgen.arena import from_boxes

from conftest import STEP_BATCH, stacked, step_program

P = ControlParams()
NEW = ("bug1", "distbug", "rev1", "rev2", "fused")
TARGET = np.array([10.0, 0.0])
KEY = jax.random.PRNGKey(0)
STEP = step_program()
EV = {name: code for code, name in enumerate(BUILTIN.events)}


def border(size, t=0.1):
    h = size / 2
    return [[0, h - t / 2, h, t / 2], [0, -h + t / 2, h, t / 2], [h - t / 2, 0, t / 2, h], [-h + t / 2, 0, t / 2, h]]


RING = [[2.0, 1.0, 1.05, 0.05], [2.0, -1.0, 1.05, 0.05], [1.0, 0.0, 0.05, 1.0], [3.0, 0.0, 0.05, 1.0]]
ARENAS = {
    "box": from_boxes(border(10.0) + [[0.0, 0.0, 1.0, 1.0]], [-4.0, -0.3], [4.0, 0.6], size=10.0),
    "ring": dataclasses.replace(from_boxes(border(10.0) + RING[:3], [-3.0, 0.0], [2.0, 0.0], size=10.0),
                                walls=np.array(border(10.0) + RING, float)),
    "wall": from_boxes(border(10.0) + [[0.5, 0.0, 2.5, 0.05]], [-1.5, -2.0], [0.0, 2.0], size=10.0),
    "wall_mirror": from_boxes(border(10.0) + [[-0.5, 0.0, 2.5, 0.05]], [1.5, -2.0], [0.0, 2.0], size=10.0),
    "two": from_boxes(border(12.0) + [[-2.0, 0.0, 0.05, 1.0], [2.0, 0.0, 0.05, 1.0]], [-4.5, 0.1], [4.5, -0.1],
                      size=12.0),
    "diag": from_boxes(border(10.0) + [[0.0, 0.0, 1.0, 1.0]], [-4.0, -4.0], [4.0, 4.0], size=10.0),
}
FP_PAPER = N.make_noise(p_fp=1.0, fp_model="paper")
# (arena, algorithm, noise name) of the MuJoCo C episodes.
NOISE = {"none": N.make_noise(), "fp": FP_PAPER}
EPISODES = [("box", "bug1", "none"), ("ring", "bug1", "none"), ("wall", "distbug", "none"), ("wall", "bug2", "none"),
            ("wall_mirror", "distbug", "none"), ("wall_mirror", "bug2", "none"), ("two", "rev1", "none"),
            ("two", "rev2", "none"), ("two", "alg1", "none"), ("diag", "alg2", "fp"), ("diag", "fused", "fp")]


@pytest.fixture(scope="module")
def episodes(lockstep):
    """The MuJoCo C episodes, run in lockstep (each as run alone)."""
    runs = lockstep([(ARENAS[a], alg, NOISE[n], 0) for a, alg, n in EPISODES], ticks=2500)
    return dict(zip(EPISODES, runs))


def events(result, name):
    """Ticks at which the event ``name`` was recorded."""
    return np.nonzero(result.records.event == EV[name])[0]


def hits(result):
    return np.nonzero(np.isin(result.records.event, (S.EV_HIT, S.EV_HIT_KNOWN)))[0]


# --- Bug1 -------------------------------------------------------------------------------------

def test_bug1_goes_all_the_way_round_then_back_to_q_the_shorter_way_and_leaves_there(episodes):
    r = episodes[("box", "bug1", "none")]
    assert r.summary["success"] and not r.summary["stopped"] and r.summary["hit_count"] == 1
    rec = r.records
    (hit,) = hits(r)
    (back,) = events(r, "back at H: to Q the shorter way (reversing)")
    (leave,) = events(r, "Q reached after a full loop")
    assert hit < back < leave
    xy = rec.pose[:, :2]
    step_len = np.r_[0.0, np.hypot(*np.diff(xy, axis=0).T)]
    loop = step_len[hit + 1:back + 1].sum()
    assert loop > 4 * 2.0  # all the way round the 2 x 2 m box (the path keeps d_ref off it)
    assert np.linalg.norm(xy[back] - xy[hit]) < 0.8  # the loop closed at H
    # Q: where the measured distance was smallest on the loop; it leaves there, after going back
    # the shorter way (less than half the loop), and its path on the obstacle is longer than the loop
    q = hit + np.argmin(rec.distance[hit:back + 1])
    assert np.linalg.norm(xy[leave] - xy[q]) < P.match_box  # the way back rounds the corners otherwise
    assert step_len[back + 1:leave + 1].sum() < loop / 2
    assert step_len[hit + 1:leave + 1].sum() > loop
    assert rec.side[back + 1] == -rec.side[hit]  # it went back


def test_bug1_finds_an_enclosed_target_unreachable_and_stops(episodes):
    r = episodes[("ring", "bug1", "none")]
    rec = r.records
    assert not r.summary["success"] and r.summary["stopped"] and r.summary["ticks"] == len(rec.tick) < 2500
    (leave,) = events(r, "Q reached after a full loop")  # one loop, then stopped
    assert rec.event[-1] == EV["way to target blocked at Q: unreachable, stopped"]
    assert rec.mode[-1] == S.STOPPED and np.all(rec.command[-1] == 0)
    assert np.linalg.norm(rec.pose[-1, :2] - rec.pose[leave, :2]) < P.leave_min_dist
    assert r.summary["path_length"] > 4 * 2.0 and np.isfinite(r.summary["final_distance"])


# --- DistBug ----------------------------------------------------------------------------------

def test_distbug_leaves_past_the_wall_end_long_before_bug2_reaches_the_m_line(episodes):
    # both go the same way (toward the wall's end at x = 3), see the next test
    dist, bug2 = episodes[("wall", "distbug", "none")], episodes[("wall", "bug2", "none")]
    assert dist.summary["success"] and bug2.summary["success"]
    (d_leave,) = events(dist, "d(x,T) - F <= d_min - Step, or target visible")
    (b_leave,) = events(bug2, "on the M-line, closer than the hit point")
    assert d_leave + 40 < b_leave  # 4 s earlier
    assert abs(dist.records.pose[d_leave, 0] - 3.0) < 0.8  # at the wall's end
    assert abs(bug2.records.pose[b_leave, 0]) < 1.0  # on the M-line, near x = 0
    assert dist.summary["path_length"] < bug2.summary["path_length"] - 0.5


def test_distbug_takes_its_direction_from_the_wall_slope(episodes):
    # approached from the left the wall recedes to the right: wall on the left (-1), and mirrored
    # (there the smaller turn is the long way round, the weakness of paper Fig. 4(a)); Bug2 keeps
    # the run's direction (-1) in both
    for arena, want in (("wall", -1), ("wall_mirror", 1)):
        r = episodes[(arena, "distbug", "none")]
        (hit,) = hits(r)
        assert r.records.side[hit] == want, arena
        b = episodes[(arena, "bug2", "none")]
        assert b.records.side[hits(b)[0]] == -1


def _state(alg, **changes):
    st = init_state(BUILTIN.id(alg), (0.0, 0.0), TARGET)
    out = {}
    for k, v in changes.items():
        if k in st.extra.get(alg, {}):
            extra = out.setdefault("extra", {**st.extra, alg: dict(st.extra[alg])})
            extra[alg][k] = jnp.asarray(v, st.extra[alg][k].dtype)
        else:
            out[k] = jnp.asarray(v, getattr(st, k).dtype)
    return dataclasses.replace(st, **out)


def _obs(ranges, xy=(0.0, 0.0), yaw=0.0, distance=None, noise=None):
    xy = np.asarray(xy, np.float32)
    d = float(np.linalg.norm(TARGET - xy)) if distance is None else distance
    return make_obs(jnp.asarray(ranges, jnp.float32), jnp.asarray(xy), yaw, jnp.asarray(TARGET, jnp.float32), d,
                    noise=noise)


def _step(items, params=P):
    """One vmapped step of (state, obs) pairs, padded to conftest's ``STEP_BATCH`` (one compile, the
    program of ``step_batch``)."""
    n = len(items)
    items = list(items) + [items[0]] * (STEP_BATCH - n)
    st, ob = stacked([s for s, _ in items]), stacked([o for _, o in items])
    new, _ = STEP(params, st, ob, jnp.stack([KEY] * len(items)))
    return [jax.tree.map(lambda x: np.asarray(x[i]), new) for i in range(n)]


def _wall(normal, dist):
    """Perimeter ranges (22,) of one infinite straight wall (normal angle, robot frame)."""
    out = np.full(robot.N_RAYS, robot.RANGE_MAX)
    n = np.array([np.cos(normal), np.sin(normal)])
    for i, a in enumerate(robot.RAY_ANGLES):
        c = np.array([np.cos(a), np.sin(a)]) @ n
        if c > 1e-9:
            out[i] = min(out[i], (dist - robot.BODY_RADIUS * c) / c)
    return np.minimum(out, robot.RANGE_MAX)


def test_distbug_leave_rule_at_its_boundary():
    free = np.full(robot.N_RAYS, robot.RANGE_MAX)  # F = 2.085 m toward the target straight ahead
    follow = dict(mode=S.WALL_FOLLOWING, wf_mode=S.WF_FOLLOW, d_min=5.0)
    # d - F <= d_min - Step: 6.0 - 2.085 <= 4.3 leaves; 6.7 - 2.085 > 4.3 does not; target
    # behind (F = 0): 4.2 <= 4.3 leaves, 4.4 does not; visible (F >= d) leaves though
    # 2.0 - 2.085 > 0.5 - 0.7
    cases = [(6.0, 0.0, 5.0, True), (6.7, 0.0, 5.0, False), (4.2, np.pi, 5.0, True), (4.4, np.pi, 5.0, False),
             (2.0, 0.0, 0.5, True), (6.0, 0.0, 4.0, False)]
    new = _step([(_state("distbug", **{**follow, "d_min": dm}), _obs(free, yaw=yaw, distance=d))
                 for d, yaw, dm, _ in cases])
    assert [bool(n.mode == S.ROTATE_TO_TARGET) for n in new] == [c[-1] for c in cases]
    # a longer Step leaves later
    late = _step([(_state("distbug", **follow), _obs(free, distance=6.0))], dataclasses.replace(P, distbug_step=1.5))
    assert late[0].mode == S.WALL_FOLLOWING


# --- Rev1 / Rev2 ------------------------------------------------------------------------------

def test_rev1_and_rev2_alternate_between_two_new_obstacles_and_alg1_does_not(episodes):
    for alg in ("rev1", "rev2", "alg1"):
        r = episodes[("two", alg, "none")]
        assert r.summary["success"], alg
        new = np.nonzero(r.records.event == S.EV_HIT)[0]
        sides = [int(r.records.side[h]) for h in new]
        assert len(sides) >= 2, alg
        want = [-1] * len(sides) if alg == "alg1" else [(-1) ** (k + 1) for k in range(len(sides))]
        assert sides == want, alg


def test_rev_reverses_the_direction_remembered_at_a_stored_hit_point():
    ahead = _wall(0.0, 0.45)  # a wall ahead: a hit
    stored = dict(mode=S.FORWARD, hits=np.array([[1.0, 0.0]] + [[0.0, 0.0]] * 31), n_hits=1, side=-1, init_side=-1)
    remembered_right = np.r_[1, np.zeros(31)]  # the direction used at that hit point: +1
    new = _step([
        (_state("rev1", **stored, dirs=remembered_right), _obs(ahead, xy=(1.1, 0.0))),
        (_state("rev2", **stored, dirs=remembered_right), _obs(ahead, xy=(1.1, 0.0))),
        (_state("alg1", **stored), _obs(ahead, xy=(1.1, 0.0))),
        (_state("rev1", **stored, n_new=1), _obs(ahead, xy=(5.0, 0.0))),  # a new hit point, the 2nd
    ])
    assert [int(n.event) for n in new[:3]] == [S.EV_HIT_KNOWN] * 3
    assert int(new[0].side) == -1 and int(new[1].side) == -1  # the reverse of the remembered +1
    assert int(new[2].side) == 1  # Alg1: the reverse of the current direction
    assert int(new[3].event) == S.EV_HIT and int(new[3].side) == 1  # alternated from the initial -1


# --- Fused ------------------------------------------------------------------------------------

def test_fused_confirms_recognitions_by_the_distance_memory():
    ahead = _wall(0.0, 0.45)
    stored = dict(mode=S.FORWARD, hits=np.array([[1.0, 0.0]] + [[0.0, 0.0]] * 31), n_hits=1)
    fused = dict(stored, d_mem=np.r_[9.0, np.zeros(31)], n_mem=1)
    cases = [
        ("fused", fused, (1.1, 0.0), 9.0, 0.0, S.EV_HIT_KNOWN),  # both memories agree
        ("fused", fused, (1.1, 0.0), 5.0, 0.0, S.EV_HIT),  # the distance contradicts: vetoed
        ("alg2", stored, (1.1, 0.0), 5.0, 0.0, S.EV_HIT_KNOWN),
        ("fused", dict(fused, var=1.0), (1.1, 0.0), 5.0, 0.0, S.EV_HIT_KNOWN),  # noisy distance: not trusted
        ("fused", fused, (1.7, 0.0), 9.0, 1.0, S.EV_HIT_KNOWN),  # FN caught
        ("alg2", stored, (1.7, 0.0), 9.0, 1.0, S.EV_HIT),
    ]
    for alg, changes, xy, d, p_fn, want in cases:
        noise = N.make_noise(p_fn=p_fn)
        (new, *_) = _step([(_state(alg, **changes), _obs(ahead, xy=xy, distance=d, noise=noise))])
        assert int(new.event) == want, (alg, xy, d)


def test_fused_ignores_false_positives_that_alg2_reverses_on(episodes):
    # the paper FP model at p_FP = 1: a false positive every second; Alg2 turns back and forth on
    # the spot, the fused bug has no stored distance that agrees and goes round
    alg2, fused = episodes[("diag", "alg2", "fp")], episodes[("diag", "fused", "fp")]
    assert len(events(alg2, "false-positive recognition: reversing")) >= 10 and not alg2.summary["success"]
    assert len(events(fused, "false-positive recognition: reversing")) == 0 and fused.summary["success"]


# --- all eleven in one compiled batch, under noise ----------------------------------------------

BATCH_ALGS = BUILTIN.names  # every registered algorithm


@pytest.fixture(scope="module")
def mixed():
    arenas = R.prepare([ARENAS["box"], ARENAS["two"]], wall_slots=8)
    return arenas, R.make_rollout(arenas, 500)


def _noisy(b):
    """Per-episode noise of every model: odometry heading/isotropic, FP tick/paper, FN, distance."""
    i = np.arange(b)
    return N.NoiseParams(odometry_sigma=np.where(i % 4 == 0, 0.0, 0.05), odometry_model=i % 2,
                         p_fp=np.where(i % 3 == 0, 0.02, 0.0), p_fn=np.where(i % 3 == 1, 0.5, 0.0),
                         distance_sigma=np.where(i % 3 == 2, 1.0, 0.0), fp_model=(i // 2) % 2)


@pytest.mark.slow  # an MJX compile of every algorithm (minutes on CPU); the default suite counts
# the controller's one compile in test_control.test_one_program_runs_every_algorithm
def test_every_algorithm_runs_in_one_compiled_batch_under_noise_reproducibly(mixed):
    arenas, run = mixed
    n = len(BATCH_ALGS)
    algs = np.tile(np.arange(n), 2)
    idx = np.repeat([0, 1], n)
    b = len(algs)
    quiet = run(idx, algs, N.NoiseParams(), np.zeros(b, np.int32))
    noisy = run(idx, algs, _noisy(b), np.zeros(b, np.int32))
    again = run(idx, algs, _noisy(b), np.zeros(b, np.int32))
    other = run(idx[::-1], algs[::-1], _noisy(b), np.arange(b, dtype=np.int32))  # another mix and seeds
    assert run.jitted._cache_size() == 1  # one program for every mix
    rows = [M.summarise(r.metrics, arenas.optimal[i]) for r, i in ((quiet, idx), (noisy, idx), (other, idx[::-1]))]
    for table in rows:
        assert all(np.isfinite(row["path_length"]) and not row["unstable"] for row in table)
    for a, c in zip(jax.tree.leaves(noisy.metrics), jax.tree.leaves(again.metrics)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(c))  # reproducible by seed
    changed = [q["path_length"] != w["path_length"] for q, w in zip(rows[0], rows[1])]
    assert sum(changed) >= b // 2  # noise changes most episodes
    for name in NEW:  # the new ones are affected too
        assert any(changed[j] for j in np.nonzero(algs == BUILTIN.id(name))[0]), name


@pytest.fixture(scope="module")
def wheeled(lockstep):
    noise = N.make_noise(odometry_model="encoders", wheel_radius_mismatch=0.02, encoder_ticks=512, calibration_sigma=0.01)
    return dict(zip(NEW, lockstep([(ARENAS["box"], alg, noise, 0) for alg in NEW], ticks=300, robot="wheeled")))


@pytest.mark.parametrize("alg", NEW)
def test_new_algorithms_run_on_the_wheeled_robot_with_encoder_odometry(wheeled, alg):
    r = wheeled[alg]
    est = r.records.est_xy
    assert np.all(np.isfinite(est)) and not r.summary["unstable"]
    assert np.abs(est - r.records.pose[:, :2]).max() > 1e-3  # the estimate drifts off the truth


# --- names, colours, CLI and sweeps read the registry --------------------------------------------

@pytest.mark.slow  # a CLI episode and a sweep, each compiled; .ci/run runs it with -m slow
def test_cli_episode_and_sweep_configs_take_the_new_algorithms(tmp_path):
    import json

    from bugjax._src.cli import main
    from bugjax._src.report import paper
    from bugjax._src.report.figures import COLORS
    from bugjax._src.sweep import toml_config
    from envgen.io_json import save

    save(ARENAS["box"], tmp_path / "box.json")
    out = tmp_path / "ep"
    assert main(["episode", "--arena", str(tmp_path / "box.json"), "--algorithm", "bug1", "--time-limit", "80",
                 "--out", str(out)]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["algorithm"] == "bug1" and summary["success"] and not summary["stopped"]
    assert "Q reached after a full loop" in (out / "transitions.log").read_text()
    cfg = tmp_path / "zoo.toml"
    cfg.write_text('algorithms = ["bug1", "distbug", "rev1", "rev2", "fused", "alg2"]\n[arenas]\nseeds = [0]\n')
    config = toml_config.load(str(cfg))
    assert [config.registry.id(a) for a in config.algorithms] == [6, 7, 8, 9, 10, 5]
    assert [paper.NAMES[a] for a in NEW] == ["Bug1", "DistBug", "Rev1", "Rev2", "Fused"]
    assert len({COLORS[a] for a in BUILTIN.names}) == len(BUILTIN.names)
