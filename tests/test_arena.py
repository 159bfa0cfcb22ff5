"""Hand-made arenas, optimal length, the JSON format, and the MJCF, PNG and mesh writers."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
import trimesh
from PIL import Image

from envgen import io_json, mesh, mjcf, png
from envgen.arena import from_boxes
from envgen.errors import ArenaError
from envgen.generate import generate

SQRT2 = math.sqrt(2.0)
DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def arenas():
    return [generate(seed=seed) for seed in range(200)]


# --- optimal length -----------------------------------------------------------------------

@pytest.mark.parametrize("start, target, expected", [
    ((-2.05, 0.05), (1.95, 0.05), 4.0),  # 40 straight cells
    ((-0.95, -0.95), (1.05, 1.05), 2.0 * SQRT2),  # 20 diagonal cells
    ((-1.45, 0.05), (1.55, 1.05), 2.0 + SQRT2),  # 10 diagonal + 20 straight (octile)
])
def test_optimal_length_in_an_empty_arena_is_the_octile_distance(start, target, expected):
    assert math.isclose(from_boxes([], start, target).optimal_length, expected, rel_tol=1e-12)


def test_optimal_length_around_a_wall_equals_the_hand_computed_value():
    # Wall x in [-0.1, 0.1], y in [-7, 0.5]; padded by the robot it blocks columns 68..71 up to
    # row 75. The best 8-connected path climbs to row 76 (9 + 6 (sqrt2 - 1) cells), crosses the
    # 3 columns and comes down symmetrically: 9 + 12 sqrt2 cells of 0.1 m.
    arena = from_boxes([[0.0, -3.25, 0.1, 3.75]], (-1.05, 0.05), (1.05, 0.05))
    assert math.isclose(arena.optimal_length, 0.1 * (9 + 12 * SQRT2), rel_tol=1e-12)
    assert arena.optimal_length > 2.1  # longer than the blocked straight line


def test_optimal_length_counts_offsets_to_cell_centres_and_is_never_below_the_line():
    # (-5.5, -5.5) lies on a cell corner: the path starts at a cell centre 0.05 sqrt2 away.
    arena = from_boxes([], (-5.5, -5.5), (-5.5, 4.0))
    assert arena.optimal_length >= 9.5
    assert math.isclose(arena.optimal_length, 9.5 + 0.1 * SQRT2, rel_tol=1e-9)


def test_from_boxes_rasterises_overlapped_cells():
    arena = from_boxes([[0.0, 0.0, 0.5, 0.02]], (-3.0, -3.0), (3.0, 3.0), size=8.0)
    rows, cols = np.nonzero(arena.grid)
    # A 1 x 0.04 m bar across a grid line touches two rows of ten cells.
    assert set(rows.tolist()) == {39, 40} and len(cols) == 20
    assert arena.walls.tolist() == [[0.0, 0.0, 0.5, 0.02]] and arena.source == "boxes"


@pytest.mark.parametrize("walls, start, target, message", [
    ([[0, 0, 1, 1]], (0.5, 0.5), (3, 3), "start .* from a wall"),
    ([[0, 0, 1, 1]], (-3, -3), (1.05, 0.0), "target .* from a wall"),
    ([], (-7.5, 0), (3, 3), "outside the arena"),
    ([[1.0, 0, 0.05, 7]], (-3, 0), (3, 0), "no collision-free path"),
    ([[0.0, 0.0, 0.05, 7], [0.2, 0.0, 0.05, 7]], (-3, 0), (3, 0), "no collision-free path"),
    ([[0, 0, -1, 1]], (-3, 0), (3, 0), "half size <= 0"),
    ([[0, 0, 1]], (-3, 0), (3, 0), "\\(N, 4\\)"),
])
def test_hand_made_arenas_are_checked(walls, start, target, message):
    with pytest.raises(ArenaError, match=message) as info:
        from_boxes(walls, start, target)
    assert "\n" not in str(info.value)


def test_a_three_cell_gap_is_passable_and_a_two_cell_gap_is_not():
    # Walls leave y in [-0.1, 0.2] open: three cells, of which padding by the robot radius
    # keeps the middle one, so the straight line along it is the optimal path.
    walls = [[0.0, -3.55, 0.05, 3.45], [0.0, 3.6, 0.05, 3.4]]
    arena = from_boxes(walls, (-2.95, 0.05), (3.05, 0.05))
    assert math.isclose(arena.optimal_length, 6.0, rel_tol=1e-12)
    # 0.2 m (two cells) is wider than the 0.17 m robot, but the grid check is conservative.
    with pytest.raises(ArenaError, match="no collision-free path"):
        from_boxes([[0.0, -3.55, 0.05, 3.45], [0.0, 3.55, 0.05, 3.45]], (-3, 0.05), (3, 0.05))


# --- JSON -----------------------------------------------------------------------------------

def test_json_round_trip_rebuilds_identical_arenas(arenas, tmp_path):
    for arena in arenas[:50]:
        path = tmp_path / "a.json"
        io_json.save(arena, path)
        back = io_json.load(path)
        assert back == arena
        assert back.grid.tobytes() == arena.grid.tobytes()
        assert io_json.dumps(back) == path.read_text()


def test_json_written_before_the_generator_rules_loads_and_regenerates(tmp_path):
    # tests/data/arena-1-v1.json: seed 1 as envgen wrote it before ArenaSpec had rule fields.
    # It loads, its spec reads as the bugjax_v1 rules, and that spec regenerates it exactly.
    from envgen.spec import BUGJAX_V1, ArenaSpec

    arena = io_json.load(DATA / "arena-1-v1.json")
    assert arena.spec == ArenaSpec(**BUGJAX_V1) and arena.seed == 1
    assert generate(arena.spec, 1) == arena
    io_json.save(arena, tmp_path / "again.json")  # written again with every field, it reloads
    assert io_json.load(tmp_path / "again.json") == arena


@pytest.mark.parametrize("change, message", [
    ({"shape": [1000000, 1000000], "origin": [0.0, 0.0]}, "1000000 x 1000000 cells, more than 2000 per side"),
    ({"size": 1e6}, "more than 2000 per side"),
    ({"spec": {"size": 1e6}}, "spec size must be <= 200 m"),
])
def test_json_too_large_for_the_machine_is_refused_before_allocating(change, message):
    data = {"format": "bugjax-arena", "walls": [], "start": [1.0, 1.0], "target": [2.0, 2.0], **change}
    with pytest.raises(ArenaError, match=message) as info:
        io_json.from_dict(data)
    assert "\n" not in str(info.value)


def test_json_round_trip_of_a_hand_made_arena():
    arena = from_boxes([[0.0, -3.25, 0.1, 3.75]], (-1.05, 0.05), (1.05, 0.05), heading=0.7, size=10.0)
    back = io_json.loads(io_json.dumps(arena))
    assert back == arena and back.seed is None and back.heading == 0.7


def test_minimal_hand_written_json_loads():
    text = json.dumps({"format": "bugjax-arena", "walls": [[0.0, -3.25, 0.1, 3.75]],
                       "start": [-1.05, 0.05], "target": [1.05, 0.05]})
    arena = io_json.loads(text)
    assert arena.grid.shape == (140, 140)
    assert math.isclose(arena.optimal_length, 0.1 * (9 + 12 * SQRT2), rel_tol=1e-12)


GOOD = {"format": "bugjax-arena", "walls": [[0.0, 2.0, 1.0, 0.05]], "start": [-3, -3], "target": [3, 3]}


@pytest.mark.parametrize("text, message", [
    ("{not json", "invalid JSON at line 1"),
    ("[1, 2]", "top level must be a JSON object"),
    (json.dumps({**GOOD, "format": "other"}), "'format' must be 'bugjax-arena'"),
    (json.dumps({k: v for k, v in GOOD.items() if k != "start"}), "missing required key 'start'"),
    (json.dumps({**GOOD, "walls": [[0, 1, 2]]}), "'walls\\[0\\]' must be 4 finite numbers"),
    (json.dumps({**GOOD, "walls": [[0, 1, 2, "x"]]}), "'walls\\[0\\]' must be 4 finite numbers"),
    (json.dumps({**GOOD, "walls": {"a": 1}}), "'walls' must be a list"),
    (json.dumps({**GOOD, "walls": [[0, 1, 0, 1]]}), "half size <= 0"),
    (json.dumps({**GOOD, "target": [3]}), "'target' must be 2 finite numbers"),
    (json.dumps({**GOOD, "heding": 1.0}), "unknown key 'heding' \\(did you mean 'heading'\\?\\)"),
    (json.dumps({**GOOD, "spec": {"robot_radus": 0.1}}), "did you mean 'robot_radius'"),
    (json.dumps({**GOOD, "spec": {"robot_radius": -1}}), "robot_radius must be > 0"),
    (json.dumps({**GOOD, "seed": -2}), "'seed' must be a non-negative integer"),
    (json.dumps({**GOOD, "version": 9}), "unsupported version 9"),
    (json.dumps({**GOOD, "size": 14.05, "resolution": 0.1}), "whole number of resolution"),
    (json.dumps({**GOOD, "shape": [10, 10]}), "give both 'origin' and 'shape'"),
    (json.dumps({**GOOD, "start": [1.0, 2.05]}), "start .* from a wall"),
    (json.dumps({**GOOD, "walls": [[0, 0, 7, 0.05]]}), "no collision-free path"),
])
def test_malformed_json_gives_a_clear_one_line_error(text, message, tmp_path):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ArenaError, match=message) as info:
        io_json.load(path)
    assert str(info.value).startswith(str(path)) and "\n" not in str(info.value)


def test_missing_json_file_is_a_clear_error(tmp_path):
    with pytest.raises(ArenaError, match="cannot read arena file"):
        io_json.load(tmp_path / "nope.json")


# --- MJCF -----------------------------------------------------------------------------------

def _compile(xml: str, tmp_path):
    path = tmp_path / "arena.xml"
    path.write_text(xml)
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def _robot_contacts(model, data) -> int:
    robot = model.body("robot").id
    geoms = {i for i in range(model.ngeom) if model.geom_bodyid[i] == robot}
    return sum(1 for c in data.contact[:data.ncon] if c.geom1 in geoms or c.geom2 in geoms)


def test_mjcf_of_generated_arenas_loads_with_the_robot_free_at_start_and_target(arenas, tmp_path):
    for arena in arenas:
        model, data = _compile(mjcf.arena_to_mjcf(arena), tmp_path)
        robot = model.body("robot").id
        np.testing.assert_allclose(data.xpos[robot][:2], arena.start, atol=1e-12)
        assert _robot_contacts(model, data) == 0
        # Moved onto the target (slide joints x, y), the robot is not in contact either.
        data.qpos[model.joint("x").qposadr[0]] = arena.target[0] - arena.start[0]
        data.qpos[model.joint("y").qposadr[0]] = arena.target[1] - arena.start[1]
        mujoco.mj_forward(model, data)
        assert _robot_contacts(model, data) == 0


def test_mjcf_walls_match_the_arena_boxes(arenas, tmp_path):
    arena = arenas[3]
    model, _ = _compile(mjcf.arena_to_mjcf(arena), tmp_path)
    for i, (cx, cy, hx, hy) in enumerate(arena.walls):
        geom = model.geom(f"wall_{i}")
        np.testing.assert_allclose(geom.pos, [cx, cy, 0.25])
        np.testing.assert_allclose(geom.size, [hx, hy, 0.25])
        assert geom.conaffinity[0] == 1 and geom.condim[0] == 1


def test_mjcf_wall_slots_pad_to_exactly_k_named_geoms(arenas, tmp_path):
    arena = arenas[5]
    model, data = _compile(mjcf.arena_to_mjcf(arena, wall_slots=128), tmp_path)
    names = [model.geom(i).name for i in range(model.ngeom) if model.geom(i).name.startswith("wall_")]
    assert names == [f"wall_{i}" for i in range(128)]
    parked = [model.geom(f"wall_{i}") for i in range(len(arena.walls), 128)]
    assert all(g.pos[2] <= -99 and g.size.max() < 0.01 for g in parked)
    assert _robot_contacts(model, data) == 0
    with pytest.raises(ArenaError, match="wall slots"):
        mjcf.arena_to_mjcf(arena, wall_slots=len(arena.walls) - 1)


def test_mjcf_places_the_robot_facing_the_heading_and_rangefinders_see_the_walls(tmp_path):
    # A wall whose face is the line y = 2 in front of the robot (heading +y): every ray that
    # reaches it within its cutoff reads the distance from its site to that line along the ray.
    arena = from_boxes([[0.0, 2.05, 3.0, 0.05]], (0.0, 0.0), (-3.0, 0.0), heading=math.pi / 2, size=8.0)
    model, data = _compile(mjcf.arena_to_mjcf(arena), tmp_path)
    forward = data.xmat[model.body("robot").id].reshape(3, 3)[:, 0]
    np.testing.assert_allclose(forward, [0, 1, 0], atol=1e-12)
    checked = 0
    for i in range(model.nsensor):
        if model.sensor_type[i] != mujoco.mjtSensor.mjSENS_RANGEFINDER:
            continue
        site = model.sensor_objid[i]
        origin, ray = data.site_xpos[site], data.site_xmat[site].reshape(3, 3)[:, 2]
        expected = (2.0 - origin[1]) / ray[1] if ray[1] > 0 else math.inf
        if expected < model.sensor_cutoff[i] - 1e-3:
            assert math.isclose(data.sensordata[model.sensor_adr[i]], expected, abs_tol=1e-6)
            checked += 1
    assert checked >= 10


# --- PNG and mesh -----------------------------------------------------------------------------

def test_png_shows_walls_start_and_target(arenas):
    arena = arenas[0]
    image = np.asarray(Image.open(io.BytesIO(png.png_bytes(arena, scale=4))).convert("RGB"))
    assert image.shape == (560, 560, 3)
    dark = (image.sum(axis=2) < 300)[::4, ::4][::-1]  # back to grid cells, row 0 = lowest y
    wall_hits = (dark == arena.grid).mean()
    assert wall_hits > 0.98  # markers cover a few cells

    def colour_at(x, y):
        return tuple(image[int(560 - (y + 7) * 40), int((x + 7) * 40)])
    assert colour_at(*arena.start) == png.START
    assert colour_at(*arena.target) == png.TARGET


@pytest.mark.parametrize("kind", mesh.FORMATS)
def test_mesh_holds_one_closed_box_per_wall(arenas, kind):
    arena = arenas[2]
    loaded = trimesh.load(io.BytesIO(mesh.mesh_bytes(arena, kind)), file_type=kind, force="mesh")
    volume = float((4 * arena.walls[:, 2] * arena.walls[:, 3] * arena.wall_height).sum())
    assert math.isclose(abs(loaded.volume), volume, rel_tol=1e-6)
    assert len(loaded.faces) == 12 * len(arena.walls)
    bounds = loaded.bounds
    if kind == "glb":  # glTF is y-up: world (x, y, z) -> (x, z, -y)
        bounds = np.array([[b[0], -b[2], b[1]] for b in bounds])
        bounds = np.array([bounds.min(axis=0), bounds.max(axis=0)])
    np.testing.assert_allclose(bounds, [[-7, -7, 0], [7, 7, 0.5]], atol=1e-6)


def test_unknown_mesh_format_is_an_error(arenas):
    with pytest.raises(ArenaError, match="unknown mesh format 'ply'"):
        mesh.mesh_bytes(arenas[0], "ply")
