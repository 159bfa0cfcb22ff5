"""Report section on precision: what an odometry sweep larger than the study's design buys.

The study ran each algorithm once in each of 200 arenas per noise level (paper section 5.1). An
odometry study whose rows hold more (:func:`exceeds`: more than :data:`STUDY_ARENAS` arenas, or more
than :data:`STUDY_SEEDS` episode seed for some arena, algorithm and level) gets this section: per
algorithm and level the success rate and the mean normalised length (failures included, as the
report's other tables), each with a 95 % interval on all of its rows and on its study-sized subset
(:func:`study_subset`: the first 200 arenas by arena index, each cell's first episode seed).

Episodes of one arena are correlated, so the intervals come from a cluster bootstrap: arenas are
drawn with replacement and a cell's statistic is the ratio of its weighted sums. One draw of arena
weights serves every algorithm and level, so differences between algorithms are paired by arena, as
the sweep runs them. The design effect is the bootstrap variance over the naive one (independent
episodes: p(1-p)/n, s^2/n); n / deff is how many independent episodes the cell's data is worth.

A pair of algorithms at one level is *separable* when the 95 % cluster-bootstrap interval of their
difference excludes zero; the section counts the pairs that only the whole sweep separates. The
pooled-resample test of Tables D.2/D.3 (``stats.bootstrap_pvalue``) is not used here: it resamples
episodes as independent, so ten seeds of one arena would count as ten arenas' evidence, and its cost
grows with the episodes per resample and pair.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from bugjax._src.report import paper, stats
from bugjax._src.report.design import (
    STUDY_ARENAS,
    exceeds,
    seeds_per_cell,
    study_subset,
)
from bugjax._src.report.figures import COLORS, save
from bugjax._src.report.markdown import table

MAX_RESAMPLES = 20_000  # interval ends settle long before; bounds memory at 2,000 arenas
BLOCK = 1000  # resamples drawn at once
METRICS = ("success", "normalised_length")


def _quantiles(x: np.ndarray, axis=None) -> np.ndarray:
    """The 2.5 and 97.5 % quantiles, NaN where a cell has no data (no warning for it)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return np.nanquantile(x, [stats.ALPHA / 2, 1 - stats.ALPHA / 2], axis=axis)


@dataclass
class Bootstrap:
    """Cluster-bootstrap summary of one set of rows; cells are (algorithm, level), C of them.

    ``estimate``, ``naive_var`` and ``n``: metric -> (C,) arrays; ``replicates``: metric -> (B, C).
    """

    cells: pd.MultiIndex
    n_arenas: int
    estimate: dict
    replicates: dict
    naive_var: dict
    n: dict

    def interval(self, metric: str) -> tuple[np.ndarray, np.ndarray]:
        """The 95 % percentile interval's ends, each (C,)."""
        lo, hi = _quantiles(self.replicates[metric], axis=0)
        return lo, hi

    def half_width(self, metric: str) -> np.ndarray:
        lo, hi = self.interval(metric)
        return (hi - lo) / 2

    def design_effect(self, metric: str) -> np.ndarray:
        """Cluster (bootstrap) variance over the naive variance of independent episodes."""
        with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            return np.nanvar(self.replicates[metric], axis=0, ddof=1) / self.naive_var[metric]

    def separable(self, metric: str, a: str, b: str, level: float) -> bool:
        """Whether the 95 % interval of ``a - b`` at ``level`` excludes zero (paired by arena)."""
        rep = self.replicates[metric]
        d = rep[:, self.cells.get_loc((a, level))] - rep[:, self.cells.get_loc((b, level))]
        if not np.isfinite(d).any():
            return False
        lo, hi = _quantiles(d)
        return bool(lo > 0 or hi < 0)


def cluster_bootstrap(rows: pd.DataFrame, axis: str, cells: pd.MultiIndex, n_resamples: int = stats.N_RESAMPLES,
                      seed: int = 0) -> Bootstrap:
    """Resample ``rows``' arenas with replacement ``n_resamples`` times (at most :data:`MAX_RESAMPLES`),
    seeded; per resample and cell, the success rate and the mean finite normalised length."""
    arena, n_arenas = pd.factorize(rows["arena_index"])[0], rows["arena_index"].nunique()
    cell = cells.get_indexer(pd.MultiIndex.from_arrays([rows["algorithm"], rows[axis]]))
    keep = cell >= 0
    flat, size = arena[keep] * len(cells) + cell[keep], n_arenas * len(cells)
    sums = lambda w: np.bincount(flat, weights=w, minlength=size).reshape(n_arenas, len(cells))  # noqa: E731
    length = rows["normalised_length"].to_numpy(np.float64)[keep]
    finite = np.isfinite(length)
    length = np.where(finite, length, 0.0)
    parts = {"success": (sums(rows["success"].to_numpy(np.float64)[keep]), sums(np.ones(len(flat)))),
             "normalised_length": (sums(length), sums(finite.astype(np.float64)))}
    stacked = np.concatenate([m for pair in parts.values() for m in pair], axis=1)  # (A, 4C)
    rng, n_resamples = np.random.default_rng(seed), min(n_resamples, MAX_RESAMPLES)
    blocks = []
    for done in range(0, n_resamples, BLOCK):
        m = min(BLOCK, n_resamples - done)
        draws = rng.integers(0, n_arenas, size=(m, n_arenas)) + n_arenas * np.arange(m)[:, None]
        weights = np.bincount(draws.ravel(), minlength=m * n_arenas).reshape(m, n_arenas).astype(np.float64)
        blocks.append(weights @ stacked)
    totals = np.concatenate(blocks).reshape(n_resamples, 4, len(cells))
    estimate, replicates, naive, n = {}, {}, {}, {}
    sq = sums(length ** 2).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        for k, (metric, (num, den)) in enumerate(parts.items()):
            n[metric] = den.sum(axis=0)
            estimate[metric] = num.sum(axis=0) / n[metric]
            replicates[metric] = totals[:, 2 * k] / totals[:, 2 * k + 1]
        p = estimate["success"]
        naive["success"] = p * (1 - p) / n["success"]
        nl, ml = n["normalised_length"], estimate["normalised_length"]
        naive["normalised_length"] = (sq - nl * ml ** 2) / (nl - 1) / nl
    return Bootstrap(cells, n_arenas, estimate, replicates, naive, n)


