"""The explorer's query layer: the episode tables of one or more sweeps in DuckDB.

Every filter, sort, count and aggregate runs here, on the server, so a page of results or an
aggregate is what goes to the browser, never the whole table (600,000 rows stay responsive).
The chunks of each sweep (``DIR/episodes.parquet/part-*.parquet``) are read once into an in-memory
DuckDB table ``episodes`` with a ``sid`` column (the sweep's position in :attr:`Catalog.sweeps`;
``sweep`` is its config name);
the long ``control`` JSON stays on disk and is read for one row at a time (:meth:`Catalog.row`).
Columns missing from older tables read as the defaults ``storage.read_episodes`` gives them.

Filters are ``(column, op, value)`` triples (:data:`OPS`); columns are checked against the table
and values are bound as parameters, so nothing a page sends becomes SQL text.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import duckdb
import numpy as np
import pandas as pd
import pyarrow as pa
from statsmodels.stats.proportion import proportion_confint

from bugjax._src.errors import BugjaxError, lookup
from bugjax._src.report.build import find_sweeps
from bugjax._src.sweep import storage, version
from bugjax._src.sweep.config import DEFAULT_FP_MODEL, NOISE_AXES, SENSOR_AXES, WHEEL_AXES

OPS = {"=": "= ?", "!=": "<> ?", "<": "< ?", "<=": "<= ?", ">": "> ?", ">=": ">= ?", "between": "BETWEEN ? AND ?",
       "blank": "IS NULL", "not_blank": "IS NOT NULL"}
TEXT_OPS = {"contains": "%{}%", "not_contains": "%{}%", "starts": "{}%", "ends": "%{}"}  # LIKE patterns
# AG Grid's filter types (its column filters' ``type``) in the terms of OPS and TEXT_OPS.
GRID_OPS = {"equals": "=", "notEqual": "!=", "lessThan": "<", "lessThanOrEqual": "<=", "greaterThan": ">",
            "greaterThanOrEqual": ">=", "inRange": "between", "blank": "blank", "notBlank": "not_blank",
            "contains": "contains", "notContains": "not_contains", "startsWith": "starts", "endsWith": "ends"}
# The columns a noise point is made of: two episodes with equal values ran with the same noise.
NOISE_KEY = ("odometry_model", "fp_model", *NOISE_AXES, "robot", *WHEEL_AXES, *SENSOR_AXES)
# An episode of one sweep is the same episode of another when these agree (arena by seed or file).
EPISODE_KEY = ("arena_seed", "arena_file", "algorithm", "params", *NOISE_KEY, "seed")
# Axes a sweep can vary, in the order the overview offers them.
AXES = (*NOISE_AXES, *SENSOR_AXES, *WHEEL_AXES, "odometry_model", "fp_model", "params")
DEFAULTS = {"fp_model": DEFAULT_FP_MODEL, "code_version": version.UNVERSIONED, "stopped": False,
            **storage.DEFAULTED}
HIDDEN = ("control", "package_version", "config_hash")  # on disk only (Catalog.row reads them)
LENGTH_QUANTILES = tuple(np.linspace(0.0, 1.0, 51))  # the ECDF is drawn through these quantiles
MAX_PAGE = 1000


@dataclasses.dataclass
class Sweep:
    """One sweep folder: its manifest, the code versions of its chunks and its chunk files."""

    folder: Path
    manifest: dict
    versions: list[str]
    files: list[Path]
    label: str = ""

    @property
    def name(self) -> str:
        return self.manifest["name"]


def open_sweeps(folders, allow_other_versions: bool = False) -> list[Sweep]:
    """The sweeps in ``folders`` (each a sweep, or a folder of sweeps); a folder without one, an
    unreadable manifest or chunk, and (unless ``allow_other_versions``) chunks of another code
    version than this bugjax's are one-line BugjaxErrors."""
    sweeps, seen = [], set()
    for folder in folders:
        for root in find_sweeps(Path(folder)):
            if root.resolve() in seen:
                continue
            seen.add(root.resolve())
            manifest = storage.read_manifest(root)
            infos = storage.chunk_info(root)  # validates every chunk's metadata
            files = sorted((root / storage.EPISODES).glob("part-*.parquet"))
            if not files:
                raise BugjaxError(f"{root}: no episode results yet; run `bugjax sweep CONFIG --out {root}`")
            found = sorted({i.get("code_version", version.UNVERSIONED) for i in infos})
            ours = version.code_version()
            if found != [ours] and not allow_other_versions:
                raise BugjaxError(f"{root} holds episodes of code version {', '.join(found)}, this bugjax is "
                                  f"{ours}, so its replays may differ from the table; rerun the sweep, or pass "
                                  "--allow-other-versions to open it anyway")
            sweeps.append(Sweep(root, manifest, found, files))
    names = [s.name for s in sweeps]
    for i, s in enumerate(sweeps):
        s.label = s.name if names.count(s.name) == 1 else f"{s.name} #{names[:i + 1].count(s.name)}"
    return sweeps


