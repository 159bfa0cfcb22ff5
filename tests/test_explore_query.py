"""The explorer's query layer on hand-made episode tables whose answers are known: filters (the
page's AG Grid models too), sorting and paging, the paired view, the sweep comparison, success
intervals, the code-version check and the served files. No episode is simulated."""

from __future__ import annotations

import json

import numpy as np
import pytest

from bugjax._src.errors import BugjaxError
from bugjax._src.explore.query import Catalog, grid_filters, grid_sort, open_sweeps
from bugjax._src.sweep import storage, version

# 2 arenas x 2 algorithms x 2 odometry levels x 2 seeds, episode numbers in the sweep's order.
# alg1 succeeds where arena + seed is even; bug2 only in arena 0.
ROWS = [(a, alg, s, seed) for a in (0, 1) for alg in ("alg1", "bug2") for s in (0.0, 0.1) for seed in (0, 1)]


def _success(a, alg, seed) -> bool:
    return (a + seed) % 2 == 0 if alg == "alg1" else a == 0


def _write(folder, flip=(), code_version=None, name="hand"):
    n = len(ROWS)
    success = np.array([_success(a, alg, seed) != (e in flip) for e, (a, alg, _, seed) in enumerate(ROWS)])
    cols = {
        "config_hash": np.full(n, "c0ffee", object), "code_version": np.full(n, code_version or version.code_version(),
                                                                              object),
        "control": np.full(n, "{}", object), "package_version": np.full(n, "0", object),
        "sweep": np.full(n, name, object), "backend": np.full(n, "mujoco", object), "chunk": np.zeros(n, np.int32),
        "episode": np.arange(n), "arena_index": np.array([r[0] for r in ROWS], np.int32),
        "arena_seed": np.array([10 + r[0] for r in ROWS]), "arena_file": np.full(n, "", object),
        "algorithm": np.array([r[1] for r in ROWS], object), "odometry_model": np.full(n, "heading", object),
        "fp_model": np.full(n, "tick", object), "odometry_sigma": np.array([r[2] for r in ROWS]),
        "p_fp": np.zeros(n), "p_fn": np.zeros(n), "distance_sigma": np.zeros(n), "robot": np.full(n, "planar", object),
        "seed": np.array([r[3] for r in ROWS]), "success": success,
        "time_to_goal": np.where(success, 10.0 + np.arange(n), np.nan), "path_length": 5.0 + np.arange(n),
        "optimal_length": np.full(n, 5.0), "normalised_length": (5.0 + np.arange(n)) / 5.0,
        "hit_count": (np.arange(n) % 3).astype(np.int32), "collision_count": np.zeros(n, np.int32),
        "final_distance": np.where(success, 0.9, 3.0), "unstable": np.zeros(n, bool),
        "ticks": np.where(success, 100 + np.arange(n), 400).astype(np.int32), "overflow": np.zeros(n, bool),
        "stopped": np.zeros(n, bool),
    }
    folder.mkdir(parents=True)
    storage.write_json(folder / storage.MANIFEST, {"format": storage.FORMAT, "name": name, "config_hash": "c0ffee",
                                                   "n_episodes": n, "code_version": cols["code_version"][0],
                                                   "config": {"arenas": [{"seed": 10}, {"seed": 11}]}})
    (folder / storage.EPISODES).mkdir()
    half = n // 2  # two chunks
    for i, part in enumerate((slice(0, half), slice(half, n))):
        storage.write_chunk(folder, i, {k: v[part] for k, v in cols.items()},
                            {"config_hash": "c0ffee", "code_version": cols["code_version"][0]})
    return folder


@pytest.fixture(scope="module")
def catalog(tmp_path_factory):
    root = tmp_path_factory.mktemp("explore_query")
    return Catalog.open([_write(root / "old"), _write(root / "new", flip=(3, 4))])


def test_filters_count_known_rows(catalog):
    assert catalog.count() == 2 * len(ROWS)
    one = [("sid", "=", 0)]
    assert catalog.count([*one, ("algorithm", "=", "alg1")]) == 8
    assert catalog.count([*one, ("success", "=", "true")]) == 4 + 4  # alg1 half of 8, bug2 arena 0's 4
    assert catalog.count([*one, ("algorithm", "contains", "UG")]) == 8  # case-insensitive text match
    assert catalog.count([*one, ("algorithm", "contains", "%")]) == 0  # LIKE wildcards are literal
    assert catalog.count([*one, ("time_to_goal", "blank", None)]) == 8
    assert catalog.count([*one, ("episode", "between", (2, 5))]) == 4
    assert catalog.count([*one, ("or", [("episode", "<", 2), ("episode", ">=", 14)])]) == 4
    with pytest.raises(BugjaxError, match="algoritm"):
        catalog.count([("algoritm", "=", "alg1")])
    with pytest.raises(BugjaxError, match="filter operator"):
        catalog.count([("episode", "like", 1)])