def compare(rows: pd.DataFrame, axis: str, algorithms: list[str], levels: list[float],
            n_resamples: int = stats.N_RESAMPLES, seed: int = 0) -> tuple[Bootstrap, Bootstrap]:
    """(full, subset): the cluster bootstrap of all rows and of the study-sized subset."""
    cells = pd.MultiIndex.from_product([algorithms, levels])
    seeds = [int(np.random.SeedSequence([seed, i]).generate_state(1)[0]) for i in (0, 1)]
    full = cluster_bootstrap(rows, axis, cells, n_resamples, seeds[0])
    return full, cluster_bootstrap(study_subset(rows, axis), axis, cells, n_resamples, seeds[1])


def decisions(full: Bootstrap, sub: Bootstrap, algorithms: list[str], levels: list[float]) -> pd.DataFrame:
    """Per metric and level: pairs, separable on the subset and on all rows, and the pairs gained."""
    out = []
    for metric in METRICS:
        for lv in levels:
            pairs = list(combinations(algorithms, 2))
            on_sub = {p for p in pairs if sub.separable(metric, *p, lv)}
            on_full = {p for p in pairs if full.separable(metric, *p, lv)}
            out.append({"metric": metric, "level": lv, "pairs": len(pairs), "subset": len(on_sub),
                        "full": len(on_full), "gained": [p for p in pairs if p in on_full - on_sub],
                        "lost": [p for p in pairs if p in on_sub - on_full]})
    return pd.DataFrame(out)


def _name(a: str) -> str:
    return paper.NAMES.get(a, a)


def _cell(value: float, lo: float, hi: float, scale: float, digits: int) -> str:
    if not np.isfinite(value):
        return "n/a"
    return f"{scale * value:.{digits}f} [{scale * lo:.{digits}f}, {scale * hi:.{digits}f}]"


def _num(x: float, fmt: str) -> str:
    return format(x, fmt) if np.isfinite(x) else "n/a"


def precision_table(full: Bootstrap, sub: Bootstrap, metric: str) -> str:
    scale, digits = (100.0, 1) if metric == "success" else (1.0, 3)
    (flo, fhi), (slo, shi) = full.interval(metric), sub.interval(metric)
    fhw, shw, deff = full.half_width(metric), sub.half_width(metric), full.design_effect(metric)
    rows = []
    for i, (a, lv) in enumerate(full.cells):
        ratio = shw[i] / fhw[i] if fhw[i] > 0 else np.nan
        rows.append([_name(a), f"{lv:g}", _cell(full.estimate[metric][i], flo[i], fhi[i], scale, digits),
                     _num(scale * fhw[i], f".{digits + 1}f"), int(full.n[metric][i]),
                     _cell(sub.estimate[metric][i], slo[i], shi[i], scale, digits),
                     _num(scale * shw[i], f".{digits + 1}f"), int(sub.n[metric][i]), _num(ratio, ".2f"),
                     _num(deff[i], ".2f"), _num(full.n[metric][i] / deff[i], ".0f")])
    return table(["algorithm", "sigma", "all rows [95 %]", "±", "n", "study-sized [95 %]", "±", "n",
                  "ratio of ±", "deff", "n / deff"], rows)


def _median(x) -> float:
    x = np.asarray(x, dtype=np.float64)
    x = x[np.isfinite(x)]
    return float(np.median(x)) if len(x) else float("nan")


