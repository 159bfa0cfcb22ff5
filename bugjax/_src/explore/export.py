"""``bugjax explore DIR --html FILE``: the overview as one self-contained HTML file (plotly.js
inlined once, no server, no replay) to share or attach to a paper's supplement: the sweeps and
their configs, success against each swept axis with 95 % intervals, the ECDF of normalised
lengths, and the paper's findings. Written to a temporary name and renamed into place; an
existing file is replaced only with ``force``."""

from __future__ import annotations

import html
import os
import tempfile
from pathlib import Path

from bugjax._src.errors import BugjaxError
from bugjax._src.explore import figures, overview
from bugjax._src.explore.query import Catalog
from bugjax._src.sweep import version


def _table(rows: list[dict]) -> str:
    if not rows:
        return "<p>none</p>"
    head = "".join(f"<th>{html.escape(h)}</th>" for h in rows[0])
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in r.values()) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def document(catalog: Catalog) -> str:
    """The overview page's HTML text."""
    labels = [s.label for s in catalog.sweeps]
    parts, first = [], True
    for axis in catalog.axes() or ["odometry_sigma"]:
        for fig in (figures.success_figure(catalog.success_by(axis), axis, labels),
                    figures.length_figure(catalog.length_quantiles(axis), axis, labels)):
            parts.append(fig.to_html(full_html=False, include_plotlyjs=True if first else False))
            first = False
    verdicts = overview.compute_findings(catalog)
    tested = [r for r in overview.Findings.rows_of(verdicts) if r["verdict"] != "not tested"]
    configs = "".join(f"<details><summary>config of {html.escape(s.label)}</summary><pre>"
                      f"{html.escape(overview.config_text(s.manifest))}</pre></details>" for s in catalog.sweeps)
    title = "bugjax sweeps: " + ", ".join(labels)
    style = ("body{font-family:sans-serif;margin:16px}table{border-collapse:collapse;font-size:13px}"
             "td,th{border:1px solid #ccc;padding:3px 6px;text-align:left}")
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>"
            f"<style>{style}</style></head><body><h1>{html.escape(title)}</h1>"
            f"<p>written by bugjax code version {version.code_version()}</p>"
            f"<h2>Sweeps</h2>{_table(overview.sweep_rows(catalog))}{configs}<h2>Figures</h2>{''.join(parts)}"
            f"<h2>The paper's findings</h2>{_table(tested)}</body></html>\n")


def write(catalog: Catalog, path, force: bool = False) -> Path:
    """Write :func:`document` to ``path`` atomically (an existing file only with ``force``)."""
    path = Path(path)
    if path.exists() and not force:
        raise BugjaxError(f"{path} exists; choose another --html file or pass --force to replace it")
    if path.is_dir():
        raise BugjaxError(f"{path} is a folder; give --html a file name")
    if not path.parent.is_dir():
        raise BugjaxError(f"folder {path.parent} does not exist; create it or choose another --html file")
    text = document(catalog)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    umask = os.umask(0)
    os.umask(umask)
    os.fchmod(fd, 0o666 & ~umask)  # an ordinary file to share, not mkstemp's private mode
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
