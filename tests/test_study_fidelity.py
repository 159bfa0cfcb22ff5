"""The study's length metric on hand-made arenas (MuJoCo C, one lockstep batch).

The study's normalised length (``bugjax._src.metrics``: its logged path plus the closest approach,
over its unpadded A* between two fixed map pixels) of a straight run is the straight distance over
the A* diagonal, 13.435 / 12.728 = 1.056 (the study's own result files start at 1.053); bugjax's
stops at the 1 m radius and divides by the padded path, 0.92.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bugjax._src.sweep import toml_config
from envgen import arena as A
from envgen import paths

BORDER = [(0, 6.95, 7, 0.05), (0, -6.95, 7, 0.05), (6.95, 0, 0.05, 7), (-6.95, 0, 0.05, 7)]
OPEN = A.from_boxes(BORDER + [(5.5, -5.5, 0.3, 0.3)], (-5.5, -5.5), (4.0, 4.0), heading=math.pi / 4)


# (arena, algorithm) of the batch, in order
RUNS = [(OPEN, "com")]


@pytest.fixture(scope="module")
def runs():
    """com in the open arena."""
    from bugjax._src.rollout.mujoco import run_episodes

    arenas, algorithms = zip(*RUNS)
    return run_episodes(list(arenas), list(algorithms), episode_seeds=[0] * len(RUNS), ticks=480, records=True)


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


def test_length_metric_enters_the_hash():
    base = {"name": "h", "algorithms": ["com"], "arenas": {"seeds": [0]}}
    plain = toml_config.parse(base)
    study = toml_config.parse({**base, "length_metric": "study"})
    assert study.hash != plain.hash and study.length_metric == "study"
    assert toml_config.parse({**base, "length_metric": "bugjax"}).hash == plain.hash