def test_grid_models_translate():
    model = {"algorithm": {"filterType": "text", "type": "equals", "filter": "bug2"},
             "odometry_sigma": {"filterType": "number", "operator": "OR",
                                "conditions": [{"type": "equals", "filter": 0}, {"type": "greaterThan", "filter": 0.05}]},
             "episode": {"filterType": "number", "type": "inRange", "filter": 1, "filterTo": 4}}
    assert grid_filters(model) == [("algorithm", "=", "bug2"),
                                   ("or", [("odometry_sigma", "=", 0), ("odometry_sigma", ">", 0.05)]),
                                   ("episode", "between", (1, 4))]
    assert grid_sort([{"colId": "ticks", "sort": "desc"}]) == [("ticks", False)]
    with pytest.raises(BugjaxError, match="table filter"):
        grid_filters({"episode": {"type": "fuzzy", "filter": 1}})


def test_sort_and_page(catalog):
    rows, total = catalog.page([("sid", "=", 0), ("success", "=", True)], [("ticks", False)], offset=1, limit=3)
    assert total == 8
    successes = [e for e, (a, alg, _, seed) in enumerate(ROWS) if _success(a, alg, seed)]
    assert rows["episode"].tolist() == sorted(successes, reverse=True)[1:4]  # ticks grow with the episode
    assert catalog.page(offset=30, limit=5)[0]["episode"].tolist() == [14, 15]  # the last page of 32 rows


def test_paired_view(catalog):
    rows, total = catalog.paired("alg1", "bug2", [("sid", "=", 0)])
    # alg1 succeeds and bug2 fails only in arena 1 with seed 1, at both odometry levels
    assert total == 2
    assert rows["arena_index"].tolist() == [1, 1] and rows["seed"].tolist() == [1, 1]
    assert rows["episode_a"].tolist() == [9, 11] and rows["episode_b"].tolist() == [13, 15]
    assert catalog.paired("bug2", "alg1", [("sid", "=", 0)])[1] == 2  # arena 0, seed 1
    assert catalog.paired("alg1", "bug2", [("odometry_sigma", "=", 0.1), ("sid", "=", 0)])[0]["episode_a"].tolist() == [11]


def test_compare_sweeps(catalog):
    rows, counts = catalog.compare(0, 1)
    assert counts == {"shared": 16, "success_changed": 2, "ticks_changed": 2, "only_old": 0, "only_new": 0}
    assert rows["episode_old"].tolist() == [3, 4] and rows["episode_new"].tolist() == [3, 4]
    assert rows["success_old"].tolist() == [False, True] and rows["success_new"].tolist() == [True, False]


def test_success_intervals(catalog):
    df = catalog.success_by("odometry_sigma", [("sid", "=", 0)])
    alg1 = df[df["algorithm"] == "alg1"]
    assert alg1["n"].tolist() == [4, 4] and alg1["k"].tolist() == [2, 2]
    # Wilson 95 % interval of 2 of 4 (statsmodels): 0.15 .. 0.85
    assert np.allclose(alg1[["lo", "hi"]].to_numpy(), [[0.1500, 0.8500]] * 2, atol=1e-4)
    assert catalog.axes() == ["odometry_sigma"]


def test_row_reads_control_from_disk(catalog):
    row = catalog.row(1, 4)
    assert (row["algorithm"], row["arena_seed"], row["success"]) == ("bug2", 10, False)
    assert json.loads(row["control"]) == {}
    with pytest.raises(BugjaxError, match="no episode 99"):
        catalog.row(0, 99)


def test_other_code_version_refused_unless_allowed(tmp_path):
    folder = _write(tmp_path / "stale", code_version="0123456789abcdef")
    with pytest.raises(BugjaxError, match="--allow-other-versions"):
        open_sweeps([folder])
    assert open_sweeps([folder], allow_other_versions=True)[0].versions == ["0123456789abcdef"]


