"""The study's length metric and controller timing on hand-made arenas (MuJoCo C, one lockstep batch).

The study's normalised length (``bugjax._src.metrics``: its logged path plus the closest approach,
over its unpadded A* between two fixed map pixels) of a straight run is the straight distance over
the A* diagonal, 13.435 / 12.728 = 1.056 (the study's own result files start at 1.053); bugjax's
stops at the 1 m radius and divides by the padded path, 0.92. The timing options shift and
stretch a known hit: a robot driving at a wall stops one tick (c_v * 0.1 s) later under a pose
delay, and under a longer period its controller only sees the wall at its own ticks.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bugjax._src import robot
from bugjax._src.control import ControlParams
from bugjax._src.control import state as S
from bugjax._src.sweep import toml_config
from envgen import arena as A
from envgen import paths

from conftest import LOCKSTEP

BORDER = [(0, 6.95, 7, 0.05), (0, -6.95, 7, 0.05), (6.95, 0, 0.05, 7), (-6.95, 0, 0.05, 7)]
# Five walls in every arena, so the batch shares one MuJoCo C tick program.
OPEN = A.from_boxes(BORDER + [(5.5, -5.5, 0.3, 0.3)], (-5.5, -5.5), (4.0, 4.0), heading=math.pi / 4)
WALL = A.from_boxes(BORDER + [(0.0, 0.0, 0.05, 3.0)], (-3.0, 0.0), (4.0, 0.0), heading=0.0)
PERIOD = 3


def _seam_arena():
    """A box turned by -0.2 rad whose north face WF follows westward (heading pi - 0.2), and a
    second box on from its north-west corner: an outer corner of 45 degrees whose turn crosses the
    +-pi seam after 0.2 rad."""
    face = -0.2
    corner = np.array([-2 * math.cos(face) - math.sin(face), -2 * math.sin(face) + math.cos(face)])
    on = face + math.pi / 4
    centre = corner - np.array([math.cos(on), math.sin(on)]) - 0.5 * np.array([-math.sin(on), math.cos(on)])
    return A.from_boxes(BORDER + [(5.5, -5.5, 0.3, 0.3)], (1.0, 2.8), (1.0, -4.0), heading=-math.pi / 2,
                        obstacles=[(0.0, 0.0, 2.0, 1.0, face), (*centre, 1.0, 0.5, on)])


SEAM = _seam_arena()

# (arena, algorithm, control_period, pose_delay, corner_extra, corner_wrap) of the batch, in order
EXTRA = ControlParams().corner_extra
RUNS = [(OPEN, "com", 1, 0, EXTRA, 0), (WALL, "com", 1, 0, EXTRA, 0), (WALL, "com", 1, 1, EXTRA, 0),
        (WALL, "com", PERIOD, 0, EXTRA, 0), (OPEN, "wf", 1, 0, EXTRA, 0), (WALL, "wf", 1, 0, EXTRA, 0),
        (WALL, "wf", 1, 0, 0.25, 0), (SEAM, "wf", 1, 0, EXTRA, 0), (SEAM, "wf", 1, 0, EXTRA, 1)]


@pytest.fixture(scope="module")
def runs():
    """com in the open arena, then at the wall with the default timing, a pose delay and a period of
    3; WF in the open arena; WF round the wall's end with the default corner arc and with 0.25;
    WF round the seam corner with the study's corner window and with the wrapped one."""
    from bugjax._src.rollout.mujoco import run_episodes

    # padded with the last run to the lockstep batch: the MuJoCo C tick program of conftest's lockstep
    padded = RUNS + [RUNS[-1]] * (LOCKSTEP - len(RUNS))
    arenas, algorithms, period, delay, extra, wrap = zip(*padded)
    cparams = dataclasses.replace(ControlParams(), control_period=np.array(period), pose_delay=np.array(delay),
                                  corner_extra=np.array(extra, np.float32), corner_wrap=np.array(wrap))
    return run_episodes(list(arenas), list(algorithms), episode_seeds=[0] * len(padded), ticks=480,
                        cparams=cparams, records=True)[:len(RUNS)]


