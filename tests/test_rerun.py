"""Rerun recordings of one episode, read back with rerun's own RRD reader: the logged poses,
estimate, rays, mode and events at their ticks equal the episode's trajectory and transitions."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pyarrow as pa
import pytest

from bugjax._src import metrics, robot
from bugjax._src.api import run_episode
from bugjax._src.cli import main
from bugjax._src.control import state as S
from bugjax._src.episode import rerun_log
from bugjax._src.episode import transitions as T
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep.config import NoisePoint
from envgen.arena import from_boxes
from envgen.io_json import save

rerun_chunk = pytest.importorskip("rerun.chunk", reason="rerun-sdk is not installed (pip install 'bugjax[rerun]')")
rr = pytest.importorskip("rerun")

WALLS = [[0, 4.95, 5, 0.05], [0, -4.95, 5, 0.05], [4.95, 0, 0.05, 5], [-4.95, 0, 0.05, 5], [0, 0, 1, 1]]
ARGS = dict(algorithm="bug2", noise=NoisePoint(odometry_sigma=0.2), seed=3, time_limit=30.0)


def read(path) -> dict[str, pa.Table]:
    """Every entity of the recording as one table (its chunks concatenated, rows in tick order)."""
    parts: dict[str, list] = {}
    for chunk in rerun_chunk.RrdReader(path).stream():
        parts.setdefault(chunk.entity_path, []).append(pa.Table.from_batches([chunk.to_record_batch()]))
    tables = {}
    for entity, items in parts.items():
        table = pa.concat_tables(items, promote_options="permissive")
        tables[entity] = table.sort_by("tick") if "tick" in table.column_names else table
    return tables


def values(table: pa.Table, column: str) -> np.ndarray:
    return np.asarray(table.column(column).to_pylist(), dtype=float)


@pytest.fixture(scope="module")
def arena():
    return from_boxes(WALLS, [-4.0, -4.0], [4.0, 4.0], size=10.0)


@pytest.fixture(scope="module")
def episode(arena):
    return run_episode(arena, **ARGS)


@pytest.fixture(scope="module")
def recording(episode, tmp_path_factory):
    path = tmp_path_factory.mktemp("rerun") / "ep.rrd"
    assert episode.save_rerun(path) == path
    return read(path)


def test_poses_estimate_and_time_at_their_ticks(episode, recording):
    t = episode.trajectory
    assert t["event"].ne("").any() and (np.hypot(t.x - t.est_x, t.y - t.est_y).max() > 0.01)  # a telling episode
    for entity, columns in (("/world/robot", ["x", "y"]), ("/world/estimate", ["est_x", "est_y"])):
        logged = recording[entity]
        ticks = np.asarray(logged.column("tick").to_pylist())
        np.testing.assert_array_equal(ticks, t["tick"].to_numpy())
        xy = np.asarray(logged.column("Points2D:positions").to_pylist(), float)[:, 0]
        for i in (0, len(t) // 3, len(t) // 2, len(t) - 1):
            np.testing.assert_allclose(xy[i], t.loc[i, columns].to_numpy(float), atol=1e-6)
    seconds = pd.to_timedelta(recording["/world/robot"].column("time").to_pandas()).dt.total_seconds()
    np.testing.assert_allclose(seconds.to_numpy(), t["time"].to_numpy(), atol=1e-9)
    heading = np.asarray(recording["/world/robot/heading"].column("Arrows2D:vectors").to_pylist(), float)[:, 0]
    np.testing.assert_allclose(np.arctan2(heading[:, 1], heading[:, 0]), np.angle(np.exp(1j * t["yaw"])), atol=1e-5)


def test_rays_leave_the_rim_at_their_measured_length(episode, recording):
    t = episode.trajectory
    strips = recording["/world/robot/rays"].column("LineStrips2D:strips").to_pylist()
    for i in (0, len(t) // 2, len(t) - 1):
        seg = np.asarray(strips[i], float)  # (22, 2, 2)
        assert seg.shape == (robot.N_RAYS, 2, 2)
        centre = t.loc[i, ["x", "y"]].to_numpy(float)
        np.testing.assert_allclose(np.hypot(*(seg[:, 0] - centre).T), robot.BODY_RADIUS, atol=1e-5)
        ranges = t.loc[i, [f"r{k:02d}" for k in range(robot.N_RAYS)]].to_numpy(float)
        np.testing.assert_allclose(np.hypot(*(seg[:, 1] - seg[:, 0]).T), ranges, atol=1e-5)
        angle = np.arctan2(*(seg[:, 1] - seg[:, 0])[:, ::-1].T)
        expect = np.angle(np.exp(1j * (t.loc[i, "yaw"] + robot.RAY_ANGLES)))
        np.testing.assert_allclose(np.angle(np.exp(1j * (angle - expect))), 0.0, atol=1e-4)


def test_mode_events_and_hit_points(episode, recording):
    t = episode.trajectory
    modes = values(recording["/plots/mode"], "Scalars:scalars")[:, 0]
    np.testing.assert_array_equal([S.MODE_NAMES[int(m)] for m in modes], t["mode"].to_list())
    items = T.transitions(episode.outcome.records, episode.outcome.events)
    events = recording["/events"]
    assert events.num_rows == len(items) >= 2
    np.testing.assert_array_equal(events.column("tick").to_pylist(), [e.tick for e in items])
    texts = [x[0] for x in events.column("TextLog:text").to_pylist()]
    assert texts == [f"{e.from_mode} -> {e.to_mode}: {e.reason}" for e in items]
    hits = t[t["event"].isin([episode.outcome.events[c] for c in (S.EV_HIT, S.EV_HIT_KNOWN)])]
    logged = recording["/world/events/hits"]
    assert logged.num_rows == len(hits) >= 1
    last = np.asarray(logged.column("Points2D:positions").to_pylist()[-1], float)
    np.testing.assert_allclose(last, hits[["x", "y"]].to_numpy(float), atol=1e-6)
    # the path's stretches carry their mode as class (one per stretch, in the order the modes came),
    # the robot its mode as class and label at every tick
    classes = recording["/world/path/true"].column("LineStrips2D:class_ids").to_pylist()[0]
    changes = t["mode"][t["mode"].ne(t["mode"].shift())].to_list()
    assert [S.MODE_NAMES[c] for c in classes] == changes
    robot_entity = recording["/world/robot"]
    assert [S.MODE_NAMES[c] for (c,) in robot_entity.column("Points2D:class_ids").to_pylist()] == t["mode"].to_list()
    shown = [x for (x,) in robot_entity.column("Points2D:labels").to_pylist()]
    assert shown == [T.label(S.MODE_NAMES.index(m), S.WF_NAMES.index(w)) for m, w in zip(t["mode"], t["wf_mode"])]
    (context,) = [c for c in recording["/world"].column("AnnotationContext:context").to_pylist() if c]
    assert [c["class_description"]["info"]["label"] for c in context[0]] == list(S.MODE_NAMES)


def test_static_arena_goal_and_summary(arena, episode, recording):
    walls = recording["/world/arena/walls"]
    np.testing.assert_allclose(np.asarray(walls.column("Boxes2D:centers").to_pylist()[0]), arena.walls[:, :2],
                               atol=1e-6)
    np.testing.assert_allclose(np.asarray(walls.column("Boxes2D:half_sizes").to_pylist()[0]), arena.walls[:, 2:],
                               atol=1e-6)
    circle = np.asarray(recording["/world/goal/circle"].column("LineStrips2D:strips").to_pylist()[0][0], float)
    np.testing.assert_allclose(np.hypot(*(circle - arena.target).T), metrics.SUCCESS_RADIUS, atol=1e-5)
    text = recording["/episode/summary"].column("TextDocument:text").to_pylist()[0][0]
    doc = json.loads(text.split("```json\n", 1)[1].rsplit("\n```", 1)[0])
    assert doc["ticks"] == episode.ticks and doc["episode_seed"] == ARGS["seed"] and doc["algorithm"] == "bug2"
    assert doc["noise"]["odometry_sigma"] == ARGS["noise"].odometry_sigma


def test_an_existing_recording_is_kept_unless_force(episode, tmp_path):
    path = tmp_path / "ep.rrd"
    path.write_bytes(b"earlier")
    with pytest.raises(BugjaxError, match="already exists"):
        episode.save_rerun(path)
    assert path.read_bytes() == b"earlier" and [p.name for p in tmp_path.iterdir()] == ["ep.rrd"]
    episode.save_rerun(path, force=True)
    assert len(read(path)["/world/robot"]) == episode.ticks
    assert [p.name for p in tmp_path.iterdir()] == ["ep.rrd"]  # no temporary file left


def test_the_cli_flag_writes_the_same_episode(arena, episode, tmp_path):
    save(arena, tmp_path / "box.json")
    rrd = tmp_path / "sub" / "ep.rrd"
    noise = ARGS["noise"]
    code = main(["episode", "--arena", str(tmp_path / "box.json"), "--algorithm", "bug2", "--odometry-sigma",
                 str(noise.odometry_sigma), "--episode-seed", str(ARGS["seed"]), "--time-limit",
                 str(ARGS["time_limit"]), "--out", str(tmp_path / "ep"), "--rerun", str(rrd)])
    assert code == 0
    logged = read(rrd)
    t = pd.read_csv(tmp_path / "ep" / "trajectory.csv")
    xy = np.asarray(logged["/world/robot"].column("Points2D:positions").to_pylist(), float)[:, 0]
    np.testing.assert_allclose(xy, t[["x", "y"]].to_numpy(), rtol=1e-5, atol=1e-5)  # the CSV holds 6 digits
    np.testing.assert_allclose(xy, episode.trajectory[["x", "y"]].to_numpy(), atol=1e-6)
    assert logged["/events"].num_rows == len((tmp_path / "ep" / "transitions.log").read_text().splitlines()) - 2


def test_turned_boxes_and_pillars_outline_the_rasterised_obstacles(tmp_path):
    """The outlines logged for turned boxes and pillars enclose the grid cells the arena
    rasterised for them (a wrong sign of the yaw would put the corners outside the box)."""
    box, pillar = [2.0, -1.5, 1.2, 0.3, 0.4], [-2.5, 2.0, 0.5]
    arena = from_boxes(WALLS[:4], [-4.0, -4.0], [4.0, 4.0], size=10.0, obstacles=[box], pillars=[pillar])
    rec = rr.RecordingStream("bugjax-test")
    rec.save(tmp_path / "arena.rrd")
    rerun_log._log_arena(rec, rr, arena)
    rec.disconnect()
    logged = read(tmp_path / "arena.rrd")

    def wall(points) -> np.ndarray:
        cells = np.floor((np.asarray(points) - arena.origin) / arena.resolution).astype(int)
        return arena.grid[cells[:, 1], cells[:, 0]]

    for entity, centre in (("/world/arena/obstacles", box[:2]), ("/world/arena/pillars", pillar[:2])):
        (outline,) = logged[entity].column("LineStrips2D:strips").to_pylist()[0]
        outline = np.asarray(outline, float)
        towards = (centre - outline) / np.linalg.norm(centre - outline, axis=1)[:, None]
        inward, outward = outline + 2 * arena.resolution * towards, outline - 2 * arena.resolution * towards
        assert wall(inward).all() and not wall(outward).any(), entity