def precision_figure(full: Bootstrap, sub: Bootstrap, folder: Path, stem: str) -> list[Path]:
    """Success vs sigma, one panel per algorithm: all rows as a line and band, the subset as error bars."""

    matplotlib.use("Agg")

    algorithms = list(dict.fromkeys(full.cells.get_level_values(0)))
    levels = np.array(sorted(set(full.cells.get_level_values(1))), dtype=np.float64)
    fig, axes = plt.subplots(1, len(algorithms), figsize=(2.6 * len(algorithms), 3), sharey=True, squeeze=False)
    (flo, fhi), (slo, shi) = full.interval("success"), sub.interval("success")
    dx = 0.08 * (np.ptp(levels) / max(len(levels) - 1, 1))
    for ax, a in zip(axes[0], algorithms):
        i = [full.cells.get_loc((a, lv)) for lv in levels]
        color = COLORS.get(a, "black")
        ax.fill_between(levels, 100 * flo[i], 100 * fhi[i], color=color, alpha=0.3,
                        label=f"{full.n_arenas} arenas, all seeds")
        ax.plot(levels, 100 * full.estimate["success"][i], "-", color=color)
        s = 100 * sub.estimate["success"][i]
        ax.errorbar(levels + dx, s, yerr=[s - 100 * slo[i], 100 * shi[i] - s], fmt="o", color="black", ms=3,
                    capsize=2, label=f"{sub.n_arenas} arenas, one seed")
        ax.set_title(_name(a), color=color)
        ax.set_xlabel("odometry sigma (m/tick)")
        ax.grid(alpha=0.3)
        ax.set_ylim(-3, 103)
    axes[0][0].set_ylabel("success (%), 95 % interval")
    axes[0][-1].legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    return save(fig, folder, stem, dpi=120)


def section(r, folder: Path, n_resamples: int = stats.N_RESAMPLES, seed: int = 0) -> str:
    """The precision section of odometry study ``r`` (an ``analysis.StudyResult``), its figure in ``folder``."""
    axis = r.study.axis
    full, sub = compare(r.rows, axis, r.algorithms, r.levels, n_resamples, seed)
    paths = precision_figure(full, sub, folder, f"{r.sweep}_precision")
    k, n_sub = seeds_per_cell(r.rows, axis), _median(sub.n["success"])
    n_full = _median(full.n["success"])
    expect_ep, expect_arena = np.sqrt(n_full / n_sub), np.sqrt(full.n_arenas / sub.n_arenas)
    b = min(n_resamples, MAX_RESAMPLES)
    parts = [f"## Precision: what {full.n_arenas} arenas x {k} seeds buy (sweep `{r.sweep}`, {len(r.rows)} episodes)",
             "", *[f"![precision](figures/{p.name})" for p in paths if p.suffix == ".png"], "",
             f"The study ran each algorithm once in each of {STUDY_ARENAS} arenas per level; this sweep holds "
             f"{full.n_arenas} arenas with up to {k} episode seeds each. Intervals are 95 % percentile intervals of a "
             f"cluster bootstrap over arenas ({b} resamples, seeded), on all rows and on the study-sized subset (the "
             f"first {STUDY_ARENAS} arenas by index, each cell's first seed). ± is the half-width, *ratio* the subset's "
             "over all rows', *deff* the design effect on all rows (cluster variance over that of independent "
             "episodes) and *n / deff* the independent episodes the cell's data is worth.", ""]
    titles = {"success": "Success rate (%)", "normalised_length": "Mean normalised length (failures included)"}
    for metric, title in titles.items():
        ratio = _median(sub.half_width(metric) / np.where(full.half_width(metric) > 0, full.half_width(metric), np.nan))
        deff = _median(full.design_effect(metric))
        worth = f" {k} seeds of one arena are worth {k / deff:.1f} independent episodes." if deff > 0 else ""
        parts += [f"### {title}", "", precision_table(full, sub, metric), "",
                  f"Median ratio of half-widths {ratio:.2f}: sqrt({n_full:.0f} / {n_sub:.0f} episodes) = "
                  f"{expect_ep:.2f} if every episode were independent, sqrt({full.n_arenas} / {sub.n_arenas} arenas) = "
                  f"{expect_arena:.2f} if the seeds of an arena were copies. Median design effect {deff:.2f}.{worth}", ""]
    table_ = decisions(full, sub, r.algorithms, r.levels)
    pairs = lambda found: ", ".join(f"{_name(a)}-{_name(o)}" for a, o in found) or "none"  # noqa: E731
    rows = [["success" if d.metric == "success" else "normalised length", f"{d.level:g}", d.pairs, d.subset, d.full,
             pairs(d.gained), pairs(d.lost)] for d in table_.itertuples()]
    gained = int(table_["gained"].map(len).sum())
    undecided = int((table_["pairs"] - table_["subset"]).sum())
    parts += ["### Decisions", "",
              "Pairs of algorithms at one level whose difference's 95 % cluster-bootstrap interval (paired by arena) "
              f"excludes zero. All rows separate {gained} of the {undecided} pairs the study-sized subset leaves "
              "undecided.", "",
              table(["metric", "sigma", "pairs", "separable, study-sized", "separable, all rows", "gained", "lost"],
                    rows), ""]
    return "\n".join(parts) + "\n"


def sections(results, folder: Path, n_resamples: int = stats.N_RESAMPLES, seed: int = 0) -> list[str]:
    """A precision section for each odometry study in ``results`` that exceeds the study's design."""
    return [section(r, folder, n_resamples, seed) for r in results
            if r.study.key == "odometry" and exceeds(r.rows, r.study.axis)]
