"""The report on synthetic sweeps whose answers are known: studies, regressions, verdicts, files."""

import json

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from conftest import lab
from scipy.stats import norm

from bugjax._src.cli import main
from bugjax._src.errors import BugjaxError
from bugjax._src.report import analysis, build
from bugjax._src.sweep import storage

LEVELS = [0.0, 0.05, 0.10, 0.15, 0.20]
# Success fractions per algorithm and odometry level, chosen so that some findings hold and
# some do not (Alg2 beats Com1 at 0.2; Alg2 and Com1 differ by only 2 points at 0).
ODO_SUCCESS = {
    "wf": [0.0, 0.0, 0.0, 0.0, 0.0],
    "com": [0.60, 0.55, 0.50, 0.45, 0.40],
    "com1": [0.90, 0.60, 0.40, 0.30, 0.20],
    "bug2": [0.90, 0.50, 0.30, 0.20, 0.15],
    "alg1": [0.88, 0.65, 0.40, 0.25, 0.27],
    "alg2": [0.92, 0.55, 0.35, 0.28, 0.30],
}
LENGTH_SLOPE = {"wf": 0.0, "com": 8.0, "com1": 12.0, "bug2": 14.0, "alg1": 13.0, "alg2": 10.0}
LENGTH_BASE = {"wf": 9.0, "com": 2.0, "com1": 2.0, "bug2": 3.2, "alg1": 3.2, "alg2": 2.0}
N_ARENAS = 200


def _outcomes(rng, p, n):
    """Exactly round(p n) successes out of n, in a seeded random order."""
    k = int(round(p * n))
    return rng.permutation(np.r_[np.ones(k, bool), np.zeros(n - k, bool)])


def _spread(rng, sd, n):
    """n normal quantiles of spread ``sd``, in a seeded random order: exact mean 0 and spread sd."""
    return rng.permutation(norm.ppf((np.arange(n) + 0.5) / n) * sd)


def _rows(name, chash, algorithm, noise, success, length, arenas, fp_model="tick", version="v1"):
    n = len(success)
    zeros = np.zeros(n)
    cols = {
        "config_hash": [chash] * n, "code_version": [version] * n, "control": ["{}"] * n, "package_version": ["test"] * n, "sweep": [name] * n, "backend": ["mjx"] * n,
        "arena_index": arenas, "arena_seed": arenas.astype(np.int64), "arena_file": [""] * n,
        "algorithm": [algorithm] * n, "odometry_model": ["heading"] * n, "fp_model": [fp_model] * n,
        "seed": np.zeros(n, np.int64),
        "success": success, "time_to_goal": np.where(success, 100.0, np.nan), "path_length": length * 12.0,
        "optimal_length": np.full(n, 12.0), "normalised_length": length, "hit_count": np.full(n, 3),
        "collision_count": np.zeros(n, int), "final_distance": np.where(success, 0.9, 5.0),
        "unstable": np.zeros(n, bool), "ticks": np.where(success, 1000, 3000), "overflow": np.zeros(n, bool),
        "stopped": np.zeros(n, bool),
    }
    for axis in storage.NOISE_COLUMNS:
        cols[axis] = zeros + noise.get(axis, 0.0)
    return pd.DataFrame(cols)


def _write_old_chunk(root, index, columns, info, without=("fp_model",)):
    """A chunk as written before the columns ``without`` existed (the schema without them, nor the
    wheel columns)."""
    schema = pa.schema([f for f in storage.SCHEMA if f.name not in without and f.name not in storage.DEFAULTED])
    schema = schema.with_metadata(info)
    table = pa.Table.from_arrays([pa.array(columns[f.name], type=f.type) for f in schema], schema=schema)
    pq.write_table(table, storage.chunk_path(root, index))