def test_straight_run_gives_the_study_metric(runs):
    s = runs[0].summary
    straight = float(np.linalg.norm(OPEN.target - OPEN.start))
    assert s["success"] and s["hit_count"] == 0
    assert s["study_optimal_length"] == pytest.approx(9 * math.sqrt(2), abs=1e-9)  # 90 diagonal pixels
    assert s["normalised_length_study"] == pytest.approx(straight / (9 * math.sqrt(2)), abs=2e-3)
    assert s["normalised_length_study"] == pytest.approx(1.0556, abs=2e-3)
    # bugjax's metric of the same run: 1 m short, over the padded optimum (never below the straight line)
    assert straight - 1 <= s["path_length"] <= straight - 1 + 0.05
    assert s["normalised_length"] == s["normalised_length_bugjax"] == pytest.approx(s["path_length"] / OPEN.optimal_length)
    assert s["normalised_length"] < 0.93
    # the recognition/distance-noise scripts' form drops the closing distance
    assert s["normalised_length_study_path"] == pytest.approx((straight - 1) / (9 * math.sqrt(2)), abs=5e-3)


def test_study_astar_cells_and_refusals():
    assert OPEN.study_optimal_length == pytest.approx(9 * math.sqrt(2))
    blocked = np.zeros(paths.STUDY_GRID_SHAPE, bool)
    blocked[paths.STUDY_ASTAR_CELLS[1]] = True
    assert paths.study_astar_length(blocked, 0.1) == math.inf  # the study's A* fails on a blocked goal
    cut = np.zeros(paths.STUDY_GRID_SHAPE, bool)
    cut[:, 60] = True
    cut[5, 60] = False  # one gap near the edge: the path detours through it
    # through the gap: octile (109, 109) -> (5, 60) -> (19, 19), in pixels of 0.1 m
    detour = (49 * math.sqrt(2) + 55) + (14 * math.sqrt(2) + 27)
    assert paths.study_astar_length(cut, 0.1) == pytest.approx(detour / 10)
    assert math.isnan(paths.study_astar_length(np.zeros((100, 100), bool), 0.1))


def _hit(result):
    event = np.asarray(result.records.event)
    return int(np.flatnonzero((event == S.EV_HIT) | (event == S.EV_HIT_KNOWN))[0])


def test_pose_delay_overshoots_the_hit_by_one_tick(runs):
    now, late = runs[1], runs[2]
    h_now, h_late = _hit(now), _hit(late)
    assert h_late == h_now + 1  # the first tick's command is the zero one held before the start
    x_now, x_late = np.asarray(now.records.pose)[:, 0], np.asarray(late.records.pose)[:, 0]
    np.testing.assert_allclose(x_late[1:h_late + 1], x_now[:h_now + 1], atol=1e-4)  # one tick behind
    rest_now, rest_late = x_now[h_now + 4], x_late[h_late + 4]  # stopped, turning in place
    assert rest_late - rest_now == pytest.approx(robot.FORWARD_SPEED * robot.CONTROL_DT, abs=3e-3)


def test_control_period_acts_only_on_its_ticks(runs):
    slow = runs[3]
    event = np.asarray(slow.records.event)
    ticks = np.flatnonzero(event != S.EV_NONE)
    assert len(ticks) >= 2 and np.all(ticks % PERIOD == 0)
    command = np.asarray(slow.records.command)[: _hit(slow) + 20]
    changed = np.flatnonzero(np.any(np.diff(command, axis=0) != 0, axis=1)) + 1
    assert np.all(changed % PERIOD == 0)  # held between the controller's ticks
    assert _hit(slow) >= _hit(runs[1])


def test_length_metric_and_timing_enter_the_hash():
    base = {"name": "h", "algorithms": ["com"], "arenas": {"seeds": [0]}}
    plain = toml_config.parse(base)
    late = toml_config.parse({**base, "control": {"pose_delay": 1}})
    slow = toml_config.parse({**base, "control": {"control_period": 2}})
    assert len({plain.hash, late.hash, slow.hash}) == 3
    assert (late.control_params().pose_delay, slow.control_params().control_period) == (1, 2)
    study = toml_config.parse({**base, "length_metric": "study"})
    assert study.hash != plain.hash and study.length_metric == "study"
    assert toml_config.parse({**base, "length_metric": "bugjax"}).hash == plain.hash


def test_study_wf_reaches_the_target_on_a_free_line(runs):
    """The study's WF turns to the target and drives until its first wall: with none on the way it
    arrives, which is what makes the paper's "WF never reaches the goal" contradicted by its code."""
    s = runs[4].summary
    assert s["success"] and s["hit_count"] == 0
    assert s["path_length"] < float(np.linalg.norm(OPEN.target - OPEN.start))


