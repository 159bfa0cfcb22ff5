"""Top-down episode plot in the style of the paper's Fig. 10: walls and obstacles, true and
estimated paths, hit, leave and reversal points, start S and target T with its 1 m success circle."""

from __future__ import annotations

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Rectangle

from bugjax._src import metrics, robot
from bugjax._src.control import state as S

HITS = (S.EV_HIT, S.EV_HIT_KNOWN)
LEAVES = (S.EV_LEAVE_FREE, S.EV_LEAVE_MLINE)
REVERSALS = (S.EV_HIT_KNOWN, S.EV_REVERSE_KNOWN, S.EV_REVERSE_FP)


def draw(ax, arena, records, title: str = "", legend: bool = True) -> None:
    """Draw one episode on matplotlib axes ``ax`` (records: numpy ``TickRecord``, (T, ...))."""

    for cx, cy, hx, hy in np.asarray(arena.walls):
        ax.add_patch(Rectangle((cx - hx, cy - hy), 2 * hx, 2 * hy, color="0.2", lw=0))
    for cx, cy, hx, hy, yaw in np.asarray(getattr(arena, "obstacles", np.zeros((0, 5)))):
        c, s = np.cos(yaw), np.sin(yaw)  # the corner at (-hx, -hy) in the box frame
        ax.add_patch(Rectangle((cx - c * hx + s * hy, cy - s * hx - c * hy), 2 * hx, 2 * hy,
                               angle=float(np.degrees(yaw)), color="0.35", lw=0))
    for cx, cy, r in np.asarray(getattr(arena, "pillars", np.zeros((0, 3)))):
        ax.add_patch(Circle((cx, cy), r, color="0.35", lw=0))
    live = ~np.asarray(records.done)
    pose = np.asarray(records.pose)[live]
    est = np.asarray(records.est_xy)[live]
    event = np.asarray(records.event)[live]
    ax.plot(pose[:, 0], pose[:, 1], "-", color="tab:blue", lw=1.2, label="true path")
    if np.abs(est - pose[:, :2]).max(initial=0.0) > 1e-3:
        ax.plot(est[:, 0], est[:, 1], "--", color="tab:orange", lw=0.9, label="estimated path")
    for codes, marker, color, name in (
        (HITS, "x", "tab:red", "hit point"),
        (LEAVES, "^", "tab:green", "leave point"),
        (REVERSALS, "s", "tab:purple", "reversal"),
    ):
        at = np.isin(event, codes)
        if at.any():
            ax.plot(pose[at, 0], pose[at, 1], marker, color=color, ms=6, mew=1.5, ls="none", label=name)
    sx, sy = arena.start
    tx, ty = arena.target
    ax.plot(sx, sy, "o", color="tab:green", ms=8)
    ax.annotate("S", (sx, sy), xytext=(5, 5), textcoords="offset points", fontweight="bold")
    ax.add_patch(Circle((tx, ty), metrics.SUCCESS_RADIUS, fill=False, color="tab:red", lw=1, ls=":"))
    ax.plot(tx, ty, "*", color="tab:red", ms=12)
    ax.annotate("T", (tx, ty), xytext=(6, 6), textcoords="offset points", fontweight="bold")
    xmin, xmax, ymin, ymax = arena.extent
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=10)
    if legend:
        ax.legend(loc="lower right", fontsize=7, framealpha=0.8)


def episode_title(name: str, summary: dict) -> str:
    """Title like the paper's panels: ``Alg2 (172.1 s)``; failures show the time run."""
    seconds = summary["time_to_goal"] if summary["success"] else summary["ticks"] * robot.CONTROL_DT
    mark = "" if summary["success"] else ", not reached"
    return f"{name} ({seconds:.1f} s{mark})"


def save_png(path, arena, records, title: str) -> None:
    matplotlib.use("Agg")

    fig, ax = plt.subplots(figsize=(6, 6))
    draw(ax, arena, records, title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
