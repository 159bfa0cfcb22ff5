"""The explorer's Plotly figures, built in Python (the page draws them with plotly.js; no
plotting JavaScript of ours): success against a swept axis with 95 % intervals, the ECDF of
normalised lengths, and one replayed episode (arena, true and estimated paths coloured by mode,
hit and leave points, the rangefinder rays at a chosen tick, the goal and its 1 m circle)."""

from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.graph_objects as go
from plotly.subplots import make_subplots

from bugjax._src import metrics, robot
from bugjax._src.control import state as S
from bugjax._src.control.registry import COLORS, NAMES
from bugjax._src.episode.plot import HITS, LEAVES, REVERSALS

MODE_COLORS = {"forward": "#1f77b4", "wall_following": "#ff7f0e", "rotate_to_target": "#2ca02c",
               "rotate_180": "#9467bd", "stopped": "#7f7f7f"}
WALL = "rgb(60,60,60)"
OBSTACLE = "rgb(100,100,100)"


def _name(algorithm: str) -> str:
    return NAMES.get(algorithm, algorithm)


def success_figure(df: pd.DataFrame, axis: str, labels: list[str]) -> go.Figure:
    """Success rate against ``axis`` per (sweep, algorithm) with the Wilson 95 % interval
    (``query.Catalog.success_by`` rows); ``labels`` name the sweeps by position."""
    fig = go.Figure()
    several = df["sid"].nunique() > 1
    numeric = pd.api.types.is_numeric_dtype(df["level"])
    for (sid, alg), g in df.groupby(["sid", "algorithm"], sort=False):
        name = _name(alg) + (f" ({labels[sid]})" if several else "")
        fig.add_trace(go.Scatter(
            x=g["level"], y=100 * g["rate"], mode="lines+markers" if numeric else "markers", name=name,
            line=dict(color=COLORS.get(alg), dash="dash" if several and sid else "solid"),
            error_y=dict(type="data", symmetric=False, array=100 * (g["hi"] - g["rate"]),
                         arrayminus=100 * (g["rate"] - g["lo"])),
            customdata=np.stack([g["k"], g["n"]], axis=1),
            hovertemplate="%{x}: %{y:.1f} % (%{customdata[0]} of %{customdata[1]})<extra>" + name + "</extra>"))
    fig.update_layout(title=f"Success against {axis} (95 % Wilson intervals)", xaxis_title=axis,
                      yaxis_title="success (%)", yaxis_range=[-3, 103], template="plotly_white",
                      margin=dict(l=50, r=20, t=50, b=40), height=380)
    return fig


def length_figure(df: pd.DataFrame, axis: str, labels: list[str]) -> go.Figure:
    """The ECDF of the normalised length per algorithm, one panel per ``axis`` value
    (``query.Catalog.length_quantiles`` rows: the quantile function drawn as the ECDF)."""
    levels = list(dict.fromkeys(df["level"].tolist()))
    fig = make_subplots(rows=1, cols=max(1, len(levels)), shared_yaxes=True,
                        subplot_titles=[f"{axis} = {v}" for v in levels])
    several = df["sid"].nunique() > 1
    shown = set()
    for _, r in df.iterrows():
        q = np.asarray(r["q"], dtype=float)
        p = np.linspace(0.0, 1.0, len(q))
        name = _name(r["algorithm"]) + (f" ({labels[r['sid']]})" if several else "")
        fig.add_trace(go.Scatter(x=q, y=p, mode="lines", name=name, legendgroup=name, showlegend=name not in shown,
                                 line=dict(color=COLORS.get(r["algorithm"]), shape="hv",
                                           dash="dash" if several and r["sid"] else "solid"),
                                 hovertemplate="length %{x:.2f}: %{y:.0%}<extra>" + f"{name}, n={r['n']}</extra>"),
                      row=1, col=levels.index(r["level"]) + 1)
        shown.add(name)
    fig.update_xaxes(title_text="normalised length", type="log")
    fig.update_yaxes(title_text="fraction of episodes", col=1)
    fig.update_layout(title="Normalised path length (ECDF; bimodal where wall following goes the long way)",
                      template="plotly_white", margin=dict(l=50, r=20, t=70, b=40), height=360)
    return fig


def _box(cx, cy, hx, hy, yaw=0.0) -> tuple[list, list]:
    c, s = np.cos(yaw), np.sin(yaw)
    corners = np.array([[-hx, -hy], [hx, -hy], [hx, hy], [-hx, hy], [-hx, -hy]])
    return (cx + c * corners[:, 0] - s * corners[:, 1]).tolist(), (cy + s * corners[:, 0] + c * corners[:, 1]).tolist()


def _arena_traces(arena) -> list:
    """The walls, turned boxes and pillars as filled outlines (one trace each kind, NaN-separated)."""
    traces = []
    shapes = [(np.asarray(arena.walls), WALL, "walls", lambda w: _box(*w)),
              (np.asarray(getattr(arena, "obstacles", np.zeros((0, 5)))), OBSTACLE, "obstacles", lambda b: _box(*b)),
              (np.asarray(getattr(arena, "pillars", np.zeros((0, 3)))), OBSTACLE, "pillars",
               lambda p: ((p[0] + p[2] * np.cos(np.linspace(0, 2 * np.pi, 25))).tolist(),
                          (p[1] + p[2] * np.sin(np.linspace(0, 2 * np.pi, 25))).tolist()))]
    for rows, color, name, outline in shapes:
        xs, ys = [], []
        for r in rows:
            x, y = outline(r)
            xs += x + [None]
            ys += y + [None]
        if xs:
            traces.append(go.Scatter(x=xs, y=ys, fill="toself", fillcolor=color, line=dict(color=color, width=0.5),
                                     mode="lines", name=name, hoverinfo="skip", showlegend=False))
    return traces


