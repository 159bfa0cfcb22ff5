"""The study's figures in the paper's form: success-rate bars and normalised-length box plots.

One figure per study (Fig. 11, 13(a,b), 13(c,d), 14): panel (a) success percentage per
algorithm, grouped by noise level; panel (b) box plots of the normalised trajectory length
(all episodes, failures included, as the paper's) per algorithm and level. Written as PNG
and PDF with matplotlib's non-interactive backend.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np

from bugjax._src.control.registry import COLORS  # from the algorithm registry
from bugjax._src.report import paper
from bugjax._src.report.analysis import StudyResult


def _offsets(n: int, width: float) -> np.ndarray:
    return (np.arange(n) - (n - 1) / 2) * width


def study_figure(result: StudyResult):
    """A matplotlib Figure with the (a) success and (b) length panels of one study."""

    matplotlib.use("Agg")

    study, levels, algos = result.study, result.levels, result.algorithms
    fig, (ax_s, ax_l) = plt.subplots(1, 2, figsize=(12, 4.2), constrained_layout=True)
    x = np.arange(len(levels))
    width = 0.8 / len(algos)
    for off, a in zip(_offsets(len(algos), width), algos):
        rates = 100 * result.success.loc[a].to_numpy(dtype=float)
        ax_s.bar(x + off, rates, width, label=paper.NAMES.get(a, a), color=COLORS.get(a))
        data = []
        for lv in levels:
            rows = result.rows
            v = rows.loc[(rows["algorithm"] == a) & (rows[study.axis] == lv), "normalised_length"].to_numpy(float)
            data.append(v[np.isfinite(v)])
        keep = [i for i, d in enumerate(data) if len(d)]
        if keep:
            box = ax_l.boxplot([data[i] for i in keep], positions=x[keep] + off, widths=width * 0.85,
                               patch_artist=True, manage_ticks=False, flierprops={"markersize": 2},
                               medianprops={"color": "black"})
            for patch in box["boxes"]:
                patch.set_facecolor(COLORS.get(a, "white"))
                patch.set_alpha(0.8)
    ticks = [f"{lv:g}" for lv in levels]
    for ax in (ax_s, ax_l):
        ax.set_xticks(x, ticks)
        ax.set_xlabel(result.label.replace(" (%)", ""))
        ax.grid(axis="y", alpha=0.3)
    ax_s.set_ylim(0, 115)  # headroom for the legend
    ax_s.set_yticks(range(0, 101, 20))
    ax_s.set_ylabel("reached the goal (%)")
    ax_s.set_title(f"(a) success rate, {result.n_arenas} arenas")
    ax_l.set_ylabel("trajectory length / optimal length")
    ax_l.set_title("(b) normalised trajectory length")
    ax_s.legend(ncols=min(len(algos), 6), fontsize="small", loc="upper right")
    variant = f" ({result.variant.replace('`', '')})" if result.variant else ""
    fig.suptitle(f"{study.figure} (bugjax): {study.title}{variant}, sweep {result.sweep}")
    return fig


def save(fig, folder, stem: str, dpi: int = 150) -> list[Path]:
    """Write ``fig`` as ``<stem>.png`` and ``.pdf`` into ``folder`` (made if missing), close it,
    and return the two paths: every report figure is saved here."""

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = [folder / f"{stem}.png", folder / f"{stem}.pdf"]
    try:
        for p in paths:
            fig.savefig(p, dpi=dpi)
    finally:
        plt.close(fig)
    return paths


def write_study_figure(result: StudyResult, folder: Path) -> list[Path]:
    """Write ``<sweep>_<study>.png`` and ``.pdf`` into ``folder``; return their paths."""
    return save(study_figure(result), folder, f"{result.sweep}_{result.study.key}")