def _write_sweep(root, name, frames, old_schema=()):
    """A sweep folder of ``frames``; ``old_schema`` names columns its tables predate."""
    df = pd.concat(frames, ignore_index=True)
    df["episode"] = np.arange(len(df))
    chash = df["config_hash"].iloc[0]
    manifest = {"format": storage.FORMAT, "config_hash": chash, "name": name, "n_episodes": len(df), "config": {}}
    storage.prepare(root, manifest)
    for c, start in enumerate(range(0, len(df), 1000)):
        part = df.iloc[start : start + 1000].copy()
        part["chunk"] = c
        info = {"config_hash": chash, "wall_s": "1.5", "device": "cpu test"}
        columns = {k: part[k].to_numpy() for k in part}
        if old_schema:
            _write_old_chunk(root, c, columns, info, without=old_schema)
        else:
            storage.write_chunk(root, c, columns, info)


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    rng = np.random.default_rng(0)
    root = tmp_path_factory.mktemp("sweeps")
    arenas = np.arange(N_ARENAS, dtype=np.int32)
    frames = []
    for a, rates in ODO_SUCCESS.items():
        for lv, p in zip(LEVELS, rates):
            length = LENGTH_BASE[a] + LENGTH_SLOPE[a] * lv + _spread(rng, 0.6, N_ARENAS)
            frames.append(_rows("fig11", "hash11", a, {"odometry_sigma": lv}, _outcomes(rng, p, N_ARENAS), length, arenas))
    _write_sweep(root / "fig11", "fig11", frames)

    frames, arenas = [], np.arange(100, dtype=np.int32)
    fp = {"alg1": [0.9, 0.85, 0.8, 0.75, 0.7, 0.6], "alg2": [0.93, 0.93, 0.92, 0.93, 0.92, 0.91]}
    for a in ("alg1", "alg2"):
        for lv, p in zip([0.0, 0.005, 0.01, 0.015, 0.02, 0.025], fp[a]):
            frames.append(_rows("fig13", "hash13", a, {"p_fp": lv}, _outcomes(rng, p, 100), rng.lognormal(1, .3, 100), arenas))
        for lv in [0.2, 0.4, 0.6, 0.8, 1.0]:  # p_FN = 0 is the p_FP = 0 point above
            spread = 0.3 + 0.4 * lv * (a == "alg2")
            frames.append(_rows("fig13", "hash13", a, {"p_fn": lv}, _outcomes(rng, fp[a][0], 100),
                                rng.lognormal(1, spread, 100), arenas))
    _write_sweep(root / "fig13", "fig13", frames, old_schema=("fp_model",))  # a table from before fp_model

    frames, arenas = [], np.arange(150, dtype=np.int32)  # more episodes than fig13's FP study
    for a in ("alg1", "alg2"):
        for lv, p in zip([0.0, 0.005, 0.01, 0.015, 0.02, 0.025], FP_PAPER[a]):
            frames.append(_rows("fig13p", "hash13p", a, {"p_fp": lv}, _outcomes(rng, p, 150), rng.lognormal(1, .3, 150),
                                arenas, fp_model="paper"))
    _write_sweep(root / "fig13p", "fig13p", frames)
    return root


FP_PAPER = {"alg1": [0.9, 0.8, 0.7, 0.6, 0.5, 0.4], "alg2": [0.93, 0.92, 0.9, 0.9, 0.88, 0.87]}


@pytest.fixture(scope="module")
def report(sweeps):
    out = build.build_report([sweeps], sweeps / "report", n_resamples=2000)
    return out, json.loads((out / "findings.json").read_text())


def test_studies_are_found_per_sweep(sweeps):
    df, _ = build.load([sweeps])
    results = analysis.analyse(df, n_resamples=200)
    found = sorted((r.sweep, r.study.key, len(r.rows), r.fp_model) for r in results)
    assert found == [("fig11", "odometry", 6 * 5 * 200, "tick"), ("fig13", "false_negative", 2 * 6 * 100, "tick"),
                     ("fig13", "false_positive", 2 * 6 * 100, "tick"),
                     ("fig13p", "false_positive", 2 * 6 * 150, "paper")]
    # the default FP model's study is the paper's, however large the other model's is
    best = analysis.best_by_study(results)
    assert best["false_positive"].sweep == "fig13" and best["false_positive/paper"].sweep == "fig13p"
    assert best["false_positive/paper"].rate("alg1", 0.025) == pytest.approx(0.4)
    alone = analysis.best_by_study([r for r in results if r.sweep != "fig13"])
    assert alone["false_positive"].sweep == "fig13p"  # stands in only where no default study exists
    # larger FP studies beyond the paper's (one of its algorithms; levels of their own) stand in only alone
    rng = np.random.default_rng(5)
    paper_levels = [0.0, 0.005, 0.01, 0.015, 0.02, 0.025]
    for name, algorithms, levels in [("pair", ("alg2", "com"), paper_levels),
                                     ("own", ("alg1", "alg2"), np.linspace(0, 0.1, 4))]:
        frames = [_rows(name, f"hash{name}", a, {"p_fp": lv}, _outcomes(rng, 0.9, 200), rng.lognormal(1, .3, 200),
                        np.arange(200, dtype=np.int32)) for a in algorithms for lv in levels]
        (other,) = analysis.analyse(pd.concat(frames, ignore_index=True), n_resamples=200)
        assert len(other.rows) > len(best["false_positive"].rows)
        assert analysis.best_by_study(results + [other])["false_positive"].sweep == "fig13"
        assert analysis.best_by_study([other])["false_positive"].sweep == name
    odo = next(r for r in results if r.study.key == "odometry")
    assert odo.rate("com", 0.2) == pytest.approx(0.40) and odo.rate("bug2", 0.05) == pytest.approx(0.50)
    se = 0.6 / (np.std(LEVELS) * np.sqrt(N_ARENAS * 5))
    for a in ("com", "com1", "bug2"):
        assert odo.linear[a].slope == pytest.approx(LENGTH_SLOPE[a], abs=4 * se)
    assert odo.logistic["com"].slope < 0 and odo.logistic["com"].p_value < 0.05
    assert odo.logistic["com"].p0 == pytest.approx(0.60, abs=0.03)
    assert np.isnan(odo.logistic["wf"].slope)  # never succeeds: reported, not fitted


