"""The explorer's web page: a Dash app over a :class:`~bugjax._src.explore.query.Catalog`.

Tabs: Overview (each sweep's config, code version and counts; success against a swept axis with
95 % intervals; the ECDF of normalised lengths; the paper's findings), Episodes (every row, paged,
filtered and sorted on the server through AG Grid's infinite row model), Paired (A succeeded, B
failed on the same arena, noise and seed), Compare (two sweeps' changed outcomes) and Replay (one
or two episodes re-run on MuJoCo C, ``explore.replay``). A click on a row of any table replays it.
Plotly figures are built in Python (``explore.figures``); Dash serves its own scripts from the
installed packages, so the page needs no network.

The only files served are inside the sweep folders (``/files/<sweep>/<path>``; anything that
resolves outside, through ``..`` or a link, is a 404), and the page writes only the replays
under each sweep's ``replays/``.
"""

from __future__ import annotations

import json
import threading
from pathlib import Path

import dash
import dash_ag_grid as dag
import flask
import pandas as pd
from dash import Input, Output, State, dcc, html

from bugjax._src.errors import BugjaxError
from bugjax._src.explore import figures, overview, replay
from bugjax._src.explore.query import NOISE_AXES, Catalog, grid_filters, grid_sort
from bugjax._src.sweep import version

COLUMNS = ("sweep", "episode", "algorithm", "arena_index", "arena_seed", *NOISE_AXES, "seed", "success",
           "time_to_goal", "path_length", "normalised_length", "hit_count", "ticks", "final_distance",
           "collision_count", "code_version")
NUMBER = {"episode", "arena_index", "arena_seed", *NOISE_AXES, "seed", "time_to_goal", "path_length",
          "normalised_length", "hit_count", "ticks", "final_distance", "collision_count"}
PAGE = 100  # rows per block the grid asks for


def _column_defs(columns) -> list[dict]:
    return [{"field": c, "filter": "agNumberColumnFilter" if c in NUMBER else "agTextColumnFilter",
             "sortable": True, "floatingFilter": True, "minWidth": 90} for c in columns]


def _grid(id_: str, columns, height: int = 520) -> dag.AgGrid:
    return dag.AgGrid(id=id_, columnDefs=_column_defs(columns), rowModelType="infinite", getRowId="params.data.id",
                      defaultColDef={"resizable": True, "filterParams": {"maxNumConditions": 2}},
                      dashGridOptions={"cacheBlockSize": PAGE, "maxBlocksInCache": 10, "rowSelection": "single"},
                      columnSize="autoSize", style={"height": f"{height}px"}, className="ag-theme-alpine")


def _records(df: pd.DataFrame, ids) -> list[dict]:
    out = json.loads(df.to_json(orient="records"))  # NaN -> null, numpy -> JSON types
    for row, i in zip(out, ids):
        row["id"] = i
    return out


