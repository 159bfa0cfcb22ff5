"""Report sections of the sensor studies: range-sensor noise, NLOS distance, aliasing recognition.

Each section takes the episode rows of the planar robot whose other noise axes are at zero (or
their defaults) and answers its study's question with success rates and paired differences
(the same arenas and episode seeds under both settings; 95 % normal interval of the mean
per-episode difference):

- range noise (``experiments/range_noise.toml``): for each rangefinder fault alone (Gaussian
  sigma, dropout, spurious returns), success per algorithm and level, and the loss from the
  noise-free success at each algorithm's worst level;
- NLOS (``experiments/nlos.toml``): each NLOS model against the Gaussian distance noise of the
  same mean absolute error. The error of an NLOS model depends on how many walls lie between
  robot and target, so its mean absolute error is computed over wall counts from the sweep's own
  arenas (``bugjax._src.report.nlos_level``); the Gaussian level nearest to the matched sigma
  is the comparison;
- aliasing (``experiments/aliasing.toml``): each aliasing level against the flat ``tick`` model
  at the mean rate measured for it (``experiments/lab/aliasing_match.py``): the k-th non-zero
  flat level is the match of the k-th non-zero aliasing level, in increasing order.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from bugjax._src.control.registry import COLORS
from bugjax._src.report import figures, paper
from bugjax._src.report.markdown import table
from bugjax._src.report.nlos_level import matched_sigma, wall_counts
from envgen.generate import generate

RANGE_AXES = {"range_sigma": "range noise sigma (m)", "range_dropout": "dropout rate",
              "range_spurious": "spurious-return rate"}
NLOS_AXES = ("nlos_bias", "nlos_sigma")
_KEY = ["arena_index", "seed"]


def _zero(df, columns) -> np.ndarray:
    return (df[list(columns)] == 0).all(axis=1).to_numpy()


def plain(df: pd.DataFrame) -> np.ndarray:
    """Rows without range noise and NLOS error (the other studies' rows)."""
    return _zero(df, (*RANGE_AXES, *NLOS_AXES))


def _planar(df):
    return df[df["robot"] == "planar"]


def range_rows(df):
    d = _planar(df)
    return d[_zero(d, ("odometry_sigma", "p_fp", "p_fn", "distance_sigma", *NLOS_AXES)) & (d["fp_model"] == "tick")]


def nlos_rows(df):
    d = _planar(df)
    return d[_zero(d, ("odometry_sigma", "p_fp", "p_fn", *RANGE_AXES))]


def aliasing_rows(df):
    d = _planar(df)
    d = d[_zero(d, ("odometry_sigma", "p_fn", "distance_sigma", *RANGE_AXES, *NLOS_AXES))]
    return d[d["fp_model"].isin(["tick", "aliasing"])]


def has_range(df) -> bool:
    return bool((range_rows(df)[list(RANGE_AXES)] > 0).any(axis=None))


def has_nlos(df) -> bool:
    rows = nlos_rows(df)
    return bool((rows["nlos_bias"] > 0).any()) and bool(((rows["nlos_bias"] == 0) & (rows["distance_sigma"] > 0)).any())


def has_aliasing(df) -> bool:
    rows = aliasing_rows(df)
    return bool(((rows["fp_model"] == "aliasing") & (rows["p_fp"] > 0)).any()) and bool(
        ((rows["fp_model"] == "tick") & (rows["p_fp"] > 0)).any())


def _algorithms(rows) -> list[str]:
    order = list(paper.NAMES)
    return sorted(rows["algorithm"].unique(), key=lambda a: (order.index(a) if a in order else len(order), a))


def paired(a: pd.DataFrame, b: pd.DataFrame) -> tuple[float, float, int]:
    """Mean success difference ``a - b`` over episodes present in both (same arena and seed),
    its 95 % half width and the number of pairs."""
    m = a[_KEY + ["success"]].merge(b[_KEY + ["success"]], on=_KEY, suffixes=("_a", "_b"))
    d = m["success_a"].astype(float).to_numpy() - m["success_b"].astype(float).to_numpy()
    if len(d) == 0:
        return float("nan"), float("nan"), 0
    half = 1.96 * d.std(ddof=1) / np.sqrt(len(d)) if len(d) > 1 else float("nan")
    return float(d.mean()), float(half), len(d)


def _pp(diff, half) -> str:
    return f"{100 * diff:+.1f} ± {100 * half:.1f}"


def _save(fig, folder: Path, stem: str) -> list[Path]:
    for ax in fig.axes:
        ax.set_ylim(-3, 103)
    return figures.save(fig, folder, stem)


def _plt():
    matplotlib.use("Agg")

    return plt


# --- range noise ---------------------------------------------------------------------------------

def range_studies(df) -> dict[str, pd.DataFrame]:
    """Per fault: rows with only that range axis non-zero (its zero level included)."""
    rows = range_rows(df)
    out = {}
    for axis in RANGE_AXES:
        sub = rows[_zero(rows, [a for a in RANGE_AXES if a != axis])]
        if sub[axis].nunique() >= 2:
            out[axis] = sub
    return out


def range_loss(sub: pd.DataFrame, axis: str) -> pd.DataFrame:
    """Per algorithm: noise-free success, success at the largest level, and the paired loss."""
    top = sub[axis].max()
    recs = []
    for a in _algorithms(sub):
        mine = sub[sub["algorithm"] == a]
        clean, worst = mine[mine[axis] == 0], mine[mine[axis] == top]
        diff, half, n = paired(worst, clean)
        recs.append(dict(algorithm=a, level=top, clean=clean["success"].mean(), worst=worst["success"].mean(),
                         change=diff, loss=0.0 - diff, half=half, n=n))
    return pd.DataFrame(recs).set_index("algorithm")


def range_figure(df, folder: Path, stem: str = "range_noise") -> list[Path]:
    plt = _plt()
    studies = range_studies(df)
    fig, axes = plt.subplots(1, len(studies), figsize=(4.3 * len(studies), 3.8), sharey=True,
                             constrained_layout=True, squeeze=False)
    for ax, (axis, sub) in zip(axes[0], studies.items()):
        s = sub.groupby(["algorithm", axis])["success"].mean()
        for a in _algorithms(sub):
            ax.plot(s[a].index, 100 * s[a].to_numpy(), marker="o", color=COLORS.get(a), label=paper.NAMES.get(a, a))
        ax.set_xlabel(RANGE_AXES[axis])
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success (%)")
    axes[0][-1].legend(fontsize=8)
    return _save(fig, folder, f"{stem}_success")


def range_section(df, figures: list[str]) -> str:
    parts = ["## Range-sensor noise", "",
             "Success per algorithm with one rangefinder fault at a time (every ray and tick independently: "
             "Gaussian noise on returns, dropouts reading the 2 m maximum, spurious short returns), and the "
             "loss at the largest level from the noise-free success (percentage points, paired by arena; 95 % "
             "interval).", ""]
    answers = []
    for axis, sub in range_studies(df).items():
        s = sub.groupby(["algorithm", axis])["success"].mean().unstack(axis)
        levels = list(s.columns)
        loss = range_loss(sub, axis)
        rows = [[paper.NAMES.get(a, a), *[f"{100 * s.loc[a, lv]:.1f}" for lv in levels],
                 _pp(loss.loc[a, "change"], loss.loc[a, "half"])] for a in loss.index]
        parts += [f"### {RANGE_AXES[axis]}", "",
                  table(["algorithm", *[f"{lv:g}" for lv in levels], f"change at {levels[-1]:g} (pp)"], rows), ""]
        ranked = loss.sort_values("loss")
        answers.append(f"at {RANGE_AXES[axis]} {levels[-1]:g}: " + ", ".join(
            f"{paper.NAMES.get(a, a)} {100 * r.loss:.1f}" for a, r in ranked.iterrows()))
    parts += [f"![range noise]({f})" for f in figures if f.endswith(".png")] + [""]
    parts += ["**Answer** (loss in success, percentage points, least first): " + "; ".join(answers) + ".", ""]
    return "\n".join(parts)


# --- NLOS ----------------------------------------------------------------------------------------

def nlos_counts(df, arenas: int = 20, points: int = 200) -> np.ndarray | None:
    """Wall counts from up to ``arenas`` of the NLOS rows' generated arenas (None without any)."""
    seeds = sorted(int(s) for s in nlos_rows(df)["arena_seed"].dropna().unique())[:arenas]
    if not seeds:
        return None

    return wall_counts([generate(seed=s) for s in seeds], points)


def nlos_pairs(df, counts) -> pd.DataFrame:
    """Each NLOS model with its mean absolute error, matched sigma and the Gaussian level used."""
    rows = nlos_rows(df)
    gauss = sorted(rows.loc[rows["nlos_bias"] == 0, "distance_sigma"].unique())
    models = rows.loc[rows["nlos_bias"] > 0, ["distance_sigma", "nlos_bias", "nlos_sigma"]].drop_duplicates()
    recs = []
    for (s0, b, s), rank in zip(models.sort_values("nlos_bias").itertuples(index=False), range(len(models))):
        if counts is not None:
            mae, rms, sigma_g = matched_sigma(counts, s0, b, s)
            level = min(gauss, key=lambda g: abs(g - sigma_g))
        else:  # no generated arenas: the k-th largest Gaussian levels, in order
            mae = rms = sigma_g = float("nan")
            level = gauss[len(gauss) - len(models) + rank]
        recs.append(dict(sigma0=s0, bias=b, sigma=s, mae=mae, rms=rms, matched=sigma_g, gaussian=level))
    return pd.DataFrame(recs)


def _nlos_success(rows, p):
    return rows[(rows["nlos_bias"] == p.bias) & (rows["nlos_sigma"] == p.sigma) & (rows["distance_sigma"] == p.sigma0)]


def nlos_figure(df, folder: Path, counts, stem: str = "nlos") -> list[Path]:
    plt = _plt()
    rows, pairs = nlos_rows(df), nlos_pairs(df, counts)
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    gauss = rows[rows["nlos_bias"] == 0]
    for a in _algorithms(rows):
        g = gauss[gauss["algorithm"] == a].groupby("distance_sigma")["success"].mean()
        ax.plot(g.index * np.sqrt(2 / np.pi), 100 * g.to_numpy(), marker="o", color=COLORS.get(a),
                label=f"{paper.NAMES.get(a, a)} Gaussian")
        mine = rows[rows["algorithm"] == a]
        x = pairs["mae"] if counts is not None else pairs["gaussian"] * np.sqrt(2 / np.pi)
        y = [100 * _nlos_success(mine, p)["success"].mean() for p in pairs.itertuples()]
        ax.plot(x, y, marker="s", ls="--", color=COLORS.get(a), label=f"{paper.NAMES.get(a, a)} NLOS")
    ax.set_xlabel("mean absolute distance error (m)")
    ax.set_ylabel("success (%)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, folder, f"{stem}_success")


def nlos_section(df, figures: list[str], counts) -> str:
    rows, pairs = nlos_rows(df), nlos_pairs(df, counts)
    algos = _algorithms(rows)
    table_rows, answers = [], []
    for p in pairs.itertuples():
        cells = [f"{p.bias:g} / {p.sigma:g}", f"{p.mae:.3f}", f"{p.matched:.3f}", f"{p.gaussian:g}"]
        for a in algos:
            mine = rows[rows["algorithm"] == a]
            n = _nlos_success(mine, p)
            g = mine[(mine["nlos_bias"] == 0) & (mine["distance_sigma"] == p.gaussian)]
            diff, half, _ = paired(n, g)
            cells += [f"{100 * n['success'].mean():.1f}", f"{100 * g['success'].mean():.1f}", _pp(diff, half)]
            answers.append(f"{paper.NAMES.get(a, a)} {100 * n['success'].mean():.1f} % vs "
                           f"{100 * g['success'].mean():.1f} % at {p.bias:g} m/wall")
        table_rows.append(cells)
    header = ["bias / sigma per wall (m)", "mean abs error (m)", "matched sigma (m)", "Gaussian used (m)"]
    for a in algos:
        name = paper.NAMES.get(a, a)
        header += [f"{name} NLOS %", f"{name} Gaussian %", f"{name} NLOS - Gaussian (pp)"]
    how = ("over wall counts at uniform free positions of the sweep's first arenas (bugjax._src.report.nlos_level)"
           if counts is not None else "not computed (no generated arenas): Gaussian levels paired by rank")
    parts = ["## NLOS distance to target", "",
             "A UWB-like ranging model (line-of-sight N(d, sigma0^2), plus bias and variance per wall between "
             "robot and target, touching boxes one wall) against Gaussian distance noise of the same mean "
             f"absolute error; the mean error is {how}. Differences are paired by arena (95 % interval).", "",
             table(header, table_rows), ""]
    parts += [f"![NLOS]({f})" for f in figures if f.endswith(".png")] + [""]
    parts += ["**Answer** (success under NLOS vs the matched Gaussian): " + "; ".join(answers) + ".", ""]
    return "\n".join(parts)


# --- aliasing ------------------------------------------------------------------------------------

def aliasing_pairs(df) -> list[tuple[float, float]]:
    """(aliasing p_fp, matched flat p_fp), the k-th non-zero levels of each model in order."""
    rows = aliasing_rows(df)
    alias = sorted(rows.loc[(rows["fp_model"] == "aliasing") & (rows["p_fp"] > 0), "p_fp"].unique())
    flat = sorted(rows.loc[(rows["fp_model"] == "tick") & (rows["p_fp"] > 0), "p_fp"].unique())
    return list(zip(alias, flat))


def aliasing_figure(df, folder: Path, stem: str = "aliasing") -> list[Path]:
    plt = _plt()
    rows, pairs = aliasing_rows(df), aliasing_pairs(df)
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    for a in _algorithms(rows):
        mine = rows[rows["algorithm"] == a]
        flat = mine[mine["fp_model"] == "tick"].groupby("p_fp")["success"].mean()
        ax.plot(flat.index, 100 * flat.to_numpy(), marker="o", color=COLORS.get(a),
                label=f"{paper.NAMES.get(a, a)} flat")
        base = flat.get(0.0, np.nan)
        ys = [base] + [mine[(mine["fp_model"] == "aliasing") & (mine["p_fp"] == p)]["success"].mean() for p, _ in pairs]
        ax.plot([0.0] + [m for _, m in pairs], 100 * np.asarray(ys), marker="s", ls="--", color=COLORS.get(a),
                label=f"{paper.NAMES.get(a, a)} aliasing")
    ax.set_xlabel("mean FP rate per wall-following tick")
    ax.set_ylabel("success (%)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, folder, f"{stem}_success")


def aliasing_section(df, figures: list[str]) -> str:
    rows, pairs = aliasing_rows(df), aliasing_pairs(df)
    algos = _algorithms(rows)
    table_rows, answers = [], []
    for peak, match in pairs:
        cells = [f"{peak:g}", f"{match:g}"]
        for a in algos:
            mine = rows[rows["algorithm"] == a]
            al = mine[(mine["fp_model"] == "aliasing") & (mine["p_fp"] == peak)]
            fl = mine[(mine["fp_model"] == "tick") & (mine["p_fp"] == match)]
            diff, half, _ = paired(al, fl)
            cells += [f"{100 * al['success'].mean():.1f}", f"{100 * fl['success'].mean():.1f}", _pp(diff, half)]
            answers.append(f"{paper.NAMES.get(a, a)} {100 * al['success'].mean():.1f} % vs "
                           f"{100 * fl['success'].mean():.1f} % at mean rate {match:g}")
        table_rows.append(cells)
    header = ["aliasing p_fp (peak)", "matched flat p_fp"]
    for a in algos:
        name = paper.NAMES.get(a, a)
        header += [f"{name} aliasing %", f"{name} flat %", f"{name} aliasing - flat (pp)"]
    scales = sorted(rows.loc[rows["fp_model"] == "aliasing", "alias_scale"].unique())
    parts = ["## Aliasing recognition failures", "",
             "False positives whose probability is p_fp times the similarity of the ranges to a stored hit "
             f"point's signature (scale {', '.join(f'{s:g}' for s in scales)} m) against the flat per-tick model at "
             "the mean rate measured for each level (experiments/lab/aliasing_match.py). Differences are paired "
             "by arena (95 % interval).", "", table(header, table_rows), ""]
    parts += [f"![aliasing]({f})" for f in figures if f.endswith(".png")] + [""]
    parts += ["**Answer** (success under aliasing vs the flat model of the same mean rate): " + "; ".join(answers)
              + ".", ""]
    return "\n".join(parts)


def has_any(df) -> bool:
    return has_range(df) or has_nlos(df) or has_aliasing(df)


def sections(df, folder: Path) -> list[str]:
    """The markdown sections (figures written into ``folder``) of the sensor studies in ``df``,
    sweep by sweep (a study never pools two sweeps' rows)."""
    out = []
    name = lambda paths: [f"figures/{p.name}" for p in paths]  # noqa: E731
    for _, rows in df.groupby("config_hash", sort=False):
        sweep = str(rows["sweep"].iloc[0])
        title = lambda text: text.replace("\n", f" (sweep `{sweep}`)\n", 1)  # noqa: E731
        if has_range(rows):
            out.append(title(range_section(rows, name(range_figure(rows, folder, f"{sweep}_range_noise")))))
        if has_nlos(rows):
            counts = nlos_counts(rows)
            out.append(title(nlos_section(rows, name(nlos_figure(rows, folder, counts, f"{sweep}_nlos")), counts)))
        if has_aliasing(rows):
            out.append(title(aliasing_section(rows, name(aliasing_figure(rows, folder, f"{sweep}_aliasing")))))
    return out
