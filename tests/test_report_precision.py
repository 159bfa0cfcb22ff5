"""The precision section on synthetic sweeps whose answers are known: intervals that cover the truth
and narrow as the independent data grows, a design effect that sees copied seeds, the pairs only
the larger sweep separates, and the section only where a sweep holds more than the study's design."""

import numpy as np
import pandas as pd
import pytest

from bugjax._src.report import analysis, build, precision
from bugjax._src.sweep import storage

AXIS = "odometry_sigma"


def _frame(p_arena, length_arena, seeds, rng, algorithm="com", level=0.0, length_sd=1.0):
    """Episodes of one cell: arena i succeeds with probability ``p_arena[i]`` in each of ``seeds``
    episodes, its normalised length ``length_arena[i]`` plus N(0, length_sd)."""
    n, k = len(p_arena), seeds
    return pd.DataFrame({
        "arena_index": np.repeat(np.arange(n), k), "seed": np.tile(np.arange(k), n), "algorithm": algorithm,
        AXIS: level, "success": (rng.random((n, k)) < np.asarray(p_arena)[:, None]).ravel(),
        "normalised_length": (np.asarray(length_arena)[:, None] + rng.normal(0, length_sd, (n, k))).ravel()})


def _clustered(n_arenas, seeds, seed):
    """Arena success probabilities ~ Beta(2.4, 1.6) (mean 0.6, variance 0.048) and arena lengths ~
    N(3, 0.5^2) with N(0, 1) per episode: per episode both metrics have the variance 0.24 and 1.25,
    the arena part 0.048 and 0.25 of it."""
    rng = np.random.default_rng(seed)
    return _frame(rng.beta(2.4, 1.6, n_arenas), rng.normal(3.0, 0.5, n_arenas), seeds, rng)


# The variance of a cell's mean over A arenas x k seeds: arena part / A + episode part / (A k).
THEORY = {"success": (0.6, 0.048, 0.24 - 0.048), "normalised_length": (3.0, 0.25, 1.0)}


def _variance(metric, arenas, seeds):
    _, between, within = THEORY[metric]
    return between / arenas + within / (arenas * seeds)


def _one_cell(df, n_resamples=2000, seed=0):
    return precision.compare(df, AXIS, ["com"], [0.0], n_resamples=n_resamples, seed=seed)


@pytest.mark.parametrize("metric", ["success", "normalised_length"])
def test_ten_seeds_in_2000_arenas_narrow_the_interval_by_the_effective_sample(metric):
    full, sub = _one_cell(_clustered(2000, 10, seed=3))
    truth = THEORY[metric][0]
    lo, hi = full.interval(metric)
    assert lo[0] < truth < hi[0]
    ratio = sub.half_width(metric)[0] / full.half_width(metric)[0]
    expected = np.sqrt(_variance(metric, 200, 1) / _variance(metric, 2000, 10))  # 5.98, not sqrt(100)
    assert ratio == pytest.approx(expected, rel=0.15)
    # the design effect: the variance of the mean over that of 20,000 independent episodes, 2.8
    naive = (THEORY[metric][1] + THEORY[metric][2]) / 20000
    assert full.design_effect(metric)[0] == pytest.approx(_variance(metric, 2000, 10) / naive, rel=0.15)
    assert sub.design_effect(metric)[0] == pytest.approx(1.0, abs=0.2)  # one seed per arena


def test_cluster_intervals_cover_the_truth_at_their_level_over_repeated_sweeps():
    """Forty sweeps of 200 arenas x 5 seeds: about 95 % of the intervals hold the truth and their
    half-width is 1.96 standard errors of the clustered mean (an episode bootstrap's would be
    sqrt(1.8) times narrower and cover about 86 %)."""
    covered, widths = [], []
    for rep in range(40):
        full, _ = _one_cell(_clustered(200, 5, seed=100 + rep), n_resamples=1000, seed=rep)
        lo, hi = full.interval("success")
        covered.append(lo[0] < 0.6 < hi[0])
        widths.append(full.half_width("success")[0])
    assert np.mean(covered) >= 0.875
    assert np.mean(widths) == pytest.approx(1.96 * np.sqrt(_variance("success", 200, 5)), rel=0.08)


def test_seeds_that_copy_each_other_buy_nothing():
    rng = np.random.default_rng(5)
    one = _frame(rng.random(200), rng.normal(3, 1, 200), 1, rng, length_sd=0.0)
    copies = one.loc[one.index.repeat(10)].assign(seed=np.tile(np.arange(10), 200))  # 10 equal episodes per arena
    full, sub = _one_cell(copies)
    for metric in precision.METRICS:
        assert full.n[metric][0] == 2000 and sub.n[metric][0] == 200
        assert full.estimate[metric][0] == pytest.approx(sub.estimate[metric][0])
        assert full.design_effect(metric)[0] == pytest.approx(10.0, rel=0.1)
        assert full.half_width(metric)[0] >= 0.9 * sub.half_width(metric)[0]


def test_the_section_applies_only_beyond_the_study_design():
    rng = np.random.default_rng(0)
    assert not precision.exceeds(_frame(np.full(200, 0.5), np.ones(200), 1, rng), AXIS)
    assert precision.exceeds(_frame(np.full(201, 0.5), np.ones(201), 1, rng), AXIS)
    assert precision.exceeds(_frame(np.full(200, 0.5), np.ones(200), 2, rng), AXIS)
    # the study-sized subset: the first 200 arena indices, each cell's smallest seed
    df = _frame(np.full(250, 0.5), np.ones(250), 3, rng)
    df = pd.concat([df, df.assign(algorithm="alg2")]).assign(seed=lambda d: d["seed"] + 7)
    sub = precision.study_subset(df.sample(frac=1, random_state=0), AXIS)
    assert len(sub) == 400 and sub["arena_index"].max() == 199 and (sub["seed"] == 7).all()
    assert not precision.exceeds(sub, AXIS)