def test_old_tables_without_fp_model_read_as_tick(sweeps):
    assert "fp_model" not in pq.read_schema(storage.chunk_path(sweeps / "fig13", 0)).names
    assert (storage.read_episodes(sweeps / "fig13")["fp_model"] == "tick").all()
    assert (storage.read_episodes(sweeps / "fig13p")["fp_model"] == "paper").all()


def test_a_sweep_of_both_fp_models_is_two_labelled_studies(sweeps):
    df, _ = build.load([sweeps / "fig13p"])
    tick = df.assign(fp_model="tick", success=~df["success"])  # the same sweep run under both models
    results = analysis.analyse(pd.concat([df, tick], ignore_index=True), n_resamples=200)
    assert sorted((r.sweep, r.fp_model, len(r.rows)) for r in results) == [
        ("fig13p-fp_paper", "paper", 1800), ("fig13p-fp_tick", "tick", 1800)]
    paper = next(r for r in results if r.fp_model == "paper")
    assert paper.variant.startswith("FP model `paper`") and "per second" in paper.label
    assert next(r for r in results if r.fp_model == "tick").variant == ""


def test_verdicts_follow_the_data(report):
    _, verdicts = report
    status = {k: v["status"] for k, v in verdicts.items()}
    for key in ("wf-never", "com-60", "others-90", "angle-shorter", "odo-success-drop", "odo-length-grows",
                "angle-degrade-less", "deepest-dive", "com-gradual", "com-best", "worst-to-best", "stagnate", "com-40",
                "fp-alg1-more", "fp-paper-alg1-more", "fn-hardly", "fn-alg2-variance", "alg2-resilient", "table-d2"):
        assert status[key] == "reproduced", (key, verdicts[key])
    # Alg2 30 % vs Com1 20 % at sigma 0.2; Alg2 92 % is "similar" to Com1 90 %, unlike Table D.3
    assert status["alg2-vs-com1"] == "not reproduced"
    assert status["table-d3"] == "not reproduced"
    assert verdicts["table-d3"]["evidence"] == "7 of 10 pairs agree; differ: Com1-Alg2, Bug2-Alg2, Alg1-Alg2"
    # the FP findings read their own model's study
    assert verdicts["fp-alg1-more"]["evidence"] == "success drop 0 -> 0.025: Alg1 30 pts, Alg2 2 pts"
    assert verdicts["fp-paper-alg1-more"]["evidence"] == (
        "success drop 0 -> 0.025: Alg1 50 pts, Alg2 7 pts (FP model `paper`: one draw per second, every FP reverses)")
    # No distance study was run: never passed by default
    assert status["dist-com1-more"] == status["com1-60-at-6"] == "not tested"
    # "all worse" fails: the synthetic FN study keeps the same success at every level
    assert status["all-worse"] == "not reproduced"


