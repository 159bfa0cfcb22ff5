"""Report sections for the studies beyond the study's world: arena size and obstacles in rooms.

Rows get columns from their sweep's manifest (``label``): ``arena_size``, the side of the
episode's arena (m; ``[arenas] sizes``, else the spec's size), ``sized``, whether its sweep varies
that side, ``furnished``, whether its generator placed free-standing obstacles (``spec`` boxes or
pillars > 0), and ``time_limit``, the sweep's limit as its config writes it. Only the odometry
axis may vary (every other noise axis at zero, the planar robot).

- Arena size (``experiments/arena_size.toml``): success per (algorithm, size, sigma) from the
  sweeps that vary the size only (a fixed-size sweep has another time limit and other
  algorithms), and per algorithm a logistic regression ``success ~ sigma * size`` (statsmodels);
  a negative ``sigma:size`` interaction with p < 0.05 says drift hurts more in larger arenas.
- Obstacles (``experiments/obstacles.toml``): success per (algorithm, sigma) in furnished arenas
  beside the same seeds without obstacles (``fig11_odometry``) where those rows are present, of a
  fixed-size sweep with the same time limit, each episode once.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import statsmodels.formula.api as smf

from bugjax._src.report import paper
from bugjax._src.report.figures import COLORS, save
from bugjax._src.report.markdown import table

QUIET = ("p_fp", "p_fn", "distance_sigma")
DEFAULT_SIZE = 14.0


def label(df: pd.DataFrame, manifest: dict) -> pd.DataFrame:
    """``df`` (one sweep's rows) with ``arena_size`` and ``furnished`` from its ``manifest``."""
    config = manifest.get("config", {})
    spec = config.get("spec", {})
    base = float(spec.get("size", DEFAULT_SIZE))
    sizes = np.array([float(a.get("size") or base) for a in config.get("arenas", [])] or [base])
    out = df.copy()
    index = out["arena_index"].to_numpy()
    out["arena_size"] = sizes[np.clip(index, 0, len(sizes) - 1)]
    out["sized"] = len(set(sizes.tolist())) > 1
    out["furnished"] = bool(spec.get("boxes", 0) or spec.get("pillars", 0))
    out["time_limit"] = json.dumps(config.get("time_limit"), sort_keys=True)
    return out


def _rows(df: pd.DataFrame) -> pd.DataFrame:
    if "arena_size" not in df:
        return df.iloc[:0]
    keep = (df["robot"] == "planar") & (df["odometry_model"] == "heading") & (df[list(QUIET)] == 0).all(axis=1)
    return df[keep]


def _sized(df: pd.DataFrame) -> pd.DataFrame:
    """The rows of the sweeps that vary the arena size, without obstacles."""
    rows = _rows(df)
    return rows[rows["sized"] & ~rows["furnished"]] if "sized" in rows else rows.iloc[:0]


def has_size_study(df: pd.DataFrame) -> bool:
    return _sized(df)["arena_size"].nunique() > 1


def has_obstacle_study(df: pd.DataFrame) -> bool:
    rows = _rows(df)
    return len(rows) > 0 and bool(rows["furnished"].any())


def size_success(df: pd.DataFrame) -> pd.DataFrame:
    """Success rate, index (algorithm, arena_size), columns odometry sigma."""
    rows = _sized(df)
    return rows.groupby(["algorithm", "arena_size", "odometry_sigma"])["success"].mean().unstack()


def interaction(rows: pd.DataFrame, factor: str, name: str) -> pd.DataFrame:
    """Per algorithm: logistic ``success ~ sigma * factor`` coefficients of sigma, the factor and
    their interaction (columns ``sigma``, ``name``, ``sigma:name``) and the interaction's p-value
    ``p`` (NaN where the fit fails: one outcome only, or a singular design)."""

    rows = rows.assign(success=rows["success"].astype(float), factor=rows[factor].astype(float))
    out = []
    for alg, g in rows.groupby("algorithm", sort=False):
        fit = {"sigma": np.nan, name: np.nan, f"sigma:{name}": np.nan, "p": np.nan}
        if g["success"].nunique() > 1 and g["factor"].nunique() > 1 and g["odometry_sigma"].nunique() > 1:
            try:
                with warnings.catch_warnings():  # separated fits converge to p ~ 1, kept as they are
                    warnings.simplefilter("ignore")
                    res = smf.logit("success ~ odometry_sigma * factor", g).fit(disp=0)
                fit = {"sigma": res.params["odometry_sigma"], name: res.params["factor"],
                       f"sigma:{name}": res.params["odometry_sigma:factor"],
                       "p": res.pvalues["odometry_sigma:factor"]}
            except (np.linalg.LinAlgError, ValueError):
                pass
        out.append({"algorithm": alg, **fit})
    return pd.DataFrame(out).set_index("algorithm")


def size_interaction(df: pd.DataFrame) -> pd.DataFrame:
    """Per algorithm: logistic ``success ~ sigma * size`` (:func:`interaction`)."""
    return interaction(_sized(df), "arena_size", "size")


def size_figure(df: pd.DataFrame, folder: Path) -> list[Path]:
    """One panel per algorithm: success vs sigma, a line per arena size."""

    matplotlib.use("Agg")

    table_ = size_success(df)
    algorithms = list(dict.fromkeys(table_.index.get_level_values(0)))
    fig, axes = plt.subplots(1, len(algorithms), figsize=(3 * len(algorithms), 3), sharey=True, squeeze=False)
    sizes = sorted(table_.index.get_level_values(1).unique())
    shades = plt.cm.viridis(np.linspace(0.1, 0.9, len(sizes)))
    for ax, alg in zip(axes[0], algorithms):
        for size, shade in zip(sizes, shades):
            if (alg, size) in table_.index:
                curve = table_.loc[(alg, size)].dropna()
                ax.plot(curve.index, 100 * curve.to_numpy(), "o-", color=shade, label=f"{size:g} m")
        ax.set_title(paper.NAMES.get(alg, alg), color=COLORS.get(alg, "black"))
        ax.set_xlabel("odometry sigma (m/tick)")
    axes[0][0].set_ylabel("success (%)")
    axes[0][-1].legend(title="arena side", fontsize=8)
    fig.tight_layout()
    return save(fig, folder, "arena_size", dpi=120)


def size_section(df: pd.DataFrame, figures: list[str]) -> str:
    table_ = size_success(df)
    sigmas = list(table_.columns)
    rows = [[paper.NAMES.get(a, a), f"{z:g}"] + [f"{100 * table_.loc[(a, z), s]:.1f}" for s in sigmas]
            for a, z in table_.index]
    fits = size_interaction(df)
    worse = [a for a, r in fits.iterrows() if r["sigma:size"] < 0 and r["p"] < 0.05]
    fit_rows = [[paper.NAMES.get(a, a)] + [f"{r[k]:.3g}" for k in ("sigma", "size", "sigma:size", "p")]
                for a, r in fits.iterrows()]
    answer = (f"Drift hurts more in larger arenas (negative sigma x size interaction, p < 0.05) for: "
              f"{', '.join(paper.NAMES.get(a, a) for a in worse)}." if worse else
              "No algorithm shows a significant negative sigma x size interaction (p < 0.05).")
    parts = ["## Arena size: does drift hurt more in larger arenas?", "",
             "Success (%) per arena side (m) and odometry sigma (m per tick):", "",
             table(["algorithm", "side"] + [f"sigma {s:g}" for s in sigmas], rows), "",
             "Logistic regression per algorithm, `success ~ sigma * size` (coefficients per m/tick, "
             "per m, and their interaction):", "",
             table(["algorithm", "sigma", "size", "sigma:size", "p (sigma:size)"], fit_rows), "", answer, ""]
    parts += [f"![arena size]({f})" for f in figures if f.endswith(".png")]
    return "\n".join(parts) + "\n"


def paired_obstacle_rows(df: pd.DataFrame) -> pd.DataFrame:
    """The obstacle study's rows at the default size: the furnished ones, and the plain ones only
    on their arena seeds and drift levels, so both columns of a comparison cover the same arenas."""
    rows = _rows(df)
    rows = rows[rows["arena_size"] == DEFAULT_SIZE]
    if "sized" in rows:
        rows = rows[~rows["sized"]]
    furnished = rows[rows["furnished"]]
    plain = rows[~rows["furnished"] & rows["odometry_sigma"].isin(furnished["odometry_sigma"].unique())
                 & rows["algorithm"].isin(furnished["algorithm"].unique())]
    if "time_limit" in rows:
        plain = plain[plain["time_limit"].isin(furnished["time_limit"].unique())]
    if "arena_seed" in rows:
        plain = plain[plain["arena_seed"].isin(furnished["arena_seed"].unique())]
        # sweeps that ran the same episode (fig11 and the zoo, say) count it once
        plain = plain.drop_duplicates([c for c in ("arena_seed", "algorithm", "odometry_sigma", "seed") if c in plain])
    return pd.concat([plain, furnished])


def obstacle_success(rows: pd.DataFrame) -> pd.DataFrame:
    """Success rate of paired obstacle rows, index (algorithm, furnished), columns odometry sigma."""
    return rows.groupby(["algorithm", "furnished", "odometry_sigma"])["success"].mean().unstack()


def obstacle_figure(df: pd.DataFrame, folder: Path) -> list[Path]:
    """One panel per algorithm run with obstacles: success vs sigma, walls only (solid) and with
    obstacles (dashed), over the paired rows (:func:`paired_obstacle_rows`)."""

    matplotlib.use("Agg")

    rows = paired_obstacle_rows(df)
    success = obstacle_success(rows)
    algorithms = list(dict.fromkeys(rows.loc[rows["furnished"], "algorithm"]))
    fig, axes = plt.subplots(1, len(algorithms), figsize=(3 * len(algorithms), 3), sharey=True, squeeze=False)
    for ax, alg in zip(axes[0], algorithms):
        for furnished, style, name in ((False, "o-", "walls only"), (True, "s--", "with obstacles")):
            if (alg, furnished) in success.index:
                curve = success.loc[(alg, furnished)].dropna()
                ax.plot(curve.index, 100 * curve.to_numpy(), style, color=COLORS.get(alg, "black"), label=name)
        ax.set_title(paper.NAMES.get(alg, alg), color=COLORS.get(alg, "black"))
        ax.set_xlabel("odometry sigma (m/tick)")
    axes[0][0].set_ylabel("success (%)")
    axes[0][-1].legend(fontsize=8)
    fig.tight_layout()
    return save(fig, folder, "obstacles", dpi=120)


def obstacle_section(df: pd.DataFrame, figures: list[str] = ()) -> str:
    rows = paired_obstacle_rows(df)
    success = obstacle_success(rows)
    sigmas = list(success.columns)
    out = []
    for (alg, furnished), line in success.iterrows():
        out.append([paper.NAMES.get(alg, alg), "with obstacles" if furnished else "walls only"]
                   + [f"{100 * v:.1f}" if np.isfinite(v) else "n/a" for v in line])
    n = rows[rows["furnished"]]["arena_index"].nunique()
    parts = ["## Obstacles inside rooms", "",
             f"Success (%) in {n} arenas with free-standing boxes at any yaw and round pillars in the rooms, "
             "beside the same arena seeds of the generator without obstacles where those rows are in the "
             "report (the same walls; only the seeds and drift levels both sides ran):", "",
             table(["algorithm", "arenas"] + [f"sigma {s:g}" for s in sigmas], out), ""]
    if rows["furnished"].nunique() > 1:
        fits = interaction(rows, "furnished", "obstacles")
        fit_rows = [[paper.NAMES.get(a, a)] + [f"{r[k]:.3g}" for k in ("sigma", "obstacles", "sigma:obstacles", "p")]
                    for a, r in fits.iterrows()]
        worse = [paper.NAMES.get(a, a) for a, r in fits.iterrows() if r["sigma:obstacles"] < 0 and r["p"] < 0.05]
        parts += ["Logistic regression per algorithm, `success ~ sigma * obstacles` (obstacles 0/1):", "",
                  table(["algorithm", "sigma", "obstacles", "sigma:obstacles", "p (sigma:obstacles)"], fit_rows), "",
                  (f"Drift hurts more with obstacles (p < 0.05) for: {', '.join(worse)}." if worse else
                   "No algorithm shows a significant negative sigma x obstacles interaction (p < 0.05)."), ""]
    parts += [f"![obstacles]({f})" for f in figures if f.endswith(".png")] + [""]
    return "\n".join(parts) + "\n"
