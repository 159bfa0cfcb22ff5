"""``bugjax report``: sweep folders -> figures (PNG, PDF) and ``report.md``.

A report folder is assembled in a temporary sibling and renamed into place, so an existing
report is replaced only whole and only with ``force``. Its findings compare sweeps with each other,
so the sweeps must come from one code version (``bugjax._src.sweep.version``; tables from before code
versions read as ``unversioned``); ``allow_mixed_versions`` (``--allow-mixed-versions``) lifts that.

Sections: the sweeps, the paper's findings, one per study (the paper's figure and Appendix D
tables), a precision section for each odometry study with more data than the study's design
(``precision``: cluster-bootstrap intervals on all rows beside a study-sized subset), then the
studies beyond the paper (wheeled robot, arena size, obstacles, sensor noise).
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

import pandas as pd

from bugjax._src import __version__
from bugjax._src.errors import BugjaxError
from bugjax._src.report import (
    analysis,
    figures,
    findings,
    markdown,
    precision,
    sensor,
    stats,
    wheel,
    world,
)
from bugjax._src.sweep import storage


def find_sweeps(folder: Path) -> list[Path]:
    """``folder`` if it is a sweep, else its sub-folders that are, sorted by name."""
    folder = Path(folder)
    if not folder.is_dir():
        raise BugjaxError(f"{folder}: no such folder; give a sweep folder written by `bugjax sweep`")
    if (folder / storage.MANIFEST).exists():
        return [folder]
    found = sorted(p for p in folder.iterdir() if (p / storage.MANIFEST).exists())
    if not found:
        raise BugjaxError(f"{folder}: holds no sweep (no {storage.MANIFEST} in it or its sub-folders)")
    return found


def _sweep_summary(root: Path, manifest: dict, df: pd.DataFrame) -> dict:
    infos = storage.chunk_info(root)
    compile_by_run = {i.get("run_id", ""): float(i.get("compile_s", 0.0)) for i in infos}
    wall = sum(float(i.get("wall_s", "nan")) for i in infos) + sum(compile_by_run.values())
    devices = sorted({i.get("device", "") for i in infos} - {""})
    return {
        "name": manifest["name"],
        "config_hash": manifest["config_hash"],
        "code_version": ", ".join(sorted(df["code_version"].unique())),
        "backend": ", ".join(sorted(df["backend"].unique())),
        "episodes": f"{len(df)} of {manifest['n_episodes']}",
        "arenas": int(df["arena_index"].nunique()),
        "algorithms": list(dict.fromkeys(df["algorithm"])),
        "wall_time": f"{wall:.0f} s" if wall == wall else "n/a",
        "device": "; ".join(devices) or "n/a",
    }


def check_versions(summaries: list[dict]) -> None:
    """Refuse sweeps of more than one code version, naming each sweep's version and the flag."""
    versions = sorted({v for s in summaries for v in s["code_version"].split(", ")})
    if len(versions) > 1:
        which = ", ".join(f"{s['name']} {s['code_version']}" for s in summaries)
        raise BugjaxError(f"the sweeps come from {len(versions)} code versions ({which}); rerun them with one "
                          "code version, report them apart, or pass --allow-mixed-versions")


def load(folders: list[Path], allow_mixed_versions: bool = False) -> tuple[pd.DataFrame, list[dict]]:
    """All episode rows of the sweeps under ``folders`` and one summary per sweep (one code
    version unless ``allow_mixed_versions``)."""
    frames, summaries, seen = [], [], set()
    for folder in folders:
        for root in find_sweeps(folder):
            if root.resolve() in seen:  # the same sweep named twice counts once
                continue
            seen.add(root.resolve())
            manifest = storage.read_manifest(root)
            df = world.label(storage.read_episodes(root), manifest)
            frames.append(df)
            summaries.append(_sweep_summary(root, manifest, df))
    if not allow_mixed_versions:
        check_versions(summaries)
    return pd.concat(frames, ignore_index=True), summaries


def _ours(verdicts) -> dict:
    return {v.key: {"status": v.status, "evidence": v.evidence, **({"explanation": v.explanation} if v.explanation else {})}
            for v in verdicts}


def build_report(
    folders: list[Path], out: Path, force: bool = False, n_resamples: int = stats.N_RESAMPLES, seed: int = 0,
    allow_mixed_versions: bool = False,
) -> Path:
    """Write ``out/report.md``, ``out/findings.json`` and ``out/figures/*`` from the sweeps; return ``out``."""
    out = Path(out)
    if out.exists() and not force:
        raise BugjaxError(f"{out} exists; pass --force to replace the report or choose another --out")
    if out.exists() and any(out.rglob("manifest.json")):
        raise BugjaxError(f"{out} holds sweep results, which --force would delete; choose another --out")
    df, summaries = load(folders, allow_mixed_versions)
    # The paper's studies read the study's world: 14 m arenas without obstacles, exact sensors.
    plain = df[(df["robot"] == "planar") & (df["arena_size"] == world.DEFAULT_SIZE) & ~df["furnished"] & sensor.plain(df)]
    results = analysis.analyse(plain, n_resamples=n_resamples, seed=seed)
    sized, furnished = world.has_size_study(df), world.has_obstacle_study(df)
    if not results and not wheel.has_study(df) and not sized and not furnished and not sensor.has_any(df):
        raise BugjaxError("the sweeps vary no noise axis with the others at zero, so there is no study to report")
    best = analysis.best_by_study(results)
    verdicts = findings.evaluate(best, analysis.split_seeds(best, n_resamples=n_resamples, seed=seed))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        sections = []
        for r in results:
            paths = figures.write_study_figure(r, tmp / "figures")
            sections.append(markdown.study_section(r, [f"figures/{p.name}" for p in paths]))
        sections += precision.sections(results, tmp / "figures", n_resamples=n_resamples, seed=seed)
        if wheel.has_study(df):
            paths = wheel.figure(df, tmp / "figures")
            sections.append(wheel.section(df, [f"figures/{p.name}" for p in paths]))
        if sized:
            paths = world.size_figure(df, tmp / "figures")
            sections.append(world.size_section(df, [f"figures/{p.name}" for p in paths]))
        if furnished:
            paths = world.obstacle_figure(df, tmp / "figures")
            sections.append(world.obstacle_section(df, [f"figures/{p.name}" for p in paths]))
        sections += sensor.sections(df, tmp / "figures")
        (tmp / "report.md").write_text(markdown.document(__version__, summaries, verdicts, sections))
        (tmp / "findings.json").write_text(json.dumps(_ours(verdicts), indent=2) + "\n")
        if out.exists():
            old = out.with_name(f".{out.name}.old")
            shutil.rmtree(old, ignore_errors=True)
            os.replace(out, old)
            os.replace(tmp, out)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