def _runs(modes: np.ndarray) -> list[tuple[int, int]]:
    """``(start, stop)`` of each run of equal values (stop exclusive)."""
    cut = np.flatnonzero(modes[1:] != modes[:-1]) + 1
    edges = [0, *cut.tolist(), len(modes)]
    return list(zip(edges[:-1], edges[1:]))


def replay_figure(arena, records, tick: int | None = None, title: str = "") -> go.Figure:
    """One episode over its arena (records: numpy ``TickRecord`` of the ticks run); the rays
    are drawn at ``tick`` (default the last). The true path's last point is its final pose."""
    fig = go.Figure(_arena_traces(arena))
    pose = np.asarray(records.pose)
    est = np.asarray(records.est_xy)
    mode = np.asarray(records.mode)
    event = np.asarray(records.event)
    shown = set()
    for a, b in _runs(mode):
        name = S.MODE_NAMES[mode[a]]
        seg = slice(a, min(b + 1, len(mode)))  # overlap one point so the path stays continuous
        fig.add_trace(go.Scatter(x=pose[seg, 0], y=pose[seg, 1], mode="lines", name=f"true path: {name}",
                                 legendgroup=name, showlegend=name not in shown,
                                 line=dict(color=MODE_COLORS.get(name, "black"), width=2),
                                 meta="true-path", hovertemplate="(%{x:.2f}, %{y:.2f})<extra>" + name + "</extra>"))
        shown.add(name)
    fig.add_trace(go.Scatter(x=est[:, 0], y=est[:, 1], mode="lines", name="estimated path (odometry)",
                             line=dict(color="rgba(214,39,40,0.7)", width=1.2, dash="dot"), hoverinfo="skip"))
    if len(pose):
        fig.add_trace(go.Scatter(x=pose[:, 0], y=pose[:, 1], mode="lines", line=dict(width=0), showlegend=False,
                                 meta="true-path-all", hoverinfo="skip", visible=True, opacity=0))
    for codes, symbol, color, name in ((HITS, "x", "#d62728", "hit point"), (LEAVES, "triangle-up", "#2ca02c",
                                        "leave point"), (REVERSALS, "square", "#9467bd", "reversal")):
        at = np.isin(event, codes)
        if at.any():
            fig.add_trace(go.Scatter(x=pose[at, 0], y=pose[at, 1], mode="markers", name=name,
                                     marker=dict(symbol=symbol, size=10, color=color, line=dict(width=2, color=color))))
    if len(pose):
        t = len(pose) - 1 if tick is None else int(np.clip(tick, 0, len(pose) - 1))
        x, y, yaw = pose[t]
        ranges = np.asarray(records.ranges)[t]
        xs, ys = [], []
        for angle, r in zip(robot.RAY_ANGLES, ranges):
            reach = robot.BODY_RADIUS + float(r)
            xs += [x, x + reach * np.cos(yaw + angle), None]
            ys += [y, y + reach * np.sin(yaw + angle), None]
        fig.add_trace(go.Scatter(x=xs, y=ys, mode="lines", name=f"rays at {t * robot.CONTROL_DT:.1f} s",
                                 line=dict(color="rgba(31,119,180,0.45)", width=1), hoverinfo="skip"))
        fig.add_trace(go.Scatter(x=[x], y=[y], mode="markers", name="robot", showlegend=False,
                                 marker=dict(size=9, color="black", symbol="circle-open", line=dict(width=2))))
    sx, sy = map(float, arena.start)
    tx, ty = map(float, arena.target)
    ring = np.linspace(0, 2 * np.pi, 73)
    fig.add_trace(go.Scatter(x=tx + metrics.SUCCESS_RADIUS * np.cos(ring), y=ty + metrics.SUCCESS_RADIUS * np.sin(ring),
                             mode="lines", name="goal (1 m)", line=dict(color="#d62728", dash="dot"), hoverinfo="skip"))
    fig.add_trace(go.Scatter(x=[sx, tx], y=[sy, ty], mode="markers+text", text=["S", "T"], textposition="top right",
                             marker=dict(symbol=["circle", "star"], size=[10, 14], color=["#2ca02c", "#d62728"]),
                             showlegend=False, hoverinfo="skip"))
    xmin, xmax, ymin, ymax = arena.extent
    fig.update_xaxes(range=[xmin, xmax], showgrid=False, zeroline=False, visible=False)
    fig.update_yaxes(range=[ymin, ymax], showgrid=False, zeroline=False, visible=False, scaleanchor="x", scaleratio=1)
    fig.update_layout(title=title, template="plotly_white", height=560, margin=dict(l=10, r=10, t=50, b=10),
                      legend=dict(orientation="h", y=-0.02), uirevision="replay")
    return fig
