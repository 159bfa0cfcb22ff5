"""The explorer's server response times on a large table.

    python experiments/lab/explore_speed.py experiments/results/study_h100/sweeps/fig11_odometry \
        --copies 100 --out /tmp/explore_600k

Replicates a real sweep's rows ``--copies`` times into a new sweep folder (each copy's episode
seeds shifted by 10,000 x copy, one Parquet chunk per copy, written through ``sweep.storage``), so
6,000 fig11 rows become 600,000. Then times, through the page's own HTTP endpoint (Dash's
``/_dash-update-component``, Flask's test client: the server side without a network), the
requests the page sends: the episode grid's first block, a filtered and sorted block deep in the
table, the overview's success and length figures, the paired view and its next page; and the
catalog's start. Prints each request's median of ``--repeats`` runs (ms).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

from bugjax._src.explore.app import Explorer
from bugjax._src.explore.query import Catalog
from bugjax._src.sweep import storage


def replicate(source: Path, out: Path, copies: int) -> Path:
    df = storage.read_episodes(source)
    manifest = storage.read_manifest(source)
    n = len(df)
    storage.create(out, {**manifest, "n_episodes": n * copies, "n_chunks": copies, "chunk_size": n})
    columns = {f.name: df[f.name].to_numpy() for f in storage.SCHEMA}
    info = {"config_hash": manifest["config_hash"], "code_version": str(df["code_version"].iloc[0])}
    for k in range(copies):
        part = dict(columns, episode=columns["episode"] + k * n, seed=columns["seed"] + 10_000 * k,
                    chunk=np.full(n, k, np.int32))
        storage.write_chunk(out, k, part, info)
    return out


def _call(client, output: str, outputs: list, inputs: list) -> float:
    body = {"output": output, "outputs": outputs, "inputs": inputs, "changedPropIds": [f"{i['id']}.{i['property']}"
                                                                                       for i in inputs[:1]],
            "state": []}
    t = time.perf_counter()
    r = client.post("/_dash-update-component", data=json.dumps(body), content_type="application/json")
    dt = time.perf_counter() - t
    assert r.status_code == 200, r.data[:500]
    return dt


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("source", type=Path)
    ap.add_argument("--copies", type=int, default=100)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    if not (args.out / storage.MANIFEST).exists():
        replicate(args.source, args.out, args.copies)
    t = time.perf_counter()
    catalog = Catalog.open([args.out], allow_other_versions=True)
    start = time.perf_counter() - t
    rows = catalog.count()
    client = Explorer(catalog).app.server.test_client()
    grid = {"id": "episodes-grid", "property": "getRowsRequest"}
    filtered = {"filterModel": {"algorithm": {"filterType": "text", "type": "equals", "filter": "bug2"},
                                "odometry_sigma": {"filterType": "number", "type": "greaterThan", "filter": 0.05},
                                "success": {"filterType": "text", "type": "contains", "filter": "false"}},
                "sortModel": [{"colId": "path_length", "sort": "desc"}], "startRow": 5000, "endRow": 5100}
    episodes_out = "..episodes-grid.getRowsResponse...episodes-count.children.."
    episodes_outs = [{"id": "episodes-grid", "property": "getRowsResponse"},
                     {"id": "episodes-count", "property": "children"}]
    paired_out = "..paired-grid.getRowsResponse...paired-count.children.."
    paired_outs = [{"id": "paired-grid", "property": "getRowsResponse"}, {"id": "paired-count", "property": "children"}]
    requests = {
        "episodes: first block of 100": (episodes_out, episodes_outs, [{**grid, "value": {"startRow": 0, "endRow": 100}}]),
        "episodes: 3 filters + sort, rows 5000-5100": (episodes_out, episodes_outs, [{**grid, "value": filtered}]),
        "overview: success + ECDF figures": (
            "..success-graph.figure...length-graph.figure..",
            [{"id": "success-graph", "property": "figure"}, {"id": "length-graph", "property": "figure"}],
            [{"id": "axis", "property": "value", "value": "odometry_sigma"}]),
        "paired alg1/bug2: first block": (paired_out, paired_outs, [
            {"id": "paired-grid", "property": "getRowsRequest", "value": {"startRow": 0, "endRow": 100}},
            {"id": "paired-a", "property": "value", "value": "alg1"},
            {"id": "paired-b", "property": "value", "value": "bug2"}]),
        "paired alg1/bug2: rows 1000-1100": (paired_out, paired_outs, [
            {"id": "paired-grid", "property": "getRowsRequest", "value": {"startRow": 1000, "endRow": 1100}},
            {"id": "paired-a", "property": "value", "value": "alg1"},
            {"id": "paired-b", "property": "value", "value": "bug2"}]),
    }
    print(f"{rows:,} rows in {len(catalog.sweeps[0].files)} chunks; catalog start (read into DuckDB) {start:.2f} s")
    for name, (output, outputs, inputs) in requests.items():
        times = [_call(client, output, outputs, inputs) for _ in range(args.repeats)]
        print(f"{name:<45} median {1000 * statistics.median(times):7.1f} ms  (min {1000 * min(times):.1f})")


if __name__ == "__main__":
    main()
