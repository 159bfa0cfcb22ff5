"""The wheel-odometry report section on hand-made episode tables with known answers."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from bugjax._src.report import wheel

ALGOS = ("com", "bug2", "wf")


def _rows(robot, model, n, success, **axes):
    base = dict(robot=robot, odometry_model=model, p_fp=0.0, p_fn=0.0, distance_sigma=0.0, odometry_sigma=0.0,
                wheel_radius_mismatch=0.0, floor_friction=1.0)
    base.update(axes)
    k = int(round(success * n))
    return [dict(base, success=i < k) for i in range(n)]


def table(gauss, phys, n=20, exact=None):
    """``gauss``: {alg: {sigma: success}}; ``phys``: {alg: {(friction, mismatch): success}};
    ``exact``: {alg: {friction: success}} of the wheeled robot with exact odometry."""
    rows = []
    for alg, floors in (exact or {}).items():
        for mu, s in floors.items():
            rows += [dict(r, algorithm=alg) for r in _rows("wheeled", "heading", n, s, floor_friction=mu)]
    for alg, curve in gauss.items():
        for sigma, s in curve.items():
            rows += [dict(r, algorithm=alg) for r in _rows("planar", "heading", n, s, odometry_sigma=sigma)]
    for alg, settings in phys.items():
        for (mu, m), s in settings.items():
            rows += [dict(r, algorithm=alg) for r in _rows("wheeled", "encoders", n, s, floor_friction=mu,
                                                           wheel_radius_mismatch=m)]
    return pd.DataFrame(rows)


GAUSS = {"com": {0.0: 1.0, 0.1: 0.8, 0.2: 0.6}, "bug2": {0.0: 1.0, 0.1: 0.5, 0.2: 0.2},
         "wf": {0.0: 0.5, 0.1: 0.5, 0.2: 0.5}}
PHYS = {"com": {(1.0, 0.0): 1.0, (1.0, 0.04): 0.9, (0.2, 0.0): 0.7, (0.2, 0.04): 0.4},
        "bug2": {(1.0, 0.0): 1.0, (1.0, 0.04): 0.75, (0.2, 0.0): 0.35, (0.2, 0.04): 0.1},
        "wf": {(1.0, 0.0): 0.5, (1.0, 0.04): 0.5, (0.2, 0.0): 0.5, (0.2, 0.04): 0.5}}


def test_equivalent_sigma_interpolates_each_algorithms_gaussian_curve():
    eq = wheel.equivalent_sigma(table(GAUSS, PHYS))["sigma"]
    assert eq[("com", 1.0, 0.0)] == 0.0  # no drop
    assert eq[("com", 1.0, 0.04)] == pytest.approx(0.05)  # 0.9 halfway between sigma 0 and 0.1
    assert eq[("com", 0.2, 0.0)] == pytest.approx(0.15)  # 0.7 halfway between 0.1 and 0.2
    assert np.isinf(eq[("com", 0.2, 0.04)])  # 0.4 is below the largest sigma's 0.6
    assert eq[("bug2", 1.0, 0.04)] == pytest.approx(0.05)  # 0.75 halfway between 1.0 and 0.5
    assert eq[("bug2", 0.2, 0.0)] == pytest.approx(0.15)
    assert eq[("wf", 0.2, 0.04)] == 0.0  # WF never uses the estimate: flat curve, no drop


def test_equivalent_sigma_measures_the_drop_below_the_exact_odometry_baseline():
    # On friction 0.2 the wheeled robot with exact odometry already loses 30 points (slip, no
    # estimate error): Com's 0.7 there is no drop at all, and 0.4 is a 30-point drop, which the
    # Gaussian curve reaches at sigma 0.15 (1.0 - 0.3 = 0.7, halfway between 0.8 and 0.6).
    exact = {"com": {1.0: 1.0, 0.2: 0.7}, "bug2": {1.0: 1.0, 0.2: 0.35}, "wf": {1.0: 0.5, 0.2: 0.5}}
    eq = wheel.equivalent_sigma(table(GAUSS, PHYS, exact=exact))
    assert eq["sigma"][("com", 0.2, 0.0)] == 0.0
    assert eq["sigma"][("com", 0.2, 0.04)] == pytest.approx(0.15)
    assert eq["baseline"][("com", 0.2, 0.04)] == pytest.approx(0.7)
    assert eq["sigma"][("com", 1.0, 0.04)] == pytest.approx(0.05)  # baseline 1.0: as without it
    # Bug2: 0.35 -> 0.1 on friction 0.2 is a 25-point drop; Gaussian 1.0 -> 0.75 at sigma 0.05.
    assert eq["sigma"][("bug2", 0.2, 0.04)] == pytest.approx(0.05)


def test_sigma_for_reads_a_non_monotone_curve_by_its_running_minimum():
    # A noisy curve that rises again at sigma 0.2 is read as flat from its minimum at 0.1.
    assert wheel.sigma_for(0.55, np.array([0.0, 0.1, 0.2]), np.array([1.0, 0.5, 0.7])) == pytest.approx(0.09)
    assert np.isinf(wheel.sigma_for(0.4, np.array([0.0, 0.1, 0.2]), np.array([1.0, 0.5, 0.7])))


def test_rankings_agree_when_physical_drift_orders_algorithms_as_gaussian_drift():
    r = wheel.rankings(table(GAUSS, PHYS))
    assert r["physical_order"] == ["com", "bug2", "wf"] and r["gaussian_order"] == ["com", "wf", "bug2"]
    assert r["most_robust_physical"] == "wf" and r["most_robust_gaussian"] == "wf"
    swapped = {"com": PHYS["bug2"], "bug2": PHYS["com"], "wf": PHYS["wf"]}
    r2 = wheel.rankings(table({a: GAUSS[a] for a in ("com", "bug2")}, {a: swapped[a] for a in ("com", "bug2")}))
    assert r2["kendall_tau"] == pytest.approx(-1.0)  # the two drifts order Com and Bug2 oppositely


def test_section_and_figure_are_written(tmp_path):
    df = table(GAUSS, PHYS)
    paths = wheel.figure(df, tmp_path)
    assert all(p.stat().st_size > 1000 for p in paths)
    text = wheel.section(df, [p.name for p in paths])
    assert "> study range" in text and "0.05" in text and "Kendall tau" in text
