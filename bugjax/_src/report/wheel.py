"""The wheel-odometry study's report section: physical drift against the study's Gaussian drift.

Input rows: the wheeled robot with ``odometry_model = "encoders"`` (``experiments/wheel_odometry``:
wheel-radius mismatch x floor friction), the wheeled robot with exact odometry (``heading`` at
sigma 0) on each floor, its drift-free baseline: the same slip and dynamics, no estimate error,
and, for the comparison, the planar robot's ``heading`` model at odometry sigma levels with
every other noise axis at zero (``fig11_odometry``).

- ``physical_success``: success rate per (algorithm, floor friction, mismatch).
- ``gaussian_success``: success rate per (algorithm, sigma) of the study's model.
- ``equivalent_sigma``: for each physical setting, the sigma of the study's model with the same
  success drop: the physical drop is below the wheeled robot's exact-odometry success on the same
  floor (without those rows: below the planar robot's sigma = 0 success, i.e. the same success),
  the Gaussian drop below the planar robot's sigma = 0 success. The Gaussian curve is made
  non-increasing (running minimum: the drop is read as monotone in sigma) and interpolated
  linearly; a setting at or above the sigma = 0 success reads 0, one below the largest sigma's
  success reads ``inf`` (beyond the study's range).
- ``rankings``: algorithms ordered by mean success under physical drift (all settings) and under
  Gaussian drift (sigma > 0), with Kendall's tau between the two orders and the most robust
  algorithm (smallest drop from its own drift-free success) in each.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from scipy.stats import kendalltau

from bugjax._src.report import paper
from bugjax._src.report.figures import COLORS, save
from bugjax._src.report.markdown import table

AXES = ("p_fp", "p_fn", "distance_sigma")  # must be zero in both the physical and the Gaussian rows


def _quiet(df: pd.DataFrame) -> pd.DataFrame:
    return df[(df[list(AXES)] == 0).all(axis=1)]


def physical_rows(df: pd.DataFrame) -> pd.DataFrame:
    return _quiet(df[(df["robot"] == "wheeled") & (df["odometry_model"] == "encoders")])


def exact_rows(df: pd.DataFrame) -> pd.DataFrame:
    rows = df[(df["robot"] == "wheeled") & (df["odometry_model"] == "heading") & (df["odometry_sigma"] == 0)]
    return _quiet(rows)


def exact_success(df: pd.DataFrame) -> pd.Series:
    """The wheeled robot's success with exact odometry, index (algorithm, floor_friction)."""
    return exact_rows(df).groupby(["algorithm", "floor_friction"])["success"].mean()


def gaussian_rows(df: pd.DataFrame) -> pd.DataFrame:
    return _quiet(df[(df["robot"] == "planar") & (df["odometry_model"] == "heading")])


def has_study(df: pd.DataFrame) -> bool:
    return len(physical_rows(df)) > 0


def physical_success(df: pd.DataFrame) -> pd.DataFrame:
    """Success rate, index (algorithm, floor_friction, wheel_radius_mismatch)."""
    rows = physical_rows(df)
    return rows.groupby(["algorithm", "floor_friction", "wheel_radius_mismatch"])["success"].mean().to_frame()


def gaussian_success(df: pd.DataFrame) -> pd.DataFrame:
    """Success rate, rows algorithm, columns odometry sigma."""
    return gaussian_rows(df).groupby(["algorithm", "odometry_sigma"])["success"].mean().unstack()


def sigma_for(success: float, sigmas: np.ndarray, curve: np.ndarray) -> float:
    """The sigma at which the (running-minimum) Gaussian ``curve`` reaches ``success``."""
    order = np.argsort(sigmas)
    sigmas, curve = np.asarray(sigmas, float)[order], np.minimum.accumulate(np.asarray(curve, float)[order])
    if success >= curve[0]:
        return 0.0
    if success < curve[-1]:
        return float("inf")
    # np.interp needs increasing x: walk the curve backwards (success rising as sigma falls).
    return float(np.interp(success, curve[::-1], sigmas[::-1]))


def equivalent_sigma(df: pd.DataFrame) -> pd.DataFrame:
    """Per physical setting: success, exact-odometry baseline (NaN without it), and the
    Gaussian-equivalent sigma (NaN without that algorithm's Gaussian curve)."""
    phys, gauss, exact = physical_success(df), gaussian_success(df), exact_success(df)
    out = phys.copy()
    sig, base = [], []
    for (alg, mu, _), row in phys.iterrows():
        b = exact.get((alg, mu), float("nan"))
        base.append(b)
        if alg in gauss.index:
            curve = gauss.loc[alg].dropna()
            target = row["success"] if np.isnan(b) else curve.iloc[0] - (b - row["success"])
            sig.append(sigma_for(target, curve.index.to_numpy(), curve.to_numpy()))
        else:
            sig.append(float("nan"))
    out["baseline"] = base
    out["sigma"] = sig
    return out