def _corner_arc(result):
    """(radius of the first corner arc from its commands v / |omega|, the side ray's reading on the
    tick before the front ray lost the wall)."""
    wf = np.asarray(result.records.wf_mode)
    lost = int(np.flatnonzero((wf[1:] == S.WF_CORNER) & (wf[:-1] != S.WF_CORNER))[0]) + 1
    command = np.asarray(result.records.command)[lost:]
    arc = command[(np.asarray(result.records.wf_mode)[lost:] == S.WF_CORNER) & (np.abs(command[:, 1]) > 1e-6)]
    return float(np.median(arc[:, 0] / np.abs(arc[:, 1]))), float(np.asarray(result.records.ranges)[lost - 1, robot.LEFT])


def test_corner_arc_radius_is_the_study_codes(runs):
    """Round a wall's end the study's robot arcs with radius side reading before the loss + 0.3 m
    (``wall_following.py`` ROTATE_AROUND_CORNER, ``twistTurnAroundCorner(last_range_side_before_lost
    + 0.3)`` from ``bc4fee7``, the code of every result file of the paper; 0.25 before it)."""
    assert ControlParams().corner_extra == pytest.approx(0.3)
    (study_r, study_side), (old_r, old_side) = _corner_arc(runs[5]), _corner_arc(runs[6])
    assert study_side == pytest.approx(old_side, abs=1e-6)  # the same wall following up to the loss
    assert study_r - old_r == pytest.approx(0.05, abs=1e-4)
    assert 0.3 < study_r - 0.3 - robot.BODY_RADIUS < 0.5  # a side reading within the band d_ref +- 0.1
    assert study_r == pytest.approx(study_side + robot.BODY_RADIUS + 0.3, abs=1e-4)


def _first_corner(result):
    """(heading on the tick before the first corner, the tick the corner ends, the sub-mode and
    event it ends with, the heading then)."""
    wf, event = np.asarray(result.records.wf_mode), np.asarray(result.records.event)
    yaw = np.asarray(result.records.pose)[:, 2]
    start = int(np.flatnonzero((wf[1:] == S.WF_CORNER) & (wf[:-1] != S.WF_CORNER))[0]) + 1
    end = start + int(np.flatnonzero(wf[start:] != S.WF_CORNER)[0])
    return float(yaw[start - 1]), end, int(wf[end]), int(event[end]), float(yaw[end])


def test_corner_window_across_the_seam_is_the_study_codes(runs):
    """The study ends the corner arc aligned only while ``logicIsCloseTo(last_heading_before_lost,
    current_heading, 1.50)`` (``wall_following.py`` line 115 at ``bc4fee7``) on headings in
    [-pi, pi], unwrapped: round a corner heading west the turn crosses the seam, the window stays
    shut and the arc goes on until a wall is ahead; with the wrapped difference (``corner_wrap``
    1) it ends aligned at the next face."""
    assert ControlParams().corner_wrap == 0
    (before, end, mode, event, after), (before1, end1, mode1, event1, after1) = map(_first_corner, runs[7:9])
    assert before == before1 and math.pi - 0.5 < before < math.pi  # heading west, the seam ahead
    # ours: aligned at the next face after a turn of about 45 degrees, across the seam
    assert (mode1, event1) == (S.WF_FOLLOW, S.EV_ALIGNED)
    assert after1 < 0 and 0.3 < (after1 - before1) % (2 * math.pi) < 1.2
    # the study's: still on the arc there, then a wall ahead ends it, after a larger turn
    assert end > end1 and int(np.asarray(runs[7].records.wf_mode)[end1]) == S.WF_CORNER
    assert (mode, event) == (S.WF_ALIGN, S.EV_INNER_CORNER)
    assert (after - before) % (2 * math.pi) > (after1 - before1) % (2 * math.pi) + 0.3


def test_contradicted_only_where_the_study_code_shows_it():
    from bugjax._src.report import findings

    assert findings.status_of("wf-never", False) == findings.CONTRADICTED
    assert findings.status_of("wf-never", True) == findings.REPRODUCED
    assert findings.status_of("com-60", False) == findings.NOT_REPRODUCED
    keys = {key for key, *_ in findings.FINDINGS}
    for key, evidence in findings.CONTRADICTED_BY_CODE.items():
        assert key in keys
        test = evidence.rsplit("::", 1)[1]
        assert test in globals(), test  # the evidence names a test of this module


