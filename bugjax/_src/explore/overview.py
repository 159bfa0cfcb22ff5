"""The overview's tables: each sweep's config, code versions and counts, and the paper's
findings checked on the sweeps by the report's own code (``report.analysis``, ``report.findings``,
the same rows ``bugjax report`` reads). The findings take seconds to minutes on a large table
(bootstrap tests), so :class:`Findings` computes them in a thread while the page is up."""

from __future__ import annotations

import json
import threading

import pandas as pd
from dash import html

from bugjax._src.errors import BugjaxError
from bugjax._src.explore.query import Catalog
from bugjax._src.report import analysis, findings, sensor, world
from bugjax._src.sweep import storage


def sweep_rows(catalog: Catalog) -> list[dict]:
    """One summary per sweep: folder, config name and hash, code versions, episodes done of
    planned, algorithms with their episode counts."""
    counts = catalog.counts()
    out = []
    for i, s in enumerate(catalog.sweeps):
        mine = counts[counts["sid"] == i]
        m = s.manifest
        out.append({"sweep": s.label, "folder": str(s.folder), "config hash": m["config_hash"],
                    "code version": ", ".join(s.versions), "backend": m["config"].get("backend", ""),
                    "episodes": f"{int(mine['episodes'].sum()):,} of {int(m['n_episodes']):,}",
                    "per algorithm": ", ".join(f"{a} {int(n):,}" for a, n in zip(mine["algorithm"], mine["episodes"]))})
    return out


def config_text(manifest: dict) -> str:
    return json.dumps(manifest.get("config", {}), indent=1, sort_keys=True)


def _table(rows: list[dict]) -> html.Table:
    header = list(rows[0]) if rows else []
    return html.Table([html.Tr([html.Th(h) for h in header])]
                      + [html.Tr([html.Td(str(r[h])) for h in header]) for r in rows],
                      className="bugjax-table")


def sweeps_block(catalog: Catalog) -> html.Div:
    """The sweeps table with each config folded out below it."""
    return html.Div([html.H3("Sweeps"), _table(sweep_rows(catalog))]
                    + [html.Details([html.Summary(f"config of {s.label}"), html.Pre(config_text(s.manifest))])
                       for s in catalog.sweeps])


def compute_findings(catalog: Catalog) -> list:
    """The paper's findings (``report.findings.Verdict``) on the sweeps' rows that the report's
    studies read (the study's world: planar robot, 14 m arenas, no obstacles, exact sensors)."""
    frames = [world.label(storage.read_episodes(s.folder), s.manifest) for s in catalog.sweeps]
    df = pd.concat(frames, ignore_index=True)
    plain = df[(df["robot"] == "planar") & (df["arena_size"] == world.DEFAULT_SIZE) & ~df["furnished"]
               & sensor.plain(df)]
    return findings.evaluate(analysis.best_by_study(analysis.analyse(plain)))


class Findings:
    """The findings, computed once in a background thread (:attr:`verdicts` when :attr:`done`)."""

    def __init__(self, catalog: Catalog):
        self.catalog = catalog
        self.verdicts: list = []
        self.error = ""
        self.done = False
        self.thread = threading.Thread(target=self._run, daemon=True)

    def start(self) -> None:
        self.thread.start()

    def _run(self) -> None:
        try:
            self.verdicts = compute_findings(self.catalog)
        except Exception as exc:  # noqa: BLE001 - shown on the page; the rest of the page still works
            self.error = str(exc) if isinstance(exc, BugjaxError) else f"{type(exc).__name__}: {exc}"
        finally:
            self.done = True

    def rows(self) -> list[dict]:
        return self.rows_of(self.verdicts)

    @staticmethod
    def rows_of(verdicts) -> list[dict]:
        return [{"section": v.section, "finding": v.claim, "criterion": v.criterion, "verdict": v.status,
                 "our numbers": v.evidence} for v in verdicts]


def findings_block(f: Findings) -> html.Div:
    if not f.done:
        return html.Div("computing the findings (bootstrap tests, as `bugjax report`)...")
    if f.error:
        return html.Div(f"no findings: {f.error}")
    tested = [r for r in f.rows() if r["verdict"] != findings.NOT_TESTED]
    if not tested:
        return html.Div("these sweeps hold none of the paper's studies, so no finding is tested")
    return html.Div([html.Div(f"{len(tested)} of {len(f.verdicts)} findings tested; the paper's numbers are in "
                              "each criterion"), _table(tested)])