class Explorer:
    """The app and the server state it needs: the catalog, replays done so far, the findings."""

    def __init__(self, catalog: Catalog):
        self.catalog = catalog
        self.replays: dict[tuple[int, int], replay.Replay] = {}
        self.lock = threading.Lock()  # one replay at a time (MuJoCo C and a compile each)
        self.findings = overview.Findings(catalog)  # started by the server once the port is bound
        self.app = dash.Dash(__name__, title="bugjax explore", suppress_callback_exceptions=True,
                             update_title=None)
        self.app.layout = self.layout()
        self.app.server.add_url_rule("/files/<int:sid>/<path:rel>", "files", self.serve_file)
        self.callbacks()

    # ---- files ----------------------------------------------------------------------------
    def resolve(self, sid: int, rel: str) -> Path | None:
        """The file ``rel`` of sweep ``sid`` if it lies inside that sweep's folder, else None."""
        if not 0 <= sid < len(self.catalog.sweeps):
            return None
        root = self.catalog.sweeps[sid].folder.resolve()
        path = (root / rel).resolve()
        return path if path.is_relative_to(root) and path.is_file() else None

    def serve_file(self, sid: int, rel: str):
        path = self.resolve(sid, rel)
        if path is None:
            flask.abort(404)
        return flask.send_file(path, as_attachment=path.suffix in (".csv", ".mp4", ".parquet"))

    def link(self, sid: int, path: Path) -> str:
        rel = path.resolve().relative_to(self.catalog.sweeps[sid].folder.resolve())
        return f"/files/{sid}/{rel.as_posix()}"

    # ---- replays --------------------------------------------------------------------------
    def replay(self, sid: int, episode: int) -> replay.Replay:
        key = (int(sid), int(episode))
        with self.lock:
            if key not in self.replays:
                s = self.catalog.sweeps[key[0]]
                self.replays[key] = replay.replay(s.folder, s.manifest, self.catalog.row(*key))
            return self.replays[key]

    # ---- layout ---------------------------------------------------------------------------
    def layout(self):
        c = self.catalog
        algorithms = c.algorithms()
        # the paired view opens on the paper's M-line pair where both ran, else the first and last
        a, b = ("alg1", "bug2") if {"alg1", "bug2"} <= set(algorithms) else (algorithms[0], algorithms[-1])
        axes = c.axes() or ["odometry_sigma"]
        sweeps = [{"label": s.label, "value": i} for i, s in enumerate(c.sweeps)]
        overview_tab = html.Div([
            overview.sweeps_block(c),
            html.Div([html.Label("swept axis "), dcc.Dropdown(axes, axes[0], id="axis", clearable=False,
                                                              style={"width": "260px"})]),
            dcc.Graph(id="success-graph"), dcc.Graph(id="length-graph"),
            html.H3("The paper's findings"), html.Div(id="findings"),
            dcc.Interval(id="findings-poll", interval=1500),
        ])
        episodes_tab = html.Div([html.Div(id="episodes-count"), _grid("episodes-grid", COLUMNS)])
        pair_columns = ("sweep", "arena_index", "arena_seed", *NOISE_AXES, "seed", "episode_a", "episode_b",
                        "time_a", "final_distance_b", "length_a", "length_b", "hits_a", "hits_b")
        paired_tab = html.Div([
            html.Div([html.Label("A succeeded: "), dcc.Dropdown(algorithms, a, id="paired-a",
                                                               clearable=False, style={"width": "160px"}),
                      html.Label(" B failed: "), dcc.Dropdown(algorithms, b, id="paired-b",
                                                             clearable=False, style={"width": "160px"})],
                     style={"display": "flex", "gap": "8px", "alignItems": "center"}),
            html.Div(id="paired-count"), _grid("paired-grid", pair_columns)])
        compare_columns = ("algorithm", "arena_seed", *NOISE_AXES, "seed", "episode_old", "episode_new",
                           "success_old", "success_new", "ticks_old", "ticks_new")
        compare_tab = html.Div([
            html.Div([html.Label("old: "), dcc.Dropdown(sweeps, 0, id="compare-old", clearable=False,
                                                        style={"width": "260px"}),
                      html.Label(" new: "), dcc.Dropdown(sweeps, len(sweeps) - 1, id="compare-new", clearable=False,
                                                         style={"width": "260px"})],
                     style={"display": "flex", "gap": "8px", "alignItems": "center"}),
            html.Div(id="compare-count"), _grid("compare-grid", compare_columns)])
        replay_tab = html.Div([
            html.Div(id="replay-note", children="Click a row of a table to replay it on MuJoCo C."),
            dcc.Loading(html.Div([self.panel("a"), self.panel("b")], style={"display": "flex", "gap": "12px"}),
                        type="circle")])
        return html.Div([
            html.H2(f"bugjax explore: {', '.join(s.label for s in c.sweeps)}"),
            html.Div(f"this bugjax: code version {version.code_version()}", style={"color": "#666"}),
            dcc.Store(id="selection", data=[]),
            dcc.Tabs(id="tabs", value="overview", children=[
                dcc.Tab(label="Overview", value="overview", children=overview_tab),
                dcc.Tab(label="Episodes", value="episodes", children=episodes_tab),
                dcc.Tab(label="Paired", value="paired", children=paired_tab),
                dcc.Tab(label="Compare", value="compare", children=compare_tab),
                dcc.Tab(label="Replay", value="replay", children=replay_tab, id="replay-tab")]),
        ], style={"fontFamily": "sans-serif", "margin": "12px"})

    @staticmethod
    def panel(p: str):
        return html.Div(id=f"replay-{p}", style={"flex": "1", "minWidth": "0"}, children=[
            html.H4(id=f"replay-{p}-title"),
            html.Div(id=f"replay-{p}-success", style={"fontWeight": "bold"}),
            html.Div(id=f"replay-{p}-warning", style={"color": "#b00", "fontWeight": "bold"}),
            html.Div(id=f"replay-{p}-checks"),
            dcc.Graph(id=f"replay-{p}-graph", figure={}, config={"responsive": True}, style={"height": "560px"}),
            dcc.Slider(id=f"replay-{p}-tick", min=0, max=1, step=1, value=0, marks=None,
                       tooltip={"placement": "bottom"}),
            html.Div([html.A("CSV", id=f"replay-{p}-csv", href="", download=""), " ",
                      html.Button("make MP4", id=f"replay-{p}-mp4-make"), " ",
                      html.A("", id=f"replay-{p}-mp4", href="")]),
        ])

    # ---- callbacks ------------------------------------------------------------------------
    def callbacks(self):
        app, c = self.app, self.catalog
        labels = [s.label for s in c.sweeps]

        @app.callback(Output("success-graph", "figure"), Output("length-graph", "figure"), Input("axis", "value"))
        def _overview(axis):
            return (figures.success_figure(c.success_by(axis), axis, labels),
                    figures.length_figure(c.length_quantiles(axis), axis, labels))

        @app.callback(Output("findings", "children"), Output("findings-poll", "disabled"),
                      Input("findings-poll", "n_intervals"))
        def _findings(_):
            return overview.findings_block(self.findings), self.findings.done

        @app.callback(Output("episodes-grid", "getRowsResponse"), Output("episodes-count", "children"),
                      Input("episodes-grid", "getRowsRequest"))
        def _episodes(request):
            if not request:
                return dash.no_update, dash.no_update
            start, end = int(request.get("startRow", 0)), int(request.get("endRow", PAGE))
            rows, total = c.page(grid_filters(request.get("filterModel")), grid_sort(request.get("sortModel")),
                                 start, end - start)
            ids = [f"{s}:{e}" for s, e in zip(rows["sid"], rows["episode"])]
            return {"rowData": _records(rows[list(COLUMNS)], ids), "rowCount": total}, f"{total:,} episodes match"

        @app.callback(Output("paired-grid", "getRowsResponse"), Output("paired-count", "children"),
                      Input("paired-grid", "getRowsRequest"), Input("paired-a", "value"), Input("paired-b", "value"))
        def _paired(request, a, b):
            request = request or {}
            start, end = int(request.get("startRow", 0)), int(request.get("endRow", PAGE))
            rows, total = c.paired(a, b, grid_filters(request.get("filterModel")), start, end - start)
            rows = rows.assign(sweep=[labels[s] for s in rows["sid"]])
            ids = [f"{s}:{x}:{y}" for s, x, y in zip(rows["sid"], rows["episode_a"], rows["episode_b"])]
            text = f"{total:,} pairs where {a} succeeded and {b} failed on the same arena, noise and seed"
            return {"rowData": _records(rows.drop(columns="sid"), ids), "rowCount": total}, text

        @app.callback(Output("paired-grid", "getRowsRequest"), Input("paired-a", "value"), Input("paired-b", "value"),
                      prevent_initial_call=True)
        def _paired_reset(a, b):
            return {"startRow": 0, "endRow": PAGE}

        @app.callback(Output("compare-grid", "getRowsResponse"), Output("compare-count", "children"),
                      Input("compare-grid", "getRowsRequest"), Input("compare-old", "value"),
                      Input("compare-new", "value"))
        def _compare(request, old, new):
            request = request or {}
            start, end = int(request.get("startRow", 0)), int(request.get("endRow", PAGE))
            if old == new:
                return {"rowData": [], "rowCount": 0}, "choose two different sweeps"
            rows, n = c.compare(old, new, start, end - start)
            ids = [f"{old}:{x}:{new}:{y}" for x, y in zip(rows["episode_old"], rows["episode_new"])]
            text = (f"{n['shared']:,} shared episodes: success changed in {n['success_changed']:,}, ticks in "
                    f"{n['ticks_changed']:,}; {n['only_old']:,} only in {labels[old]}, {n['only_new']:,} only in "
                    f"{labels[new]}")
            return {"rowData": _records(rows, ids), "rowCount": n["success_changed"]}, text

        @app.callback(Output("selection", "data"), Output("tabs", "value"),
                      Input("episodes-grid", "cellClicked"), Input("paired-grid", "cellClicked"),
                      Input("compare-grid", "cellClicked"), prevent_initial_call=True)
        def _select(*_):
            click = dash.ctx.triggered[0]["value"] or {}
            parts = [int(x) for x in str(click.get("rowId", "")).split(":") if x != ""]
            which = dash.ctx.triggered_id
            if which == "episodes-grid" and len(parts) == 2:
                return [parts], "replay"
            if which == "paired-grid" and len(parts) == 3:
                return [[parts[0], parts[1]], [parts[0], parts[2]]], "replay"
            if which == "compare-grid" and len(parts) == 4:
                return [parts[:2], parts[2:]], "replay"
            return dash.no_update, dash.no_update

        for p, slot in (("a", 0), ("b", 1)):
            self.panel_callbacks(p, slot)

    def panel_callbacks(self, p: str, slot: int):
        app, c = self.app, self.catalog

        @app.callback(Output(f"replay-{p}", "style"), Output(f"replay-{p}-title", "children"),
                      Output(f"replay-{p}-success", "children"), Output(f"replay-{p}-warning", "children"),
                      Output(f"replay-{p}-checks", "children"), Output(f"replay-{p}-tick", "max"),
                      Output(f"replay-{p}-tick", "value"), Output(f"replay-{p}-csv", "href"),
                      Input("selection", "data"))
        def _panel(selection):
            hidden = {"display": "none"}
            if len(selection or []) <= slot:
                return hidden, "", "", "", "", 1, 0, ""
            sid, episode = selection[slot]
            try:
                rep = self.replay(sid, episode)
            except BugjaxError as exc:
                return {"flex": "1"}, f"episode {episode}", "", f"cannot replay: {exc}", "", 1, 0, ""
            row = rep.row
            n = len(rep.trajectory)
            title = (f"{c.sweeps[sid].label} episode {episode}: {row['algorithm']}, arena {row['arena_seed']}, "
                     f"seed {row['seed']}")
            label = "success" if rep.outcome.summary["success"] else "failed"
            checks = html.Table([html.Tr([html.Th(h) for h in ("", "table", "replay")])] + [
                html.Tr([html.Td(m), html.Td(f"{a}"), html.Td(f"{b}")], style={} if ok else {"color": "#b00"})
                for m, a, b, ok in rep.checks])
            return ({"flex": "1", "minWidth": "0"}, title, label, rep.warning, checks, max(n - 1, 1), n - 1,
                    self.link(sid, rep.folder / "trajectory.csv"))

        @app.callback(Output(f"replay-{p}-graph", "figure"), Input(f"replay-{p}-tick", "value"),
                      State("selection", "data"))
        def _figure(tick, selection):
            if len(selection or []) <= slot:
                return {}
            key = tuple(int(x) for x in selection[slot])
            rep = self.replays.get(key)
            if rep is None:
                return dash.no_update
            title = f"{rep.row['algorithm']} ({'success' if rep.outcome.summary['success'] else 'failed'})"
            return figures.replay_figure(rep.arena, rep.outcome.records, tick, title)

        @app.callback(Output(f"replay-{p}-mp4", "href"), Output(f"replay-{p}-mp4", "children"),
                      Input(f"replay-{p}-mp4-make", "n_clicks"), State("selection", "data"),
                      prevent_initial_call=True)
        def _mp4(_, selection):
            if len(selection or []) <= slot:
                return "", ""
            sid, episode = selection[slot]
            try:
                path = replay.video(self.replay(sid, episode))
            except (BugjaxError, RuntimeError) as exc:
                return "", f"no MP4: {exc}"
            return self.link(sid, path), "MP4"
