"""The paper's qualitative findings (sections 5 and 6.2), each checked against our numbers.

Every finding is a claim from the text turned into a test on the study results, with the
criterion written next to it: "about X %" is within ``paper.ABOUT`` (10 points), "similar"
is within ``paper.SIMILAR`` (5 points), "significant" is a slope p-value below 0.05. A
finding whose data are missing (its study was not run) is "not tested", never passed. A finding
that fails here where the study's own code does what the claim says it never does (shown on a
hand-made arena by the test ``CONTRADICTED_BY_CODE`` names) is "contradicted by the study's code",
which is not "reproduced" either.

With several episode seeds per arena (the chaos of float32 physics over 3,000 ticks moves success
by a few points from seed to seed), every finding is judged on each seed's draw alone, at the
study's design: "reproduced" only where it holds in every seed, "seed-dependent" where it holds in
some, else as with one seed; the evidence lists each seed's numbers.
Findings read the default models' studies (``analysis.best_by_study``); the one about the
``paper`` false-positive model reads ``"false_positive/paper"``. A finding that is not reproduced
(or only in some seeds) carries its diagnosis, where one was made, from ``explanations.EXPLANATIONS``:
the episodes, the study's rule and the reason the difference is kept.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from bugjax._src.report import paper, stats
from bugjax._src.report.analysis import StudyResult
from bugjax._src.report.explanations import EXPLANATIONS

REPRODUCED, NOT_REPRODUCED, NOT_TESTED = "reproduced", "not reproduced", "not tested"
CONTRADICTED = "contradicted by the study's code"
SEED_DEPENDENT = "seed-dependent"
STATUSES = (REPRODUCED, SEED_DEPENDENT, NOT_REPRODUCED, CONTRADICTED, NOT_TESTED)

# Findings whose claim the study's own rules break, with the evidence (rules in
# experiments/results/study_code_diff.md; each shown by the hand-made-arena test named).
CONTRADICTED_BY_CODE = {
    "wf-never": "the study's WF rule (wall_following_controller.py: ROTATE_TO_GOAL, then FORWARD until its "
                "first wall, study_code_diff rows 21, 10-11) reaches the target where the straight line to it "
                "is free, as the study's maps allow (their shortest paths start at the straight 13.44 m): "
                "tests/test_study_fidelity.py::test_study_wf_reaches_the_target_on_a_free_line",
}


@dataclass(frozen=True)
class Verdict:
    key: str
    section: str
    claim: str
    criterion: str
    status: str
    evidence: str
    explanation: str = ""  # why it is not reproduced (``EXPLANATIONS``), for those that are not


class _Missing(Exception):
    """The data a finding needs are not in the results."""


def _pct(x: float) -> str:
    return "n/a" if not np.isfinite(x) else f"{100 * x:.0f} %"


def _study(best: dict[str, StudyResult], key: str, algorithms=(), levels=()) -> StudyResult:
    r = best.get(key)
    if r is None:
        study, _, model = key.partition("/")
        which = f" (FP model {model})" if model else ""
        raise _Missing(f"no {paper.STUDIES[study].title.lower()} study{which} in the results")
    for a in algorithms:
        if a not in r.algorithms:
            raise _Missing(f"{paper.NAMES.get(a, a)} not in the {key} study")
    for lv in levels:
        if lv not in r.levels:
            raise _Missing(f"level {lv:g} not in the {key} study")
    return r


def _rates(r: StudyResult, algorithms, level) -> str:
    return ", ".join(f"{paper.NAMES[a]} {_pct(r.rate(a, level))}" for a in algorithms)


def _drop(r: StudyResult, a: str, level=None) -> float:
    hi = r.levels[-1] if level is None else level
    return r.rate(a, r.levels[0]) - r.rate(a, hi)


# Each check returns (holds, evidence) or raises _Missing.
def _wf_never(best):
    r = _study(best, "odometry", ["wf"], [0.0])
    x = r.rate("wf", 0.0)
    return x == 0.0, f"WF success at sigma 0: {_pct(x)}"


def _about(key, algorithms, level, target):
    def check(best):
        r = _study(best, key, algorithms, [level])
        ok = all(abs(r.rate(a, level) - target) <= paper.ABOUT for a in algorithms)
        return ok, f"at {level:g}: {_rates(r, algorithms, level)}"

    return check


def _angle_shorter(best):
    r = _study(best, "odometry", ["com1", "alg2", "bug2", "alg1"], [0.0])
    mean = {a: float(r.length.loc[(a, 0.0), "mean"]) for a in ("com1", "alg2", "bug2", "alg1")}
    ok = max(mean["com1"], mean["alg2"]) < min(mean["bug2"], mean["alg1"])
    return ok, "mean normalised length at sigma 0: " + ", ".join(f"{paper.NAMES[a]} {v:.2f}" for a, v in mean.items())


def _all_significant(key, kind, sign):
    def check(best):
        r = _study(best, key, paper.STUDIES[key].algorithms)
        fits = r.logistic if kind == "logistic" else r.linear
        algos = paper.STUDIES[key].algorithms
        ok = all(np.sign(fits[a].slope) == sign and fits[a].p_value < 0.05 for a in algos)
        return ok, "slopes (p): " + ", ".join(f"{paper.NAMES[a]} {fits[a].slope:+.3g} ({fits[a].p_value:.2g})" for a in algos)

    return check


def _angle_degrade_less(best):
    r = _study(best, "odometry", paper.BUG_ALGORITHMS)
    angle = np.mean([r.linear[a].slope for a in paper.ANGLE_BUGS])
    mline = np.mean([r.linear[a].slope for a in paper.MLINE_BUGS])
    return angle < mline, f"mean length slope: Angle-Bugs (Com, Com1, Alg2) {angle:.2f}, M-line Bugs (Bug2, Alg1) {mline:.2f}"


def _first_drop(r: StudyResult) -> dict[str, float]:
    return {a: _drop(r, a, r.levels[1]) for a in paper.BUG_ALGORITHMS}


def _deepest_dive(best):
    r = _study(best, "odometry", paper.BUG_ALGORITHMS)
    drops = _first_drop(r)
    top2 = sorted(drops, key=drops.get, reverse=True)[:2]
    return set(top2) == {"bug2", "alg2"}, f"success drop 0 -> {r.levels[1]:g}: " + ", ".join(
        f"{paper.NAMES[a]} {100 * d:.0f} pts" for a, d in drops.items())


def _com_gradual(best):
    r = _study(best, "odometry", paper.BUG_ALGORITHMS)
    drops = _first_drop(r)
    return min(drops, key=drops.get) == "com", f"smallest drop 0 -> {r.levels[1]:g}: {paper.NAMES[min(drops, key=drops.get)]}"


def _com_best_above(best):
    r = _study(best, "odometry", paper.BUG_ALGORITHMS)
    high = [lv for lv in r.levels if lv > 0.05 + 1e-9]
    if not high:
        raise _Missing("no odometry level above 0.05")
    ok = all(r.rate("com", lv) >= max(r.rate(a, lv) for a in paper.BUG_ALGORITHMS) for lv in high)
    return ok, "; ".join(f"sigma {lv:g}: {_rates(r, paper.BUG_ALGORITHMS, lv)}" for lv in high)


def _worst_to_best(best):
    r = _study(best, "odometry", paper.BUG_ALGORITHMS, [0.0, 0.1])
    at0 = {a: r.rate(a, 0.0) for a in paper.BUG_ALGORITHMS}
    at1 = {a: r.rate(a, 0.1) for a in paper.BUG_ALGORITHMS}
    ok = min(at0, key=at0.get) == "com" and max(at1, key=at1.get) == "com"
    return ok, f"sigma 0: {_rates(r, paper.BUG_ALGORITHMS, 0.0)}; sigma 0.1: {_rates(r, paper.BUG_ALGORITHMS, 0.1)}"


def _alg2_vs_com1(best):
    r = _study(best, "odometry", ["alg2", "com1"], [0.2])
    return r.rate("alg2", 0.2) <= r.rate("com1", 0.2) + paper.SIMILAR, f"sigma 0.2: {_rates(r, ['alg2', 'com1'], 0.2)}"


def _stagnate(best):
    r = _study(best, "odometry", ["alg1", "alg2"], [0.15, 0.2])
    ok = all(r.rate(a, 0.2) >= r.rate(a, 0.15) - paper.SIMILAR for a in ("alg1", "alg2"))
    return ok, f"sigma 0.15: {_rates(r, ['alg1', 'alg2'], 0.15)}; sigma 0.2: {_rates(r, ['alg1', 'alg2'], 0.2)}"


def _alg1_more(key):
    def check(best):
        r = _study(best, key, ["alg1", "alg2"])
        d1, d2 = _drop(r, "alg1"), _drop(r, "alg2")
        which = f" ({r.variant})" if r.variant else ""  # a non-default model's study standing in
        return d1 > max(d2, 0.0), (f"success drop {r.levels[0]:g} -> {r.levels[-1]:g}: Alg1 {100 * d1:.0f} pts, "
                                   f"Alg2 {100 * d2:.0f} pts{which}")

    return check


def _fn_hardly(best):
    r = _study(best, "false_negative", ["alg1", "alg2"], [0.0, 1.0])
    rows = r.rows
    parts, ok = [], True
    for a in ("alg1", "alg2"):
        s = rows[rows["algorithm"] == a]
        p = stats.bootstrap_pvalue(s.loc[s["p_fn"] == 0.0, "success"], s.loc[s["p_fn"] == 1.0, "success"], seed=1)
        ok &= p >= stats.ALPHA
        parts.append(f"{paper.NAMES[a]} {_pct(r.rate(a, 0.0))} -> {_pct(r.rate(a, 1.0))} (bootstrap p {p:.2g})")
    return ok, "p_FN 0 -> 1: " + "; ".join(parts)


def _alg2_variance(best):
    r = _study(best, "false_negative", ["alg2"])
    lo, hi = (float(r.length.loc[("alg2", lv), "std"]) for lv in (r.levels[0], r.levels[-1]))
    return hi > lo, f"Alg2 length std: p_FN {r.levels[0]:g} {lo:.2f}, p_FN {r.levels[-1]:g} {hi:.2f}"


def _com1_more_distance(best):
    r = _study(best, "distance", ["com1", "alg2"])
    d1, d2 = _drop(r, "com1"), _drop(r, "alg2")
    return d1 > max(d2, 0.0), f"success drop {r.levels[0]:g} -> {r.levels[-1]:g} m: Com1 {100 * d1:.0f} pts, Alg2 {100 * d2:.0f} pts"


def _alg2_resilient(best):
    parts, ok, alg1_drops = [], True, False
    for key in ("false_positive", "false_negative"):
        r = _study(best, key, ["alg1", "alg2"])
        d1, d2 = _drop(r, "alg1"), _drop(r, "alg2")
        ok &= d2 <= d1
        alg1_drops |= d1 > 0
        parts.append(f"{key.replace('_', ' ')}: Alg1 {100 * d1:.0f} pts, Alg2 {100 * d2:.0f} pts")
    return ok and alg1_drops, "success drop: " + "; ".join(parts)


def _all_worse(best):
    parts, ok, seen = [], True, 0
    for key, r in best.items():
        if key not in paper.STUDIES:  # the other models' studies are not the paper's
            continue
        for a in r.algorithms:
            if a == "wf":
                continue
            seen += 1
            if not _drop(r, a) > 0:
                ok = False
                parts.append(f"{key} {paper.NAMES.get(a, a)} {_pct(r.rate(a, r.levels[0]))} -> {_pct(r.rate(a, r.levels[-1]))}")
    if not seen:
        raise _Missing("no study in the results")
    return ok, ("every algorithm in every study loses success" if ok else "not worse: " + "; ".join(parts))


def _bootstrap(table):
    def check(best):
        r = _study(best, "odometry", paper.BOOTSTRAP_ORDER, [0.0])
        ours = r.bootstrap[table][0]
        ref = dict(zip(paper.BOOTSTRAP_ORDER, paper.BOOTSTRAP[table]))
        pairs = [(a, b) for i, a in enumerate(paper.BOOTSTRAP_ORDER) for b in paper.BOOTSTRAP_ORDER[i + 1:]]
        agree = [ours.loc[a, b] == ref[a][paper.BOOTSTRAP_ORDER.index(b)] for a, b in pairs]
        differ = [f"{paper.NAMES[a]}-{paper.NAMES[b]}" for (a, b), same in zip(pairs, agree) if not same]
        return all(agree), f"{sum(agree)} of {len(pairs)} pairs agree" + (f"; differ: {', '.join(differ)}" if differ else "")

    return check


FINDINGS: list[tuple[str, str, str, str, Callable]] = [
    ("wf-never", "5.1", "WF never reaches the goal (it cannot leave the wall).", "success = 0 at sigma 0", _wf_never),
    ("com-60", "5.1", "Com reaches the goal about 60 % of the time with perfect localisation.",
     "within 10 points of 60 %", _about("odometry", ["com"], 0.0, 0.60)),
    ("others-90", "5.1", "Com1, Bug2, Alg1 and Alg2 succeed around 90 % with perfect localisation.",
     "each within 10 points of 90 %", _about("odometry", ["com1", "bug2", "alg1", "alg2"], 0.0, 0.90)),
    ("angle-shorter", "5.1", "Com1 and Alg2 have shorter paths than Bug2 and Alg1 on average.",
     "max mean normalised length of Com1, Alg2 < min of Bug2, Alg1 at sigma 0", _angle_shorter),
    ("odo-success-drop", "5.2", "All BAs' success drops significantly with increasing odometry drift.",
     "logistic slope < 0 with p < 0.05 for all five", _all_significant("odometry", "logistic", -1)),
    ("odo-length-grows", "5.2", "Odometry drift has a large effect on the trajectory length overall.",
     "length slope > 0 with p < 0.05 for all five", _all_significant("odometry", "linear", 1)),
    ("angle-degrade-less", "5.2", "Angle-Bugs (Com, Com1, Alg2) degrade less in trajectory length than the M-line Bugs.",
     "mean length slope of Com, Com1, Alg2 < that of Bug2, Alg1", _angle_degrade_less),
    ("deepest-dive", "5.2", "Bug2 and Alg2 take the deepest dive with a small increment of odometry drift.",
     "the two largest success drops from sigma 0 to the first level are Bug2's and Alg2's", _deepest_dive),
    ("com-gradual", "5.2", "Com's performance only gradually decreases.",
     "Com has the smallest success drop from sigma 0 to the first level", _com_gradual),
    ("com-best", "5.2", "Com outperforms the rest for sigma > 0.05.",
     "Com's success is the highest of the five at every level above 0.05", _com_best_above),
    ("worst-to-best", "6.2", "Com starts as the worst BA and is the best at sigma = 0.1.",
     "Com lowest of the five at sigma 0 and highest at 0.1", _worst_to_best),
    ("alg2-vs-com1", "5.2", "Alg2's success is similar to, if not lower than, Com1's at sigma = 0.2.",
     "Alg2 <= Com1 + 5 points at 0.2", _alg2_vs_com1),
    ("stagnate", "5.2", "Alg1 and Alg2 stagnate from sigma = 0.15 on (no further decrease).",
     "success at 0.2 >= success at 0.15 - 5 points, both", _stagnate),
    ("com-40", "6.2", "Com's success rate still drops to 40 % (at sigma = 0.2).",
     "within 10 points of 40 %", _about("odometry", ["com"], 0.2, 0.40)),
    ("fp-alg1-more", "5.3", "Increasing p(FP) affects Alg1 more than Alg2.",
     "Alg1 loses success over the p(FP) range, and more than Alg2", _alg1_more("false_positive")),
    ("fp-paper-alg1-more", "5.3", "Increasing p(FP) affects Alg1 more than Alg2, with FPs as the text counts them "
     "(one draw per second, every FP reverses: FP model `paper`).",
     "as fp-alg1-more, on the FP model `paper` study", _alg1_more("false_positive/paper")),
    ("fn-hardly", "5.3", "Alg1 and Alg2 are hardly affected by p(FN): no significant success difference at 0 and 1.",
     "bootstrap p >= 0.05 between p_FN 0 and 1, both", _fn_hardly),
    ("fn-alg2-variance", "5.3", "Alg2's trajectory-length variance creeps up with p(FN).",
     "Alg2's length std at the top p_FN > at p_FN 0", _alg2_variance),
    ("dist-com1-more", "5.4", "Distance-to-target noise degrades Com1 more than Alg2.",
     "Com1 loses success over the sigma range, and more than Alg2", _com1_more_distance),
    ("com1-60-at-6", "5.4", "Com1's success drops to around 60 % at sigma = 6 m.",
     "within 10 points of 60 %", _about("distance", ["com1"], 6.0, 0.60)),
    ("alg2-resilient", "6.2", "Alg2 is the most resilient to FP and FN recognition failures; Alg1 noticeably decreases.",
     "Alg2's success drop <= Alg1's in both recognition studies, and Alg1 loses success in one", _alg2_resilient),
    ("all-worse", "6.2", "All BAs perform worse with more odometry drift, distance noise and recognition failures.",
     "success at the top level < at zero, every algorithm and study", _all_worse),
    ("table-d2", "D.1", "Table D.2: bootstrap similarity of trajectory lengths at sigma 0.",
     "every pair's 1/0 equals the paper's", _bootstrap("D.2")),
    ("table-d3", "D.1", "Table D.3: bootstrap similarity of success at sigma 0.",
     "every pair's 1/0 equals the paper's", _bootstrap("D.3")),
]


def status_of(key: str, holds: bool) -> str:
    """A checked finding's status: reproduced, else contradicted by the study's code where that is
    shown (``CONTRADICTED_BY_CODE``), else not reproduced."""
    if holds:
        return REPRODUCED
    return CONTRADICTED if key in CONTRADICTED_BY_CODE else NOT_REPRODUCED


def _judge(check, best) -> tuple[bool | None, str]:
    """(holds, evidence) of one check, holds None where its data are missing."""
    try:
        return check(best)
    except _Missing as exc:
        return None, str(exc)


def evaluate(best: dict[str, StudyResult], seeds: dict[int, dict[str, StudyResult]] | None = None) -> list[Verdict]:
    """Every finding's verdict, in the order of the paper: on ``best``, or, given the per-seed
    results (``analysis.split_seeds``; empty or None: one seed), on each seed's draw."""
    out = []
    for key, section, claim, criterion, check in FINDINGS:
        if seeds:
            judged = {s: _judge(check, by_key) for s, by_key in seeds.items()}
            tested = {s: (h, ev) for s, (h, ev) in judged.items() if h is not None}
            held = sum(bool(h) for h, _ in tested.values())
            parts = " · ".join(f"seed {s}: {ev}" for s, (_, ev) in judged.items())
            if not tested:  # the same reason in every seed is given once
                reasons = {ev for _, ev in judged.values()}
                status, evidence = NOT_TESTED, reasons.pop() if len(reasons) == 1 else parts
            else:
                status = (SEED_DEPENDENT if 0 < held < len(tested) else status_of(key, held == len(tested)))
                evidence = f"holds in {held} of {len(tested)} episode seeds: {parts}"
        else:
            holds, evidence = _judge(check, best)
            status = NOT_TESTED if holds is None else status_of(key, holds)
        if status == CONTRADICTED:
            evidence = f"{evidence}; {CONTRADICTED_BY_CODE[key]}"
        explanation = EXPLANATIONS.get(key, "") if status in (NOT_REPRODUCED, SEED_DEPENDENT) else ""
        out.append(Verdict(key, section, claim, criterion, status, evidence, explanation))
    return out
