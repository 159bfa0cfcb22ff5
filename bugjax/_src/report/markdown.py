"""``report.md``: our tables beside the paper's values, figures and the findings' verdicts."""

from __future__ import annotations

import numpy as np

from bugjax._src.report import paper, stats
from bugjax._src.report.analysis import StudyResult
from bugjax._src.report.findings import (
    NOT_REPRODUCED,
    SEED_DEPENDENT,
    STATUSES,
    Verdict,
)


def table(header: list[str], rows: list[list]) -> str:
    """A GitHub-flavoured Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _f(x: float, digits: int = 3) -> str:
    return "n/a" if x is None or not np.isfinite(x) else f"{x:.{digits}g}"


def _pct(x: float) -> str:
    return "n/a" if not np.isfinite(x) else f"{100 * x:.1f}"


def _name(a: str) -> str:
    return paper.NAMES.get(a, a)


def success_table(r: StudyResult) -> str:
    rows = []
    for a in r.algorithms:
        cells = [_name(a)]
        for lv in r.levels:
            cell = f"{_pct(r.rate(a, lv))} (n={r.counts.loc[a, lv]})"
            stated = paper.STATED_SUCCESS.get((r.study.key, lv, a))
            if stated:
                cell += f" · paper ~{100 * stated[0]:.0f}"
            cells.append(cell)
        rows.append(cells)
    return table(["success %"] + [f"{lv:g}" for lv in r.levels], rows)


def length_table(r: StudyResult) -> str:
    rows = []
    for a in r.algorithms:
        cells = [_name(a)]
        for lv in r.levels:
            try:
                s = r.length.loc[(a, lv)]
                cells.append(f"{s['median']:.2f} [{s['q1']:.2f}, {s['q3']:.2f}] · mean {s['mean']:.2f}")
            except KeyError:
                cells.append("n/a")
        rows.append(cells)
    return table(["normalised length: median [q1, q3]"] + [f"{lv:g}" for lv in r.levels], rows)


# How the report names each length metric (bugjax._src.metrics.LENGTH_METRICS).
LENGTH_NOTES = {
    "bugjax": "bugjax's: the path until the tick inside 1 m over the padded optimal start-target path",
    "study": "the study's (its analysis scripts): the path until the last tick outside 1 m plus the "
             "closest approach, over its unpadded A* between the map pixels (110, 110) and (20, 20)",
    "study_path": "the study's recognition and distance-noise form: the path until the last tick "
                  "outside 1 m, over its unpadded A* between the map pixels (110, 110) and (20, 20)",
}


def other_lengths_table(r: StudyResult) -> str:
    """Median normalised length of every other recorded metric, algorithm x level."""
    rows = [[f"{_name(a)} ({name})"] + [f"{frame.loc[a, lv]:.2f}" for lv in r.levels]
            for name, frame in r.other_lengths.items() for a in r.algorithms]
    return table(["other metrics: median"] + [f"{lv:g}" for lv in r.levels], rows)


def _fit_table(r: StudyResult, fits: dict, ref: dict, columns) -> str:
    """One row per algorithm: ``columns`` are ``(header, cell(fit, paper's fit or None))``."""
    rows = [[_name(a)] + [cell(fits[a], ref.get(a)) for _, cell in columns] for a in r.algorithms]
    return table([""] + [h for h, _ in columns], rows)


def _ours(attr: str, digits: int):
    return lambda fit, p: _f(getattr(fit, attr), digits)


def _paper(attr: str, digits: int):
    return lambda fit, p: _f(getattr(p, attr), digits) if p else ""


def _raw(attr: str):
    return lambda fit, p: getattr(fit, attr)


def linear_table(r: StudyResult) -> str:
    return _fit_table(r, r.linear, paper.REGRESSIONS[r.study.length_table], [
        ("slope", _ours("slope", 4)), ("paper", _paper("slope", 4)), ("intercept", _ours("intercept", 4)),
        ("paper", _paper("intercept", 4)), ("R2", _ours("r2", 3)), ("paper", _paper("r2", 3)),
        ("p (slope)", _ours("p_value", 2)), ("95 % CI", lambda fit, p: f"[{_f(fit.ci_low)}, {_f(fit.ci_high)}]"),
        ("n", _raw("n")), ("note", _raw("note"))])


def logistic_table(r: StudyResult) -> str:
    return _fit_table(r, r.logistic, paper.REGRESSIONS[r.study.success_table], [
        ("logit slope", _ours("slope", 4)), ("logit intercept", _ours("intercept", 4)), ("dP/dx (AME)", _ours("ame", 4)),
        ("paper slope", _paper("slope", 4)), ("P(success) at 0", _ours("p0", 4)), ("paper intercept", _paper("intercept", 4)),
        ("pseudo-R2", _ours("r2", 3)), ("paper", _paper("r2", 3)), ("p (slope)", _ours("p_value", 2)), ("n", _raw("n")),
        ("note", _raw("note"))])


def bootstrap_table(r: StudyResult, name: str) -> str:
    similar, pvals = r.bootstrap[name]
    ref = dict(zip(paper.BOOTSTRAP_ORDER, paper.BOOTSTRAP[name]))
    names = list(similar.index)
    rows = []
    for a in names:
        cells = [_name(a)]
        for b in names:
            ours = int(similar.loc[a, b])
            theirs = ref[a][paper.BOOTSTRAP_ORDER.index(b)]
            cell = f"{ours} ({theirs}), p={pvals.loc[a, b]:.3f}" if a != b else f"{ours} ({theirs})"
            cells.append(cell if ours == theirs else f"**{cell}**")
        rows.append(cells)
    return table(["ours (paper)"] + [_name(b) for b in names], rows)


def study_section(r: StudyResult, figures: list[str]) -> str:
    if r.zoo:
        return zoo_section(r, figures)
    s = r.study
    parts = [
        f"## {s.figure}: {s.title}{f', {r.variant}' if r.variant else ''} (sweep `{r.sweep}`, {r.n_arenas} arenas, "
        f"{len(r.rows)} episodes)",
        "",
        *[f"![{s.figure}]({f})" for f in figures if f.endswith(".png")],
        "",
        f"Noise axis `{s.axis}`; every other noise source at zero. Success within 1 m of the target; "
        "lengths include failed runs, as the paper's.",
        "",
        f"### Success rate ({s.figure} (a))",
        "",
        success_table(r),
        "",
        f"### Normalised trajectory length ({s.figure} (b))",
        "",
        f"Metric: {LENGTH_NOTES[r.length_metric]}.",
        "",
        length_table(r),
        "",
        *([other_lengths_table(r), ""] if r.other_lengths else []),
        f"### Table {s.length_table}: linear regression of the normalised length on {r.label}",
        "",
        linear_table(r),
        "",
        f"### Table {s.success_table}: logistic regression of success on {r.label}",
        "",
        "The paper's intercepts match success probabilities at zero noise, so compare them with "
        "*P(success) at 0*, and its slopes with the average marginal effect *dP/dx*.",
        "",
        logistic_table(r),
        "",
    ]
    for name in r.bootstrap:
        what = "trajectory length" if paper.BOOTSTRAP_METRIC[name] == "normalised_length" else "success"
        parts += [
            f"### Table {name}: bootstrap similarity of the {what} at sigma 0",
            "",
            f"1 = same distribution kept at alpha {stats.ALPHA} ({stats.N_RESAMPLES} resamples of the pooled "
            "sample, difference of means); the paper's value in parentheses, disagreements in bold."
            + (f" On each arena's first episode seed (the study ran each arena once; these rows hold "
               f"{r.bootstrap_seeds} seeds per arena)." if r.bootstrap_seeds > 1 else ""),
            "",
            bootstrap_table(r, name),
            "",
        ]
    return "\n".join(parts)


def explained_section(verdicts: list[Verdict]) -> list[str]:
    """Each finding that is not reproduced (or only in some seeds), with its diagnosis or the note
    that none is recorded."""
    failing = [v for v in verdicts if v.status in (NOT_REPRODUCED, SEED_DEPENDENT)]
    if not failing:
        return []
    lines = ["### Why these findings are not reproduced", ""]
    for v in failing:
        why = v.explanation or "no diagnosis recorded (`bugjax._src.report.explanations`)"
        lines.append(f"- **{v.key}** ({v.status}): {why}")
    return lines + [""]


def findings_section(verdicts: list[Verdict]) -> str:
    counts = {s: sum(v.status == s for v in verdicts) for s in STATUSES}
    summary = ", ".join(f"{n} {s}" for s, n in counts.items())
    rows = [[v.section, v.claim, v.criterion, f"**{v.status}**", v.evidence] for v in verdicts]
    return "\n".join([
        "## The paper's findings", "", f"{summary}.", "",
        table(["section", "finding", "criterion", "verdict", "our numbers"], rows), "",
        *explained_section(verdicts),
    ])


def sweeps_section(sweeps: list[dict]) -> str:
    rows = [[s["name"], f"`{s['config_hash']}`", f"`{s.get('code_version', 'n/a')}`", s["backend"], s["episodes"],
             s["arenas"], ", ".join(_name(a) for a in s["algorithms"]), s.get("wall_time", "n/a"), s.get("device", "n/a")]
            for s in sweeps]
    return "\n".join(["## Sweeps", "", table(
        ["sweep", "config hash", "code version", "backend", "episodes", "arenas", "algorithms", "wall time",
         "device"], rows), ""])


def document(version: str, sweeps: list[dict], verdicts: list[Verdict], sections: list[str]) -> str:
    head = [
        "# bugjax: reproduction of McGuire et al. 2019, section 5 and Appendix D",
        "",
        f"Generated by `bugjax report` (bugjax {version}) from the episode tables of the sweeps below. "
        "Paper values come from the paper's text and Appendix D tables (its figures are images; only the "
        "success rates the text states are quoted).",
        "",
    ]
    notes = [
        "## Methods and reading notes",
        "",
        "- Bootstrap (Tables D.2/D.3): two-sided test of equal means, resampling both samples with "
        f"replacement from their pooled values, {stats.N_RESAMPLES} resamples, seeded; 1 where p >= {stats.ALPHA}.",
        "- Regressions: statsmodels OLS of the normalised length and Logit of per-episode success on the "
        "noise level, one fit per algorithm over all episodes of the study; pseudo-R2 is McFadden's.",
        "- The paper's tables are numbered by their captions (D.2 length, D.3 success; even D.4-D.10 linear, "
        "odd D.5-D.11 logistic); the Appendix D text swaps them.",
        "- p(FP) regressions use p(FP) in percent, the unit under which the paper's D.6/D.7 slopes are "
        "plausible; all other axes use their own units.",
        "- \"About X %\" is read as within 10 points; \"similar\" as within 5 points.",
        "",
    ]
    return "\n".join(head + [sweeps_section(sweeps), findings_section(verdicts)] + sections + notes)


def zoo_section(r: StudyResult, figures: list[str]) -> str:
    """Every algorithm of an odometry sweep beyond the study's six: success, length, regressions."""
    names = ", ".join(paper.NAMES.get(a, a) for a in r.algorithms)
    return "\n".join([
        f"## Zoo: every algorithm under odometry drift (sweep `{r.sweep}`, {r.n_arenas} arenas, {len(r.rows)} episodes)",
        "",
        *[f"![zoo]({f})" for f in figures if f.endswith(".png")],
        "",
        f"Algorithms: {names}. Noise axis `{r.study.axis}` ({r.label}); every other noise source at zero. "
        "The study's six are the paper's; the others are ours (`bugjax/_src/control/algorithms/`), so the paper "
        "columns stay empty for them. Success within 1 m of the target; lengths include failed runs.",
        "",
        "### Success rate",
        "",
        success_table(r),
        "",
        "### Normalised trajectory length",
        "",
        length_table(r),
        "",
        f"### Linear regression of the normalised length on {r.label}",
        "",
        linear_table(r),
        "",
        f"### Logistic regression of success on {r.label}",
        "",
        logistic_table(r),
        "",
    ])
