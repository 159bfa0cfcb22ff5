"""Statistics of the study's Appendix D: bootstrap similarity and noise regressions.

* :func:`bootstrap_similarity` (Tables D.2/D.3): for every pair of algorithms, a two-sided
  bootstrap test of "both samples come from the same distribution" on the difference of means,
  resampling with replacement from the pooled sample (the null), 10,000 resamples, seeded.
  Vectorised over resamples with numpy; resamples are drawn in blocks to bound memory.
* :func:`linear_regression` (Tables D.4, D.6, D.8, D.10): ordinary least squares of the
  normalised path length on the noise level (statsmodels OLS).
* :func:`logistic_regression` (Tables D.5, D.7, D.9, D.11): logistic regression of per-episode
  success on the noise level (statsmodels Logit) with McFadden's pseudo-R2. Beside the logit
  coefficients it reports the success probability at zero noise and the average marginal
  effect dP/dx, which are on the probability scale the paper's tables appear to use.
"""

from __future__ import annotations

import atexit
import multiprocessing
import os
import warnings
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
import pandas as pd
import statsmodels.api as sm
from scipy.special import expit
from statsmodels.tools.sm_exceptions import (
    PerfectSeparationError,
    PerfectSeparationWarning,
)

N_RESAMPLES = 10_000
ALPHA = 0.05
# Draws (pooled values x resamples, summed over pairs) above which the pairs run in processes
# (about 1 s of draws in one process): the fig11 study (1,000 episodes per algorithm, 2e8) and its
# per-seed splits do, a hand-made test's handful of episodes does not. The processes are started
# once and kept for every later table of the report (``_workers``), so their start-up (an import
# of this module, 1-3 s) is paid once.
PARALLEL_DRAWS = 100_000_000
_POOL: dict[int, ProcessPoolExecutor] = {}  # by its number of processes


def _clean(values) -> np.ndarray:
    a = np.asarray(values, dtype=np.float64).ravel()
    return a[np.isfinite(a)]


def bootstrap_pvalue(a, b, n_resamples: int = N_RESAMPLES, seed: int = 0, block: int = 1000) -> float:
    """Two-sided bootstrap p-value of H0 "a and b come from one distribution" (difference of means).

    Both samples are pooled (the null); each resample draws ``len(a)`` and ``len(b)`` values with
    replacement from the pool. p = (1 + #{|d*| >= |d|}) / (1 + n_resamples), never 0.
    Non-finite values are dropped first.
    """
    a, b = _clean(a), _clean(b)
    if len(a) == 0 or len(b) == 0:
        return float("nan")
    pooled = np.concatenate([a, b])
    observed = abs(a.mean() - b.mean())
    # A tolerance keeps ties (e.g. identical samples, d = 0) counted as "at least as extreme"
    # despite rounding in the resampled means.
    tol = 1e-12 * max(1.0, float(np.abs(pooled).max()))
    rng = np.random.default_rng(seed)
    extreme = 0
    done = 0
    while done < n_resamples:
        m = min(block, n_resamples - done)
        idx = rng.integers(0, len(pooled), size=(m, len(a) + len(b)))
        draws = pooled[idx]
        diff = draws[:, : len(a)].mean(axis=1) - draws[:, len(a) :].mean(axis=1)
        extreme += int(np.count_nonzero(np.abs(diff) >= observed - tol))
        done += m
    return (1 + extreme) / (1 + n_resamples)


def _pvalue(job) -> float:
    a, b, n_resamples, seed = job
    return bootstrap_pvalue(a, b, n_resamples, seed)