def _select(con, files: list[Path], index: int) -> str:
    """The SELECT of one sweep's chunks in the table's column order, defaults for absent columns."""
    listing = "[" + ", ".join("'" + str(f).replace("'", "''") + "'" for f in files) + "]"
    source = f"read_parquet({listing}, union_by_name = true)"
    present = {r[0] for r in con.execute(f"DESCRIBE SELECT * FROM {source}").fetchall()}
    parts = [f"{index}::INTEGER AS sid"]
    for field in storage.SCHEMA:
        if field.name in HIDDEN:
            continue
        kind = _sql_type(field.type)
        default = DEFAULTS.get(field.name)
        literal = _literal(default)
        if field.name in present:
            parts.append(f"COALESCE({field.name}, {literal})::{kind} AS {field.name}" if default is not None
                         else f"{field.name}::{kind} AS {field.name}")
        else:
            parts.append(f"{literal}::{kind} AS {field.name}")
    return f"SELECT {', '.join(parts)} FROM {source}"


def _literal(value) -> str:
    """A default value as SQL text (NaN and infinities through a cast from text)."""
    if value is None:
        return "NULL"
    if isinstance(value, bool):
        return "TRUE" if value else "FALSE"
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    return f"CAST('{float(value)!r}' AS DOUBLE)" if isinstance(value, float) else str(int(value))


def _sql_type(t: pa.DataType) -> str:
    if pa.types.is_boolean(t):
        return "BOOLEAN"
    if pa.types.is_integer(t):
        return "BIGINT"
    if pa.types.is_floating(t):
        return "DOUBLE"
    return "VARCHAR"