def _exact(rng, p, n):
    """Exactly round(p n) successes out of n, in a seeded random order."""
    k = int(round(p * n))
    return rng.permutation(np.r_[np.ones(k, bool), np.zeros(n - k, bool)])


def test_all_rows_separate_a_difference_the_study_size_cannot():
    """Com 60 %, Com1 66 %, Bug2 60 % in every seed's column of 2,000 arenas: 6 points are 1.2
    standard errors on 200 episodes and 12 on 20,000, so both pairs with Com1 are gained; Com and
    Bug2 are equal and stay undecided."""
    rng = np.random.default_rng(1)
    rates = {"com": 0.60, "com1": 0.66, "bug2": 0.60}
    frames = []
    for a, p in rates.items():
        success = np.stack([np.r_[_exact(rng, p, 200), _exact(rng, p, 1800)] for _ in range(10)], axis=1)
        frames.append(pd.DataFrame({"arena_index": np.repeat(np.arange(2000), 10), "seed": np.tile(np.arange(10), 2000),
                                    "algorithm": a, AXIS: 0.0, "success": success.ravel(), "normalised_length": 2.0}))
    df = pd.concat(frames, ignore_index=True)
    full, sub = precision.compare(df, AXIS, list(rates), [0.0], n_resamples=2000)
    assert full.estimate["success"].tolist() == pytest.approx([0.60, 0.66, 0.60])
    assert sub.estimate["success"].tolist() == pytest.approx([0.60, 0.66, 0.60])
    got = precision.decisions(full, sub, list(rates), [0.0]).set_index("metric")
    assert got.loc["success", "subset"] == 0 and got.loc["success", "full"] == 2
    assert got.loc["success", "gained"] == [("com", "com1"), ("com1", "bug2")] and got.loc["success", "lost"] == []
    assert got.loc["normalised_length", "full"] == 0  # equal lengths: nothing to separate


def _sweep(root, name, n_arenas, seeds, rng):
    """A sweep folder: Com and Alg2 at odometry sigma 0 and 0.1, ``n_arenas`` x ``seeds`` episodes."""
    frames = []
    for a, rates in (("com", (0.6, 0.5)), ("alg2", (0.9, 0.4))):
        for lv, p in zip((0.0, 0.1), rates):
            frames.append(_frame(np.full(n_arenas, p), rng.normal(2.5, 0.3, n_arenas), seeds, rng, a, lv, 0.2))
    df = pd.concat(frames, ignore_index=True)
    n = len(df)
    df = df.assign(config_hash=f"hash-{name}", code_version="v1", control="{}", package_version="test", sweep=name,
                   backend="mjx", chunk=0, episode=np.arange(n), arena_seed=df["arena_index"].astype(np.int64),
                   arena_file="", odometry_model="heading", fp_model="tick", p_fp=0.0, p_fn=0.0, distance_sigma=0.0,
                   time_to_goal=np.where(df["success"], 100.0, np.nan), path_length=12.0 * df["normalised_length"],
                   optimal_length=12.0, hit_count=3, collision_count=0, final_distance=np.where(df["success"], 0.9, 5.0),
                   unstable=False, ticks=1000, overflow=False, stopped=False)
    manifest = {"format": storage.FORMAT, "config_hash": f"hash-{name}", "name": name, "n_episodes": n, "config": {}}
    storage.prepare(root / name, manifest)
    storage.write_chunk(root / name, 0, {k: df[k].to_numpy() for k in df}, {"config_hash": f"hash-{name}", "wall_s": "1"})
    return root / name


def test_a_report_holds_the_section_for_the_larger_sweep_only(tmp_path):
    rng = np.random.default_rng(2)
    study, big = _sweep(tmp_path, "study", 200, 1, rng), _sweep(tmp_path, "big", 250, 2, rng)
    df, _ = build.load([study])
    assert precision.sections(analysis.analyse(df, n_resamples=200), tmp_path / "figs") == []
    assert not (tmp_path / "figs").exists()
    out = build.build_report([study, big], tmp_path / "report", n_resamples=200)
    text = (out / "report.md").read_text()
    assert text.count("## Precision") == 1
    part = text[text.index("## Precision: what 250 arenas x 2 seeds buy (sweep `big`, 2000 episodes)"):]
    assert "(figures/big_precision.png)" in part
    assert (out / "figures" / "big_precision.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "figures" / "big_precision.pdf").read_bytes()[:5] == b"%PDF-"
    com = next(line for line in part.splitlines() if line.startswith("| Com | 0 |")).split(" | ")
    assert com[4] == "500" and com[7] == "200"  # all rows, then the first 200 arenas' first seeds
    assert "### Decisions" in part and "| success | 0.1 | 1 |" in part


def test_findings_are_judged_on_the_study_sized_sweep_not_the_larger_one(tmp_path):
    """The larger sweep has more episodes, but the paper's findings compare at its sample size."""
    rng = np.random.default_rng(4)
    study, big = _sweep(tmp_path, "study", 200, 1, rng), _sweep(tmp_path, "big", 250, 2, rng)
    df, _ = build.load([study, big])
    best = analysis.best_by_study(analysis.analyse(df, n_resamples=200))
    assert best["odometry"].sweep == "study"
    df, _ = build.load([big])  # no study-sized sweep: the larger one stands in
    assert analysis.best_by_study(analysis.analyse(df, n_resamples=200))["odometry"].sweep == "big"