def test_report_files(report):
    out, _ = report
    text = (out / "report.md").read_text()
    for png in ("fig11_odometry.png", "fig13_false_positive.png", "fig13_false_negative.png",
                "fig13p_false_positive.png"):
        assert f"(figures/{png})" in text
        assert (out / "figures" / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert (out / "figures" / png.replace(".png", ".pdf")).read_bytes()[:5] == b"%PDF-"
    assert "| Com | 60.0 (n=200) · paper ~60 |" in text
    assert ("## Fig. 13(a,b): False-positive hit-point recognition, FP model `paper`: one draw per second, every FP "
            "reverses (sweep `fig13p`, 150 arenas, 1800 episodes)") in text
    assert "## Fig. 13(a,b): False-positive hit-point recognition (sweep `fig13`, 100 arenas" in text
    assert "### Table D.4: linear regression" in text and "| 8.081 |" in text
    assert "**0 (1), p=" not in text.split("Table D.2")[1].split("###")[0]  # D.2 agrees everywhere


def test_existing_report_is_kept_unless_forced(sweeps, report):
    out, _ = report
    before = (out / "report.md").read_text()
    with pytest.raises(BugjaxError, match="--force"):
        build.build_report([sweeps], out)
    assert (out / "report.md").read_text() == before
    build.build_report([sweeps], out, force=True, n_resamples=2000)
    assert (out / "report.md").read_text() == before  # seeded: the same report again
    # --force never replaces a folder that holds the sweeps themselves.
    manifests = sorted(p.read_bytes() for p in sweeps.rglob("manifest.json"))
    with pytest.raises(BugjaxError, match="holds sweep results"):
        build.build_report([sweeps], sweeps, force=True, n_resamples=2000)
    assert sorted(p.read_bytes() for p in sweeps.rglob("manifest.json")) == manifests


def _odometry_sweep(root, name, version="v1", old_schema=()):
    """A small fig11-like sweep (two algorithms, two levels) of code version ``version``."""
    rng = np.random.default_rng(1)
    arenas = np.arange(20, dtype=np.int32)
    frames = [_rows(name, f"hash-{name}", a, {"odometry_sigma": lv}, _outcomes(rng, p, 20),
                    2.0 + _spread(rng, 0.3, 20), arenas, version=version)
              for a in ("com", "alg2") for lv, p in ((0.0, 0.9), (0.1, 0.5))]
    _write_sweep(root / name, name, frames, old_schema=old_schema)
    return root / name


def test_sweeps_of_two_code_versions_are_refused_unless_allowed(tmp_path):
    a = _odometry_sweep(tmp_path, "a", version="1111aaaa")
    b = _odometry_sweep(tmp_path, "b", version="2222bbbb")
    with pytest.raises(BugjaxError, match=r"^the sweeps come from 2 code versions \(a 1111aaaa, b 2222bbbb\);.*"
                                          r"--allow-mixed-versions$"):
        build.build_report([a, b], tmp_path / "r", n_resamples=200)
    assert not (tmp_path / "r").exists()
    assert main(["report", str(a), str(b), "--out", str(tmp_path / "r"), "--resamples", "200"]) == 2
    # one version alone is fine; told to, both go into one report, each sweep's version listed
    build.build_report([a], tmp_path / "ra", n_resamples=200)
    assert main(["report", str(a), str(b), "--out", str(tmp_path / "r"), "--resamples", "200",
                 "--allow-mixed-versions"]) == 0
    text = (tmp_path / "r" / "report.md").read_text()
    assert "| a | `hash-a` | `1111aaaa` |" in text and "| b | `hash-b` | `2222bbbb` |" in text


def test_tables_without_a_code_version_are_a_version_of_their_own(tmp_path):
    old = _odometry_sweep(tmp_path, "old", old_schema=("code_version", "control"))
    new = _odometry_sweep(tmp_path, "new", version="1111aaaa")
    assert "code_version" not in pq.read_schema(storage.chunk_path(old, 0)).names
    assert (storage.read_episodes(old)["code_version"] == "unversioned").all()
    with pytest.raises(BugjaxError, match=r"\(new 1111aaaa, old unversioned\)"):
        build.load([tmp_path])
    df, summaries = build.load([tmp_path], allow_mixed_versions=True)
    assert sorted(s["code_version"] for s in summaries) == ["1111aaaa", "unversioned"] and len(df) == 160
    assert build.load([old])[1][0]["code_version"] == "unversioned"
    assert new.exists()


def test_bad_report_inputs(tmp_path, capsys):
    for option, value, message in (("--resamples", "10000000", "--resamples must be <= 1000000"),
                                   ("--resamples", "10", "--resamples must be >= 100"),
                                   ("--seed", "-1", "--seed must be >= 0")):
        assert main(["report", str(tmp_path), "--out", str(tmp_path / "r"), option, value]) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and "\n" not in err
    with pytest.raises(BugjaxError, match="no such folder"):
        build.build_report([tmp_path / "missing"], tmp_path / "r")
    with pytest.raises(BugjaxError, match="holds no sweep"):
        build.build_report([tmp_path], tmp_path / "r")


def test_compare_sweeps_counts_the_episodes_that_differ(tmp_path, capsys):
    cmp = lab("compare_sweeps")

    n = 10
    a = pd.DataFrame({"arena_seed": np.arange(n), "arena_file": [""] * n, "algorithm": ["alg1"] * n,
                      "odometry_model": ["heading"] * n, "odometry_sigma": [0.0] * 5 + [0.1] * 5, "p_fp": 0.0,
                      "p_fn": 0.0, "distance_sigma": 0.0, "seed": 0, "success": [True, False] * 5,
                      "ticks": np.arange(n) + 100, "hit_count": 2, "path_length": np.linspace(10, 20, n)})
    assert cmp.agreement(a, a)["all"]["same_and_path_within_0.1mm"] == 1.0
    b = a.copy()
    b.loc[0, "success"] = not b.loc[0, "success"]  # a noise-free episode changes outcome
    b.loc[7, "path_length"] += 0.01  # a noisy one takes a slightly longer path
    got = cmp.agreement(a, b.iloc[::-1])  # row order does not matter, keys do
    assert got["all"]["same_success"] == 0.9 and got["all"]["same_and_path_within_0.1mm"] == 0.8
    assert got["noise_free"]["episodes"] == 5 and got["noise_free"]["same_success"] == 0.8
    assert cmp.agreement(a, b.iloc[:4])["all"]["episodes"] == 4  # only episodes in both
    assert got["by_algorithm"]["alg1"]["success_b"] == 0.4
    assert cmp.main([str(tmp_path / "missing"), str(tmp_path)]) == 2
    assert "error" in capsys.readouterr().err


def test_a_zoo_sweep_has_its_own_section_and_never_decides_a_finding(sweeps, report, tmp_path):
    """An odometry sweep with an algorithm beyond the six (more episodes than fig11) is a zoo: its
    section lists every algorithm, and the findings stay fig11's."""
    rng = np.random.default_rng(1)
    arenas = np.arange(300, dtype=np.int32)
    rates = {**ODO_SUCCESS, "bug1": [0.97, 0.2, 0.1, 0.05, 0.0], "com": [0.1, 0.9, 0.9, 0.9, 0.9]}
    frames = [_rows("zoo", "hashzoo", a, {"odometry_sigma": lv}, _outcomes(rng, p, 300),
                    2.0 + _spread(rng, 0.5, 300), arenas)
              for a, r in rates.items() for lv, p in zip(LEVELS, r)]
    _write_sweep(tmp_path / "zoo", "zoo", frames)
    df, _ = build.load([tmp_path / "zoo"])
    (zoo,) = [r for r in analysis.analyse(df) if r.study.key == "odometry"]
    assert zoo.zoo and "bug1" in zoo.algorithms and zoo.rate("bug1", 0.0) == pytest.approx(0.97, abs=0.005)
    out = build.build_report([sweeps, tmp_path / "zoo"], tmp_path / "report", n_resamples=2000)
    text = (out / "report.md").read_text()
    zoo_part = text[text.index("## Zoo: every algorithm under odometry drift"):]
    assert "| bug1 | 97.0 (n=300)" in zoo_part.lower() or "97.0 (n=300)" in zoo_part
    assert json.loads((out / "findings.json").read_text()) == report[1]


def test_a_failing_finding_carries_its_diagnosis(report):
    """A finding that is not reproduced carries its recorded diagnosis in findings.json and under the
    report's findings table; one without a diagnosis is listed as undiagnosed; a reproduced one has none."""
    from bugjax._src.report import findings
    from bugjax._src.report.explanations import EXPLANATIONS

    out, verdicts = report
    keys = {key for key, *_ in findings.FINDINGS}
    assert set(EXPLANATIONS) <= keys and not set(EXPLANATIONS) & set(findings.CONTRADICTED_BY_CODE)
    assert verdicts["all-worse"]["status"] == "not reproduced"
    assert verdicts["all-worse"]["explanation"] == EXPLANATIONS["all-worse"]
    assert verdicts["table-d3"]["explanation"] == EXPLANATIONS["table-d3"]
    assert "explanation" not in verdicts["com-best"]  # reproduced here: no diagnosis shown
    text = (out / "report.md").read_text()
    why = text.split("### Why these findings are not reproduced")[1].split("\n## ")[0]
    assert f"- **all-worse** (not reproduced): {EXPLANATIONS['all-worse']}" in why
    # alg2-vs-com1 fails in this synthetic data and has no diagnosis recorded
    assert "alg2-vs-com1" not in EXPLANATIONS
    assert "- **alg2-vs-com1** (not reproduced): no diagnosis recorded" in why
    assert "**com-best**" not in why