class Catalog:
    """The sweeps an explorer serves, queryable in DuckDB (module docstring)."""

    def __init__(self, sweeps: list[Sweep]):
        self.sweeps = sweeps
        self.con = duckdb.connect(":memory:")
        selects = [_select(self.con, s.files, i) for i, s in enumerate(sweeps)]
        self.con.execute("CREATE TABLE episodes AS " + " UNION ALL BY NAME ".join(selects))
        described = self.con.execute("DESCRIBE episodes").fetchall()
        self.columns = [r[0] for r in described]
        self.types = {r[0]: r[1] for r in described}

    @classmethod
    def open(cls, folders, allow_other_versions: bool = False) -> "Catalog":
        return cls(open_sweeps(folders, allow_other_versions))

    def _query(self, sql: str, params=()) -> pd.DataFrame:
        # a cursor per query: the web server answers requests in threads
        return self.con.cursor().execute(sql, list(params)).df()

    def _column(self, name: str) -> str:
        return lookup({c: c for c in self.columns}, name, "episode column")

    def _clause(self, column: str, op: str, value) -> tuple[str, list]:
        col = self._column(column)
        if op in TEXT_OPS:  # text matching on the value as written (numbers and booleans too)
            neg = "NOT " if op == "not_contains" else ""
            pattern = TEXT_OPS[op].format(str(value).replace("\\", "\\\\").replace("%", "\\%").replace("_", "\\_"))
            return f"CAST({col} AS VARCHAR) {neg}ILIKE ? ESCAPE '\\'", [pattern]
        sql = lookup(OPS, op, "filter operator")
        if op == "between":
            lo, hi = value
            return f"{col} BETWEEN ? AND ?", [lo, hi]
        if "?" not in sql:
            return f"{col} {sql}", []
        if self.types.get(col) == "BOOLEAN" and isinstance(value, str):
            value = {"true": True, "false": False}.get(value.strip().lower(), value)
        return f"{col} {sql}", [value]

    def where(self, filters=()) -> tuple[str, list]:
        """SQL ``WHERE`` text and its parameters for ``filters``: ``(column, op, value)`` triples
        (:data:`OPS`, :data:`TEXT_OPS`), all of which must hold; an item ``("or", [triples])``
        holds when any of its triples does."""
        clauses, params = [], []
        for item in filters:
            if item[0] == "or":
                parts = [self._clause(*t) for t in item[1]]
                clauses.append("(" + " OR ".join(c for c, _ in parts) + ")")
                params += [p for _, ps in parts for p in ps]
            else:
                clause, ps = self._clause(*item)
                clauses.append(clause)
                params += ps
        return (" WHERE " + " AND ".join(clauses)) if clauses else "", params

    def count(self, filters=()) -> int:
        where, params = self.where(filters)
        return int(self.con.cursor().execute(f"SELECT count(*) FROM episodes{where}", params).fetchone()[0])

    def page(self, filters=(), sort=(), offset: int = 0, limit: int = 50) -> tuple[pd.DataFrame, int]:
        """One page of the filtered, sorted episodes and the number of matching rows."""
        where, params = self.where(filters)
        order = [f"{self._column(c)} {'ASC' if asc else 'DESC'} NULLS LAST" for c, asc in sort]
        order += ["sid", "episode"]  # a stable order for paging
        limit, offset = int(min(max(limit, 1), MAX_PAGE)), int(max(offset, 0))
        rows = self._query(f"SELECT * FROM episodes{where} ORDER BY {', '.join(order)} LIMIT {limit} OFFSET {offset}",
                           params)
        return rows, self.count(filters)

    def axes(self, sweep: int | None = None) -> list[str]:
        """The axes (:data:`AXES`) that take more than one value (in ``sweep``, or anywhere)."""
        where = "" if sweep is None else f" WHERE sid = {int(sweep)}"
        counts = self._query("SELECT " + ", ".join(f"count(DISTINCT {a}) AS {a}" for a in AXES)
                             + f" FROM episodes{where}")
        return [a for a in AXES if int(counts[a].iloc[0]) > 1]

    def algorithms(self) -> list[str]:
        return self._query("SELECT DISTINCT algorithm FROM episodes ORDER BY algorithm")["algorithm"].tolist()

    def counts(self) -> pd.DataFrame:
        """Episodes and successes per sweep and algorithm."""
        return self._query("SELECT sid, algorithm, count(*) AS episodes, sum(success::INT) AS successes "
                           "FROM episodes GROUP BY sid, algorithm ORDER BY sid, algorithm")

    def success_by(self, axis: str, filters=()) -> pd.DataFrame:
        """Success per (sweep, algorithm, ``axis`` value) with a 95 % Wilson interval."""
        axis = self._column(axis)
        where, params = self.where(filters)
        df = self._query(f"SELECT sid, algorithm, {axis} AS level, count(*) AS n, sum(success::INT) AS k "
                         f"FROM episodes{where} GROUP BY ALL ORDER BY sid, algorithm, level", params)
        lo, hi = proportion_confint(df["k"].to_numpy(), df["n"].to_numpy(), alpha=0.05, method="wilson")
        return df.assign(rate=df["k"] / df["n"], lo=lo, hi=hi)

    def length_quantiles(self, axis: str, filters=()) -> pd.DataFrame:
        """Quantiles (:data:`LENGTH_QUANTILES`) of the normalised length per (sweep, algorithm,
        ``axis`` value): the ECDF of each group, computed here rather than sent row by row."""
        axis = self._column(axis)
        where, params = self.where([*filters, ("normalised_length", ">=", 0.0)])
        qs = "[" + ", ".join(f"{q:.4f}" for q in LENGTH_QUANTILES) + "]"
        df = self._query(f"SELECT sid, algorithm, {axis} AS level, count(*) AS n, "
                         f"quantile_cont(normalised_length, {qs}) AS q FROM episodes{where} "
                         "GROUP BY ALL ORDER BY sid, algorithm, level", params)
        return df

    def paired(self, a: str, b: str, filters=(), offset: int = 0, limit: int = 50,
               sweep: int | None = None) -> tuple[pd.DataFrame, int]:
        """Episodes where algorithm ``a`` succeeded and ``b`` failed on the same sweep, arena,
        noise and seed (``filters`` apply to ``a``'s rows), one page and the number of pairs."""
        where, params = self.where(filters)
        keys = " AND ".join(f"x.{c} IS NOT DISTINCT FROM y.{c}" for c in ("sid", "arena_index", *NOISE_KEY, "seed"))
        scope = "" if sweep is None else f" AND x.sid = {int(sweep)}"
        body = (f"FROM (SELECT * FROM episodes{where}) x JOIN episodes y ON {keys} "
                f"WHERE x.algorithm = ? AND y.algorithm = ? AND x.success AND NOT y.success{scope}")
        params = [*params, a, b]
        total = int(self.con.cursor().execute(f"SELECT count(*) {body}", params).fetchone()[0])
        limit, offset = int(min(max(limit, 1), MAX_PAGE)), int(max(offset, 0))
        cols = ", ".join(["x.sid", "x.arena_index", "x.arena_seed", *(f"x.{c}" for c in NOISE_AXES), "x.seed",
                          "x.episode AS episode_a", "y.episode AS episode_b",
                          "x.time_to_goal AS time_a", "y.final_distance AS final_distance_b",
                          "x.path_length AS length_a", "y.path_length AS length_b",
                          "x.hit_count AS hits_a", "y.hit_count AS hits_b"])
        rows = self._query(f"SELECT {cols} {body} ORDER BY x.sid, x.episode LIMIT {limit} OFFSET {offset}", params)
        return rows, total

    def compare(self, old: int, new: int, offset: int = 0, limit: int = 50) -> tuple[pd.DataFrame, dict]:
        """The episodes that sweeps ``old`` and ``new`` share (:data:`EPISODE_KEY`) whose success
        changed, one page, and counts: shared, changed success, changed ticks, only in one."""
        keys = " AND ".join(f"x.{c} IS NOT DISTINCT FROM y.{c}" for c in EPISODE_KEY)
        join = f"FROM episodes x JOIN episodes y ON {keys} WHERE x.sid = {int(old)} AND y.sid = {int(new)}"
        stats = self.con.cursor().execute(
            f"SELECT count(*), count(*) FILTER (x.success <> y.success), count(*) FILTER (x.ticks <> y.ticks) {join}"
        ).fetchone()
        sizes = dict(self.con.cursor().execute(
            f"SELECT sid, count(*) FROM episodes WHERE sid IN ({int(old)}, {int(new)}) GROUP BY sid").fetchall())
        counts = {"shared": int(stats[0]), "success_changed": int(stats[1]), "ticks_changed": int(stats[2]),
                  "only_old": int(sizes.get(int(old), 0) - stats[0]), "only_new": int(sizes.get(int(new), 0) - stats[0])}
        limit, offset = int(min(max(limit, 1), MAX_PAGE)), int(max(offset, 0))
        cols = ", ".join(["x.algorithm", "x.arena_seed", *(f"x.{c}" for c in NOISE_AXES), "x.seed",
                          "x.episode AS episode_old", "y.episode AS episode_new",
                          "x.success AS success_old", "y.success AS success_new",
                          "x.ticks AS ticks_old", "y.ticks AS ticks_new"])
        rows = self._query(f"SELECT {cols} {join} AND x.success <> y.success ORDER BY x.episode "
                           f"LIMIT {limit} OFFSET {offset}")
        return rows, counts

    def row(self, sweep: int, episode: int) -> dict:
        """Every column of one episode (the ``control`` JSON too, read from its chunk)."""
        if not 0 <= int(sweep) < len(self.sweeps):
            raise BugjaxError(f"no sweep {sweep}; this explorer serves {len(self.sweeps)}")
        found = self._query("SELECT * FROM episodes WHERE sid = ? AND episode = ?", [int(sweep), int(episode)])
        if found.empty:
            raise BugjaxError(f"sweep {self.sweeps[sweep].label} has no episode {episode}")
        row = found.iloc[0].to_dict()
        s = self.sweeps[sweep]
        listing = [str(f) for f in s.files]
        extra = self.con.cursor().execute(
            "SELECT * FROM read_parquet(?, union_by_name = true) WHERE episode = ?", [listing, int(episode)]).df()
        for column in HIDDEN:
            row[column] = extra[column].iloc[0] if column in extra and len(extra) else ""
        if not row["control"]:  # tables from before the column: the manifest's values
            row["control"] = json.dumps(s.manifest.get("control", {}))
        return {k: (v.item() if isinstance(v, np.generic) else v) for k, v in row.items()}


def grid_filters(model: dict | None) -> list:
    """Query filters from an AG Grid filter model (``{column: {type, filter, filterTo}}``, or
    ``{operator, conditions}`` for two conditions on one column)."""
    out = []
    for column, f in (model or {}).items():
        conditions = f.get("conditions") if isinstance(f, dict) else None
        if conditions:
            triples = [_grid_condition(column, c) for c in conditions]
            out += triples if f.get("operator", "AND").upper() == "AND" else [("or", triples)]
        elif isinstance(f, dict):
            out.append(_grid_condition(column, f))
    return out


def _grid_condition(column: str, f: dict) -> tuple:
    op = lookup(GRID_OPS, f.get("type", "contains"), "table filter")
    if op == "between":
        return column, op, (f.get("filter"), f.get("filterTo"))
    return column, op, f.get("filter")


def grid_sort(model) -> list:
    """Query sort keys from an AG Grid sort model (``[{colId, sort}]``)."""
    return [(m["colId"], m.get("sort", "asc") == "asc") for m in (model or [])]
