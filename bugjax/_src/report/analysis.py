"""From episode rows to the study's numbers: success rates, length summaries, regressions.

A sweep (one config hash) holds a *study* of a noise axis when that axis takes two or more
values among the rows whose other noise axes are all zero (the paper varies one noise source
at a time; fig13's union of grids yields two studies, p_FP at p_FN = 0 and p_FN at p_FP = 0).
Studies are found per sweep and per (odometry model, FP model) within it, never across sweeps,
so arenas shared by two sweeps are not counted twice and two models are never pooled. A study
of a model other than the default is labelled with it (``StudyResult.variant``). An odometry
study that runs algorithms beyond the study's six is a *zoo* (``StudyResult.zoo``): it gets its
own report section and never stands in for the paper's Fig. 11 in the findings.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from bugjax._src.metrics import LENGTH_METRICS
from bugjax._src.report import paper, stats
from bugjax._src.report.design import exceeds, first_seed, seeds_per_cell
from bugjax._src.sweep.config import DEFAULT_FP_MODEL

# How a report names a false-positive model other than the default (bugjax._src.noise.FP_MODELS).
FP_MODEL_NOTES = {"paper": "FP model `paper`: one draw per second, every FP reverses",
                  "aliasing": "FP model `aliasing`: p_fp scaled by the similarity to a stored signature"}


@dataclass
class StudyResult:
    """One noise axis of one sweep, with everything the report prints about it."""

    sweep: str
    config_hash: str
    study: paper.Study
    rows: pd.DataFrame  # the episodes of this study
    levels: list[float]
    algorithms: list[str]
    success: pd.DataFrame  # algorithm x level: success fraction
    counts: pd.DataFrame  # algorithm x level: episodes
    length: pd.DataFrame  # (algorithm, level) x {mean, median, q1, q3, std}
    linear: dict[str, stats.Regression] = field(default_factory=dict)
    logistic: dict[str, stats.Regression] = field(default_factory=dict)
    bootstrap: dict[str, tuple[pd.DataFrame, pd.DataFrame]] = field(default_factory=dict)
    odometry_model: str = "heading"
    fp_model: str = DEFAULT_FP_MODEL
    zoo: bool = False  # an odometry study with algorithms beyond the study's six
    length_metric: str = "bugjax"  # what normalised_length is (bugjax._src.metrics.LENGTH_METRICS)
    other_lengths: dict[str, pd.DataFrame] = field(default_factory=dict)  # metric -> algorithm x level medians
    bootstrap_seeds: int = 1  # episode seeds per cell of the rows; Tables D.2/D.3 read the first only

    @property
    def variant(self) -> str:
        """What sets this study apart from the default models ("" for the defaults' study)."""
        if self.fp_model == DEFAULT_FP_MODEL:
            return ""
        return FP_MODEL_NOTES.get(self.fp_model, f"FP model `{self.fp_model}`")

    @property
    def label(self) -> str:
        """The noise axis' label; the ``paper`` FP model draws p(FP) once per second, not per tick."""
        if self.study.axis == "p_fp" and self.fp_model == "paper":
            return self.study.label.replace("per tick", "per second")
        return self.study.label

    @property
    def n_arenas(self) -> int:
        return int(self.rows["arena_index"].nunique())

    def rate(self, algorithm: str, level: float) -> float:
        try:
            return float(self.success.loc[algorithm, level])
        except KeyError:
            return float("nan")


def _ordered(algorithms) -> list[str]:
    order = list(paper.NAMES)
    return sorted(set(algorithms), key=lambda a: (order.index(a) if a in order else len(order), a))


def study_rows(df: pd.DataFrame, axis: str) -> pd.DataFrame:
    """Rows whose noise axes other than ``axis`` are all zero."""
    keep = np.ones(len(df), dtype=bool)
    for other in paper.NOISE_AXES:
        if other != axis:
            keep &= df[other].to_numpy() == 0.0
    return df[keep]


def length_metric(rows: pd.DataFrame) -> str:
    """Which of ``LENGTH_METRICS`` the rows' ``normalised_length`` is (tables written before the
    study's metrics existed: bugjax's)."""
    for name, column in LENGTH_METRICS.items():
        if column in rows and rows[column].notna().any() and np.allclose(
                rows[column].to_numpy(np.float64), rows["normalised_length"].to_numpy(np.float64), equal_nan=True):
            return name
    return "bugjax"


def analyse_study(
    df: pd.DataFrame, study: paper.Study, n_resamples: int = stats.N_RESAMPLES, seed: int = 0
) -> StudyResult | None:
    """The study of ``study.axis`` in one sweep's rows, or None when that axis is not varied."""
    rows = study_rows(df, study.axis)
    levels = sorted(rows[study.axis].unique().tolist())
    if len(levels) < 2:
        return None
    algorithms = _ordered(rows["algorithm"].unique())
    grouped = rows.groupby(["algorithm", study.axis])
    success = grouped["success"].mean().unstack(study.axis).reindex(index=algorithms, columns=levels)
    counts = grouped.size().unstack(study.axis).reindex(index=algorithms, columns=levels).fillna(0).astype(int)
    length = grouped["normalised_length"].agg(
        mean="mean", median="median", q1=lambda v: v.quantile(0.25), q3=lambda v: v.quantile(0.75), std="std"
    )
    metric = length_metric(rows)
    others = {name: grouped[column].median().unstack(study.axis).reindex(index=algorithms, columns=levels)
              for name, column in LENGTH_METRICS.items()
              if name != metric and column in rows and rows[column].notna().any()}
    result = StudyResult(
        sweep=str(df["sweep"].iloc[0]), config_hash=str(df["config_hash"].iloc[0]), study=study, rows=rows,
        levels=levels, algorithms=algorithms, success=success, counts=counts, length=length,
        zoo=study.key == "odometry" and not set(algorithms) <= set(paper.STUDY_ALGORITHMS),
        length_metric=metric, other_lengths=others,
    )
    for a in algorithms:
        sub = rows[rows["algorithm"] == a]
        x = sub[study.axis].to_numpy() * study.regression_scale
        result.linear[a] = stats.linear_regression(x, sub["normalised_length"].to_numpy())
        result.logistic[a] = stats.logistic_regression(x, sub["success"].to_numpy())
    if study.key == "odometry" and not result.zoo:
        # The pooled-resample test takes its values as independent: with several episode seeds per
        # arena (copies of one another at sigma 0) it reads the study's one run per arena.
        zero = rows[rows[study.axis] == 0.0]
        result.bootstrap_seeds = seeds_per_cell(zero, study.axis)
        zero = first_seed(zero, study.axis)
        present = [a for a in paper.BOOTSTRAP_ORDER if a in set(zero["algorithm"])]
        if len(present) >= 2:
            for table, metric in paper.BOOTSTRAP_METRIC.items():
                samples = {a: zero.loc[zero["algorithm"] == a, metric].to_numpy(dtype=np.float64) for a in present}
                result.bootstrap[table] = stats.bootstrap_similarity(samples, n_resamples=n_resamples, seed=seed)
    return result


def analyse(df: pd.DataFrame, n_resamples: int = stats.N_RESAMPLES, seed: int = 0) -> list[StudyResult]:
    """Every study in every sweep of ``df`` (rows from one or more sweeps), sweep by sweep."""
    results = []
    for _, sweep_rows in df.groupby("config_hash", sort=False):
        odo_models = sweep_rows["odometry_model"].unique()
        fp_models = sweep_rows["fp_model"].unique()
        # a sweep over several models holds a study per model combination
        for (model, fp_model), rows in sweep_rows.groupby(["odometry_model", "fp_model"], sort=False):
            for study in paper.STUDIES.values():
                found = analyse_study(rows, study, n_resamples=n_resamples, seed=seed)
                if found is not None:
                    found.odometry_model, found.fp_model = model, fp_model
                    if len(odo_models) > 1:
                        found.sweep = f"{found.sweep}-{model}"
                    if len(fp_models) > 1:
                        found.sweep = f"{found.sweep}-fp_{fp_model}"
                    results.append(found)
    return results


def split_seeds(best: dict[str, StudyResult], n_resamples: int = stats.N_RESAMPLES,
                seed: int = 0) -> dict[int, dict[str, StudyResult]]:
    """Each study of ``best`` analysed again on each of its episode seeds alone: episode seed ->
    study key -> result (each a study-sized draw of the same arenas); empty when no study holds
    more than one seed. The findings are judged on every draw (``findings.evaluate``)."""
    seeds = sorted({int(s) for r in best.values() for s in r.rows["seed"].unique()})
    if len(seeds) < 2:
        return {}
    out: dict[int, dict[str, StudyResult]] = {}
    for s in seeds:
        out[s] = {}
        for key, r in best.items():
            found = analyse_study(r.rows[r.rows["seed"] == s], r.study, n_resamples=n_resamples, seed=seed)
            if found is not None:
                found.odometry_model, found.fp_model, found.sweep = r.odometry_model, r.fp_model, r.sweep
                out[s][key] = found
    return out


def best_by_study(results: list[StudyResult]) -> dict[str, StudyResult]:
    """For each study key, the result with the most episodes (the full study over a quick one);
    zoo studies are not the paper's and never count. A result at the study's design (200 arenas,
    one episode each) wins over a larger one (``bugjax._src.report.design.exceeds``): the paper's
    findings are judged at the paper's sample size, where its similarity tests mean what they
    meant there; a larger sweep stands in only where no study-sized one exists.

    A default-FP-model result wins over any other FP model's, which stands in only where no
    default one exists; each other FP model's best is also kept under ``"<key>/<model>"``
    (e.g. ``"false_positive/paper"``) for the findings about that model. Before size, a result
    that runs more of the paper study's algorithms wins, then one that holds all of the paper's
    levels: a study beyond the paper that varies the same axis (two algorithms, or levels of its
    own) stands in only where the paper's study is missing.
    """
    best: dict[str, StudyResult] = {}

    def rank(r):
        covers = len(set(r.algorithms) & set(r.study.algorithms))
        levels = all(np.isclose(r.levels, lv).any() for lv in r.study.levels)
        return r.fp_model == DEFAULT_FP_MODEL, covers, levels, not exceeds(r.rows, r.study.axis), len(r.rows)

    for r in results:
        if r.zoo:
            continue
        keys = [r.study.key] + ([f"{r.study.key}/{r.fp_model}"] if r.fp_model != DEFAULT_FP_MODEL else [])
        for key in keys:
            if key not in best or rank(r) > rank(best[key]):
                best[key] = r
    return best