def bootstrap_similarity(
    samples: dict[str, np.ndarray], n_resamples: int = N_RESAMPLES, alpha: float = ALPHA, seed: int = 0,
    workers: int | None = None,
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(similar, pvalues): symmetric matrices over ``samples``' keys, in their order.

    ``similar`` holds 1 where the null hypothesis (same distribution) is kept at level
    ``alpha`` and 0 where it is rejected, as the paper's Tables D.2/D.3; the diagonal is 1.
    Each pair gets its own seed derived from ``seed`` and the pair's position, so a matrix
    is reproducible and a pair's value does not depend on which other pairs are tested, nor on
    where it runs: pairs large enough to be worth a process (:data:`PARALLEL_DRAWS` draws) run
    in ``workers`` processes (default one per core), with the same p-values as one process.
    """
    names = list(samples)
    p = pd.DataFrame(1.0, index=names, columns=names)
    pairs = [(i, j) for i in range(len(names)) for j in range(i + 1, len(names))]
    jobs = [(samples[names[i]], samples[names[j]], n_resamples,
             int(np.random.SeedSequence([seed, i, j]).generate_state(1)[0])) for i, j in pairs]
    draws = sum((len(a) + len(b)) * n_resamples for a, b, _, _ in jobs)
    workers = min(len(jobs), os.cpu_count() or 1) if workers is None else min(workers, len(jobs))
    if workers > 1 and draws >= PARALLEL_DRAWS:
        values = list(_workers(workers).map(_pvalue, jobs))
    else:
        values = [_pvalue(job) for job in jobs]
    for (i, j), value in zip(pairs, values):
        p.iloc[i, j] = p.iloc[j, i] = value
    similar = (p >= alpha).astype(int)
    similar[p.isna()] = -1
    return similar, p


def _workers(n: int) -> ProcessPoolExecutor:
    """The report's bootstrap processes: ``n`` of them, started at the first large table and kept
    (shut down at exit) so that the next tables reuse them."""
    if n not in _POOL:
        for old in _POOL.values():
            old.shutdown()
        _POOL.clear()
        ctx = multiprocessing.get_context("spawn")  # never fork a process that runs JAX threads
        _POOL[n] = ProcessPoolExecutor(n, mp_context=ctx)
        atexit.register(_POOL[n].shutdown)
    return _POOL[n]


@dataclass(frozen=True)
class Regression:
    """One fitted regression of a metric on a noise level.

    ``slope``/``intercept`` are the model's own coefficients (logit scale for logistic fits);
    ``r2`` is R2 (linear) or McFadden's pseudo-R2 (logistic); ``p_value`` is the slope's
    two-sided p-value; ``ci_low``/``ci_high`` its 95 % confidence interval. For logistic fits
    ``p0`` is the fitted success probability at zero noise and ``ame`` the average marginal
    effect dP/dx; both NaN for linear fits. ``note`` explains a fit that could not be made.
    """

    kind: str
    n: int
    slope: float
    intercept: float
    r2: float
    p_value: float
    ci_low: float
    ci_high: float
    p0: float = float("nan")
    ame: float = float("nan")
    note: str = ""

    @classmethod
    def failed(cls, kind: str, n: int, note: str) -> "Regression":
        nan = float("nan")
        return cls(kind, n, nan, nan, nan, nan, nan, nan, note=note)


def _xy(x, y):
    x = np.asarray(x, dtype=np.float64).ravel()
    y = np.asarray(y, dtype=np.float64).ravel()
    keep = np.isfinite(x) & np.isfinite(y)
    return x[keep], y[keep]


def linear_regression(x, y) -> Regression:
    """OLS fit ``y = intercept + slope * x`` (non-finite pairs dropped)."""

    x, y = _xy(x, y)
    if len(x) < 3 or np.ptp(x) == 0:
        return Regression.failed("linear", len(x), "needs at least two noise levels")
    if np.ptp(y) == 0:  # an exact flat fit; R2 and the slope's p-value are 0/0
        nan = float("nan")
        return Regression("linear", len(x), 0.0, float(y[0]), nan, nan, 0.0, 0.0, note="every episode has the same value")
    res = sm.OLS(y, sm.add_constant(x, has_constant="add")).fit()
    lo, hi = res.conf_int()[1]
    return Regression(
        "linear", len(x), float(res.params[1]), float(res.params[0]), float(res.rsquared),
        float(res.pvalues[1]), float(lo), float(hi),
    )


def logistic_regression(x, success) -> Regression:
    """Logit fit ``P(success) = expit(intercept + slope * x)`` with McFadden's pseudo-R2.

    Constant outcomes (an algorithm that always or never succeeds) and perfectly separated
    data have no finite maximum-likelihood fit; those return NaNs with a note.
    """

    x, y = _xy(x, success)
    if len(x) < 3 or np.ptp(x) == 0:
        return Regression.failed("logistic", len(x), "needs at least two noise levels")
    if y.min() == y.max():
        return Regression.failed("logistic", len(x), f"every episode {'succeeded' if y[0] else 'failed'}")
    with warnings.catch_warnings():
        warnings.simplefilter("error", PerfectSeparationWarning)
        warnings.simplefilter("ignore", RuntimeWarning)
        try:
            res = sm.Logit(y, sm.add_constant(x, has_constant="add")).fit(disp=0, maxiter=200)
        except (PerfectSeparationError, PerfectSeparationWarning, np.linalg.LinAlgError) as exc:
            return Regression.failed("logistic", len(x), f"no finite fit ({type(exc).__name__})")
    lo, hi = res.conf_int()[1]
    ame = float(np.asarray(res.get_margeff(at="overall").margeff).ravel()[0])
    return Regression(
        "logistic", len(x), float(res.params[1]), float(res.params[0]), float(res.prsquared),
        float(res.pvalues[1]), float(lo), float(hi), p0=float(expit(res.params[0])), ame=ame,
    )