def rankings(df: pd.DataFrame) -> dict:
    """Orders of the algorithms under both drifts, Kendall's tau, and the most robust of each."""

    phys, gauss = physical_success(df)["success"], gaussian_success(df)
    algos = [a for a in paper.NAMES if a in set(phys.index.get_level_values(0)) & set(gauss.index)]
    if len(algos) < 2:
        return {}
    phys_mean = phys.groupby(level=0).mean()[algos]
    drifted = [s for s in gauss.columns if s > 0]
    gauss_mean = gauss.loc[algos, drifted].mean(axis=1)
    # Robustness: the drop from the algorithm's own drift-free success (exact odometry on each
    # floor, else mismatch 0 on each floor; sigma 0).
    exact = exact_success(df)
    if len(exact) and all(a in exact.index.get_level_values(0) for a in algos):
        phys_base = exact.groupby(level=0).mean()[algos]
    else:
        phys_base = phys.xs(0.0, level=2).groupby(level=0).mean()[algos]
    phys_drop = phys_base - phys_mean
    gauss_drop = gauss.loc[algos, 0.0] - gauss_mean if 0.0 in gauss.columns else -gauss_mean
    tau, p = kendalltau(phys_mean.to_numpy(), gauss_mean.to_numpy())
    return {
        "physical_order": list(phys_mean.sort_values(ascending=False, kind="stable").index),
        "gaussian_order": list(gauss_mean.sort_values(ascending=False, kind="stable").index),
        "kendall_tau": float(tau), "p_value": float(p),
        "most_robust_physical": str(phys_drop.idxmin()), "most_robust_gaussian": str(gauss_drop.idxmin()),
    }


def figure(df: pd.DataFrame, folder: Path) -> list[Path]:
    """Success vs wheel-radius mismatch, one panel per floor friction, one line per algorithm."""

    matplotlib.use("Agg")

    phys = physical_success(df)["success"]
    frictions = sorted(set(phys.index.get_level_values(1)), reverse=True)
    algos = [a for a in paper.NAMES if a in set(phys.index.get_level_values(0))]
    fig, axes = plt.subplots(1, len(frictions), figsize=(4.2 * len(frictions), 3.8), sharey=True,
                             constrained_layout=True, squeeze=False)
    for ax, mu in zip(axes[0], frictions):
        for a in algos:
            s = phys.xs(a, level=0).xs(mu, level=0).sort_index()
            ax.plot(100 * s.index.to_numpy(), 100 * s.to_numpy(), marker="o", label=paper.NAMES.get(a, a),
                    color=COLORS.get(a))
        ax.set_title(f"floor friction {mu:g}")
        ax.set_xlabel("wheel-radius mismatch (%)")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success (%)")
    axes[0][-1].legend(fontsize=8)
    return save(fig, folder, "wheel_odometry_success")


def section(df: pd.DataFrame, figures: list[str]) -> str:
    """Markdown: success table with the Gaussian-equivalent sigma, the figure, the rankings."""
    eq = equivalent_sigma(df)
    rows = []
    for (alg, mu, m), row in eq.iterrows():
        sig = row["sigma"]
        text = "n/a" if not np.isfinite(sig) and np.isnan(sig) else ("> study range" if np.isinf(sig) else f"{sig:.3f}")
        base = "n/a" if np.isnan(row["baseline"]) else f"{100 * row['baseline']:.1f}"
        rows.append([paper.NAMES.get(alg, alg), f"{mu:g}", f"{100 * m:g}", f"{100 * row['success']:.1f}", base, text])
    parts = ["## Wheel odometry: physical drift (wheeled robot, encoders)", "",
             "Success per algorithm, floor friction and wheel-radius mismatch; the wheeled robot's success "
             "with exact odometry on the same floor (slip and dynamics, no estimate error); and the odometry "
             "sigma (m per tick, the study's Gaussian model on the planar robot) whose drop below the planar "
             "robot's noise-free success equals the physical drop below that exact-odometry success.", "",
             table(["algorithm", "friction", "mismatch %", "success %", "exact odometry %", "equivalent sigma"],
                   rows), ""]
    parts += [f"![wheel odometry]({f})" for f in figures if f.endswith(".png")] + [""]
    r = rankings(df)
    if r:
        names = lambda order: ", ".join(paper.NAMES.get(a, a) for a in order)  # noqa: E731
        parts += [f"Ranking by mean success under physical drift: {names(r['physical_order'])}; "
                  f"under Gaussian drift (sigma > 0): {names(r['gaussian_order'])} "
                  f"(Kendall tau {r['kendall_tau']:.2f}, p = {r['p_value']:.2g}). Most robust (smallest drop "
                  f"from its own drift-free success): {paper.NAMES.get(r['most_robust_physical'])} under physical "
                  f"drift, {paper.NAMES.get(r['most_robust_gaussian'])} under Gaussian drift.", ""]
    return "\n".join(parts)
