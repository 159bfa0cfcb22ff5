"""The sensor studies' report sections on hand-made episode tables with known answers, and the
NLOS matching arithmetic."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from bugjax._src.report import sensor
from bugjax._src.report.nlos_level import folded_mean, matched_sigma
from bugjax._src.sweep.storage import SENSOR_DEFAULTS

N = 20  # arenas per setting


def rows(algorithm, success, **noise):
    """N episodes (arenas 0..N-1) of ``algorithm``, the first ``success * N`` successful."""
    base = dict(robot="planar", odometry_sigma=0.0, p_fp=0.0, p_fn=0.0, distance_sigma=0.0, fp_model="tick",
                **SENSOR_DEFAULTS, seed=0, arena_seed=np.nan)
    base.update(noise)
    return pd.DataFrame([dict(base, algorithm=algorithm, arena_index=i, success=i < round(success * N))
                         for i in range(N)])


def test_range_loss_per_algorithm_and_section(tmp_path):
    df = pd.concat([rows("wf", 1.0), rows("wf", 0.8, range_sigma=0.05), rows("wf", 0.5, range_sigma=0.1),
                    rows("com", 0.9), rows("com", 0.9, range_sigma=0.05), rows("com", 0.85, range_sigma=0.1),
                    rows("com", 0.6, range_dropout=0.2), rows("wf", 1.0, range_dropout=0.2)])
    studies = sensor.range_studies(df)
    assert set(studies) == {"range_sigma", "range_dropout"}
    loss = sensor.range_loss(studies["range_sigma"], "range_sigma")
    assert loss.loc["wf", "loss"] == pytest.approx(0.5) and loss.loc["com", "loss"] == pytest.approx(0.05)
    assert loss.loc["wf", "n"] == N
    drop = sensor.range_loss(studies["range_dropout"], "range_dropout")
    assert drop.loc["com", "loss"] == pytest.approx(0.3) and drop.loc["wf", "loss"] == 0
    paths = sensor.range_figure(df, tmp_path)
    text = sensor.range_section(df, [p.name for p in paths])
    assert "Com 5.0, WF 50.0" in text and "WF 0.0, Com 30.0" in text
    assert (tmp_path / "range_noise_success.png").stat().st_size > 0
    assert sensor.plain(df).sum() == 2 * N  # only the noise-free rows go to the paper's studies


def test_matched_sigma_of_a_pure_gaussian_is_itself_and_the_folded_mean_is_right():
    assert matched_sigma(np.zeros(10), 0.7, 1.0, 0.5)[2] == pytest.approx(0.7)  # no wall: no NLOS error
    rng = np.random.default_rng(0)
    x = rng.normal(0.8, 0.5, 200_000)
    assert folded_mean(0.8, 0.5) == pytest.approx(np.abs(x).mean(), abs=3e-3)
    counts = np.array([0] * 50 + [2] * 50)
    mae, rms, sigma_g = matched_sigma(counts, 0.1, 0.5, 0.25)
    e = np.where(rng.random(200_000) < 0.5, rng.normal(0, 0.1, 200_000),
                 rng.normal(1.0, np.sqrt(0.01 + 2 * 0.0625), 200_000))
    assert mae == pytest.approx(np.abs(e).mean(), abs=3e-3) and rms == pytest.approx(np.sqrt((e**2).mean()), rel=0.01)


def test_the_matched_gaussian_has_the_mean_absolute_error_of_sampled_nlos_errors():
    """NLOS errors sampled with numpy (a wall count from ``counts``, then ``N(k bias, sigma0^2 + k
    sigma^2)``) and errors of the matched ``N(0, sigma_g^2)``: over 40 seeds their mean absolute
    errors agree within sampling error, and a Gaussian 10 % wider or narrower is told apart."""
    counts = np.array([0] * 50 + [1] * 30 + [3] * 20)
    sigma0, bias, sigma = 0.1, 0.5, 0.25
    sigma_g = matched_sigma(counts, sigma0, bias, sigma)[2]
    n, seeds = 20_000, 40
    nlos, gauss = np.empty(seeds), np.empty((3, seeds))
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        k = rng.choice(counts, n)
        nlos[seed] = np.abs(rng.normal(k * bias, np.sqrt(sigma0**2 + k * sigma**2))).mean()
        gauss[:, seed] = [np.abs(rng.normal(0.0, f * sigma_g, n)).mean() for f in (1.0, 0.9, 1.1)]
    diff = gauss - nlos
    z = diff.mean(axis=1) / (diff.std(axis=1, ddof=1) / np.sqrt(seeds))
    assert abs(z[0]) < 4  # the matched one: no difference beyond sampling error
    assert z[1] < -8 and z[2] > 8  # the sampling resolves 10 % either way


def test_nlos_is_compared_with_the_nearest_matched_gaussian(tmp_path):
    counts = np.array([0] * 50 + [2] * 50)
    sigma_g = matched_sigma(counts, 0.1, 0.5, 0.25)[2]
    nlos = dict(distance_sigma=0.1, nlos_bias=0.5, nlos_sigma=0.25)
    df = pd.concat([rows(a, 0.9) for a in ("com1", "alg2")] +
                   [rows("com1", 0.4, **nlos), rows("alg2", 0.7, **nlos)] +
                   [rows(a, s, distance_sigma=round(sigma_g, 3)) for a, s in (("com1", 0.8), ("alg2", 0.75))] +
                   [rows(a, 0.1, distance_sigma=3.0) for a in ("com1", "alg2")])
    assert sensor.has_nlos(df)
    pairs = sensor.nlos_pairs(df, counts)
    assert len(pairs) == 1 and pairs.loc[0, "gaussian"] == round(sigma_g, 3)
    text = sensor.nlos_section(df, [p.name for p in sensor.nlos_figure(df, tmp_path, counts)], counts)
    assert "Com1 40.0 % vs 80.0 %" in text and "Alg2 70.0 % vs 75.0 %" in text
    assert "-40.0 ±" in text


def test_aliasing_levels_pair_with_the_flat_levels_in_order(tmp_path):
    df = pd.concat([rows(a, 0.9) for a in ("alg1", "alg2")] +
                   [rows(a, s, p_fp=p, fp_model="aliasing") for a in ("alg1", "alg2")
                    for p, s in ((0.05, 0.7), (0.1, 0.5))] +
                   [rows(a, s, p_fp=p) for a in ("alg1", "alg2") for p, s in ((0.01, 0.8), (0.02, 0.6))])
    assert sensor.aliasing_pairs(df) == [(0.05, 0.01), (0.1, 0.02)]
    text = sensor.aliasing_section(df, [p.name for p in sensor.aliasing_figure(df, tmp_path)])
    assert "Alg1 50.0 % vs 60.0 % at mean rate 0.02" in text
    assert not sensor.has_range(df) and not sensor.has_nlos(df)


def test_sections_are_per_sweep(tmp_path):
    ranged = pd.concat([rows("wf", 1.0), rows("wf", 0.5, range_sigma=0.1), rows("com", 0.9),
                        rows("com", 0.6, range_sigma=0.1)]).assign(config_hash="a", sweep="rn")
    aliased = pd.concat([rows("alg1", 0.9), rows("alg1", 0.5, p_fp=0.1, fp_model="aliasing"),
                         rows("alg1", 0.6, p_fp=0.01)]).assign(config_hash="b", sweep="al")
    text = sensor.sections(pd.concat([ranged, aliased]), tmp_path)
    assert len(text) == 2
    assert text[0].startswith("## Range-sensor noise (sweep `rn`)") and "Alg1" not in text[0]
    assert text[1].startswith("## Aliasing recognition failures (sweep `al`)") and "WF" not in text[1]
    assert (tmp_path / "rn_range_noise_success.png").exists() and (tmp_path / "al_aliasing_success.png").exists()