def _odometry_rows(seed, com_rate, wf_rate, n=50):
    """Synthetic odometry-study rows of one episode seed: com and WF at sigma 0 and 0.1."""
    import pandas as pd

    from bugjax._src.report import paper

    frames = []
    for algorithm, rate in (("com", com_rate), ("wf", wf_rate)):
        for level in (0.0, 0.1):
            k = int(round(rate * n))
            frame = {"algorithm": algorithm, "odometry_sigma": level, "seed": seed, "arena_index": np.arange(n),
                     "success": np.r_[np.ones(k, bool), np.zeros(n - k, bool)], "normalised_length": 2.0,
                     "sweep": "s", "config_hash": "h"}
            frames.append(pd.DataFrame({**frame, **{a: 0.0 for a in paper.NOISE_AXES if a != "odometry_sigma"}}))
    return frames


def test_findings_are_judged_on_every_episode_seed():
    import pandas as pd

    from bugjax._src.report import analysis, findings, paper

    df = pd.concat([f for s, com in ((0, 0.62), (1, 0.44), (2, 0.58)) for f in _odometry_rows(s, com, 0.06)],
                   ignore_index=True)
    best = {"odometry": analysis.analyse_study(df, paper.STUDIES["odometry"])}
    seeds = analysis.split_seeds(best)
    assert sorted(seeds) == [0, 1, 2]
    verdicts = {v.key: v for v in findings.evaluate(best, seeds)}
    assert verdicts["com-60"].status == findings.SEED_DEPENDENT  # 62 %, 44 %, 58 %: two of three within 10 points
    assert verdicts["com-60"].evidence.startswith("holds in 2 of 3 episode seeds")
    assert verdicts["wf-never"].status == findings.CONTRADICTED  # 6 % in every seed
    assert verdicts["fp-alg1-more"].status == findings.NOT_TESTED
    pooled = {v.key: v for v in findings.evaluate(best)}  # one draw of the pooled rows: 55 %, within
    assert pooled["com-60"].status == findings.REPRODUCED


def test_tables_d2_d3_read_one_run_per_arena():
    """At sigma 0 an episode does not depend on its seed, so three seeds are three copies; the
    pooled-resample test of Tables D.2/D.3 would count them as three arenas each. It reads each
    arena's first seed: the same table as the one-seed study."""
    import pandas as pd

    from bugjax._src.report import analysis, paper

    rng = np.random.default_rng(3)
    n, frames = 60, []
    for algorithm, rate in zip(paper.BOOTSTRAP_ORDER, (0.55, 0.93, 0.88, 0.80, 0.91)):
        success = rng.random(n) < rate
        length = np.where(success, 1.5, 6.0) + rng.normal(0, 0.3, n)
        for level in (0.0, 0.1):
            frames.append(pd.DataFrame({"algorithm": algorithm, "odometry_sigma": level, "arena_index": np.arange(n),
                                        "success": success, "normalised_length": length, "sweep": "s",
                                        "config_hash": "h",
                                        **{a: 0.0 for a in paper.NOISE_AXES if a != "odometry_sigma"}}))
    one = pd.concat(frames, ignore_index=True).assign(seed=0)
    three = pd.concat([one.assign(seed=s) for s in (0, 1, 2)], ignore_index=True)
    study = paper.STUDIES["odometry"]
    a, b = (analysis.analyse_study(df, study, n_resamples=2000) for df in (one, three))
    assert (a.bootstrap_seeds, b.bootstrap_seeds) == (1, 3)
    for table in ("D.2", "D.3"):
        pd.testing.assert_frame_equal(a.bootstrap[table][1], b.bootstrap[table][1])
    # pooled over the copies, a pair's p-value shrinks: three copies count as three arenas
    from bugjax._src.report import stats

    rows = three[three["odometry_sigma"] == 0.0]
    pooled = stats.bootstrap_pvalue(rows.loc[rows.algorithm == "alg1", "success"],
                                    rows.loc[rows.algorithm == "bug2", "success"], n_resamples=2000)
    assert pooled < a.bootstrap["D.3"][1].loc["alg1", "bug2"]