def test_served_files_stay_inside_the_sweep(catalog, tmp_path):
    from bugjax._src.explore.app import Explorer

    ex = Explorer(catalog)
    root = catalog.sweeps[0].folder
    secret = root.parent / "secret.txt"
    secret.write_text("not served")
    (root / "link.txt").symlink_to(secret)
    client = ex.app.server.test_client()
    assert client.get("/files/0/manifest.json").status_code == 200
    for path in ("/files/0/../secret.txt", "/files/0/%2e%2e/secret.txt", "/files/0/link.txt", "/files/7/manifest.json",
                 "/files/0/..%2fsecret.txt"):
        response = client.get(path)
        assert b"not served" not in response.data, path
    assert client.get("/files/0/link.txt").status_code == 404
    assert ex.resolve(0, "../secret.txt") is None and ex.resolve(0, str(secret)) is None


def test_html_export_is_one_self_contained_file(catalog, tmp_path):
    from bugjax._src.explore import export

    path = export.write(catalog, tmp_path / "overview.html")
    text = path.read_text()
    assert text.count("<h2>") == 3 and "hand #2" in text and "c0ffee" in text  # sweeps, figures, findings
    assert text.count("Success against odometry_sigma") == 1 and "Normalised path length" in text
    assert "<script src=" not in text and text.count("plotly.js v") >= 1  # plotly.js inlined, nothing fetched
    with pytest.raises(BugjaxError, match="exists"):
        export.write(catalog, path)
    assert path.read_text() == text


def test_replay_settings_come_from_the_row_and_manifest():
    from bugjax._src.explore import replay

    manifest = {"name": "m", "config": {"arenas": [{"seed": 3, "size": 8.0}], "spec": {},
                                        "time_limit": {"per_metre": 0.001, "min": 20.0, "max": 300.0}}}
    noise = {"odometry_model": "heading", "fp_model": "tick", "odometry_sigma": 0.05, "p_fp": 0.0, "p_fn": 0.2,
             "distance_sigma": 0.0, "robot": "planar", "wheel_radius_mismatch": 0.0, "wheel_base_error": 0.0,
             "encoder_ticks": 0.0, "calibration_sigma": 0.0, "floor_friction": 1.0, "range_sigma": 0.0,
             "range_dropout": 0.0, "range_spurious": 0.0, "nlos_bias": 0.0, "nlos_sigma": 0.0, "alias_scale": 0.1}
    row = {**noise, "episode": 7, "arena_index": 0, "arena_seed": 3, "algorithm": "alg2", "seed": 11, "params": "{}",
           "control": json.dumps({"wall_side": 1, "d_ref": 0.5, "front_far": "inf", "a_field_since_removed": 1.0})}
    s = replay.settings(manifest, row)
    assert (s.arena_ref.seed, s.arena_ref.size, s.seed, s.algorithm) == (3, 8.0, 11, "alg2")
    assert s.ticks == 200  # the 20 s floor of the scaling limit: 0.001 s per metre is below it
    assert (s.control.wall_side, s.control.d_ref, s.control.front_far) == (1, 0.5, float("inf"))
    assert (s.noise.odometry_sigma, s.noise.p_fn, s.noise.encoder_ticks) == (0.05, 0.2, 0)
    with pytest.raises(BugjaxError, match="arena index 4"):
        replay.settings(manifest, {**row, "arena_index": 4})
    with pytest.raises(BugjaxError, match="plug-in"):
        replay.settings({**manifest, "config": {**manifest["config"], "user_algorithms": [{"name": "x"}]}}, row)
    ok = replay.check(row | {"success": True, "ticks": 90, "path_length": 12.0},
                      {"success": True, "ticks": 90, "path_length": 12.0004})
    assert all(agree for *_, agree in ok)
    bad = replay.check(row | {"success": True, "ticks": 90, "path_length": 12.0},
                       {"success": False, "ticks": 200, "path_length": 12.0})
    assert [agree for *_, agree in bad] == [False, False, True]
    text = replay.warning(row | {"code_version": "old", "backend": "mjx"}, bad)
    assert "success True in the table, False replayed" in text and "code version old" in text and "MJX" in text


class _Server:
    """What ``server.serve`` needs of a bound Werkzeug server, returning at once."""

    server_port = 8050

    def serve_forever(self):
        self.served = True

    def server_close(self):
        pass


def test_only_a_non_local_host_is_warned(capsys):
    from bugjax._src.cli import build_parser
    from bugjax._src.explore import server

    args = build_parser(["explore", "x"]).parse_args(["explore", "x"])
    assert (args.host, args.port) == ("127.0.0.1", 8050)
    for host, warned in (("127.0.0.1", False), ("0.0.0.0", True)):
        s = _Server()
        server.serve(s, host, open_browser=False)
        err = capsys.readouterr().err
        assert s.served and ("can be reached from other machines" in err) == warned
        assert "http://127.0.0.1:8050/" in err
