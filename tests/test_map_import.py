"""Importing ROS map_server occupancy maps (YAML + PGM/PNG) as arenas."""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import pytest
from PIL import Image

from envgen import boxes, mjcf, paths
from envgen.errors import ArenaError
from envgen.rosmap import load_map

MAPS = Path(__file__).parent / "data" / "maps"
HOUSE = MAPS / "house.yaml"


@pytest.fixture(scope="module")
def house():
    return load_map(HOUSE)


def _cell(arena, x, y) -> bool:
    return bool(arena.grid[paths.cell_of((x, y), arena.origin, arena.resolution, arena.grid.shape)])


def test_bottom_left_pixel_sits_at_the_origin(house):
    assert house.grid.shape == (120, 160) and house.resolution == 0.05
    np.testing.assert_array_equal(house.origin, [-4.0, -3.0])
    # The interior wall rises from the bottom border to y = 1.5; the passage is above it.
    assert _cell(house, 0.0, -2.0) and _cell(house, 0.0, 1.45)
    assert not _cell(house, 0.0, 1.55) and not _cell(house, 0.0, 2.5)
    # The unknown (grey) corner is at the top left, and counts as wall.
    assert _cell(house, -3.5, 2.5) and not _cell(house, 3.0, 2.7)
    np.testing.assert_array_equal(house.start, [-3.0, -2.0])
    np.testing.assert_array_equal(house.target, [3.0, -2.0])
    assert house.source == "map:house.pgm" and house.seed is None


def test_map_walls_reproduce_the_map_cells(house):
    np.testing.assert_array_equal(
        boxes.rasterise(house.walls, house.grid.shape, house.origin, house.resolution), house.grid)
    assert len(house.walls) <= 96


def test_optimal_length_goes_over_the_wall(house):
    # Any path crosses x = 0 above the wall top (y = 1.5) plus the robot radius.
    bound = 2 * math.hypot(3.0, 1.5 + 0.085 + 2.0)
    assert bound <= house.optimal_length <= bound * 1.09  # 8-connected overhead is below 8.3 %


def test_negated_png_gives_the_same_arena_as_the_pgm(house):
    negated = load_map(MAPS / "house_negated.yaml")
    np.testing.assert_array_equal(negated.grid, house.grid)
    np.testing.assert_array_equal(negated.walls, house.walls)
    assert negated.optimal_length == house.optimal_length


def test_thresholds_decide_what_is_free(tmp_path):
    pixels = np.full((40, 40), 254, np.uint8)
    pixels[[0, -1], :] = 0
    pixels[:, [0, -1]] = 0
    pixels[:, 19:21] = 205  # an unknown band (p = 0.196) splitting the map
    Image.fromarray(pixels).save(tmp_path / "band.pgm")
    base = "image: band.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\n"
    (tmp_path / "strict.yaml").write_text(base + "free_thresh: 0.196\n")
    (tmp_path / "loose.yaml").write_text(base + "free_thresh: 0.25\n")
    with pytest.raises(ArenaError, match="no collision-free path"):
        load_map(tmp_path / "strict.yaml", start=(1.0, 2.0), target=(3.0, 2.0))
    loose = load_map(tmp_path / "loose.yaml", start=(1.0, 2.0), target=(3.0, 2.05))
    assert not loose.grid[20, 19:21].any()


def test_open_edges_are_closed_with_a_wall_ring(tmp_path):
    Image.fromarray(np.full((30, 50), 254, np.uint8)).save(tmp_path / "open.png")
    (tmp_path / "open.yaml").write_text(
        "image: open.png\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\nstart: [1.5, 2.5]\ntarget: [5.5, 4.5]\n")
    arena = load_map(tmp_path / "open.yaml")
    assert arena.grid.shape == (32, 52)
    np.testing.assert_allclose(arena.origin, [0.9, 1.9])
    assert arena.grid[[0, -1], :].all() and arena.grid[:, [0, -1]].all()
    assert not arena.grid[1:-1, 1:-1].any()


def test_a_map_whose_target_is_unreachable_is_refused():
    with pytest.raises(ArenaError, match="blocked.yaml: no collision-free path") as info:
        load_map(MAPS / "blocked.yaml")
    assert "\n" not in str(info.value)


def test_arguments_override_the_yaml_episode(house):
    moved = load_map(HOUSE, start=(-2.0, 0.0), target=(2.5, -1.0), heading=1.0)
    np.testing.assert_array_equal(moved.start, [-2.0, 0.0])
    assert moved.heading == 1.0
    np.testing.assert_array_equal(moved.grid, house.grid)


def test_imported_map_mjcf_loads_with_the_robot_free(house, tmp_path):
    path = tmp_path / "house.xml"
    path.write_text(mjcf.arena_to_mjcf(house))
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    assert data.ncon == 0
    np.testing.assert_allclose(model.geom("floor").pos[:2], [0.0, 0.0])


def test_max_walls_limit_applies_to_maps():
    with pytest.raises(ArenaError, match="more than max_walls=3"):
        load_map(HOUSE, max_walls=3)


@pytest.mark.parametrize("yaml_text, message", [
    ("image: house.pgm\norigin: [-4, -3, 0]\n", "missing required key 'resolution'"),
    ("resolution: 0.05\norigin: [-4, -3, 0]\n", "missing required key 'image'"),
    ("image: house.pgm\nresolution: 0.05\norigin: [-4, -3, 0.5]\nstart: [-3, -2]\ntarget: [3, -2]\n",
     "rotated origins"),
    ("image: house.pgm\nresolution: 0.05\norigin: [-4, -3]\n", "'origin' must be \\[x, y, yaw\\]"),
    ("image: nope.pgm\nresolution: 0.05\norigin: [-4, -3, 0]\nstart: [-3, -2]\ntarget: [3, -2]\n",
     "map image .*nope.pgm not found"),
    ("image: house.pgm\nresolution: 0.05\norigin: [-4, -3, 0]\ntarget: [3, -2]\n",
     "no start; add 'start: \\[x, y\\]' to the YAML or pass --start X Y"),
    ("image: house.pgm\nresolution: 0.05\norigin: [-4, -3, 0]\nmode: fancy\n", "'mode' must be one of"),
    ("image: house.pgm\nresolution: 0.05\norigin: [-4, -3, 0]\nfree_thresh: 0.9\n", "free_thresh <= occupied_thresh"),
    ("image: [unclosed\n", "invalid YAML"),
    ("just text\n", "must be a YAML mapping"),
])
def test_bad_map_files_give_one_line_errors(yaml_text, message, tmp_path):
    (tmp_path / "house.pgm").write_bytes((MAPS / "house.pgm").read_bytes())
    path = tmp_path / "map.yaml"
    path.write_text(yaml_text)
    with pytest.raises(ArenaError, match=message) as info:
        load_map(path)
    assert "\n" not in str(info.value)


def test_unreadable_image_is_an_error(tmp_path):
    (tmp_path / "bad.pgm").write_text("not an image")
    (tmp_path / "m.yaml").write_text("image: bad.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n"
                                     "start: [1, 1]\ntarget: [2, 2]\n")
    with pytest.raises(ArenaError, match="cannot read map image"):
        load_map(tmp_path / "m.yaml")


def test_a_map_image_too_large_for_the_machine_is_refused_before_decoding(tmp_path):
    Image.new("L", (2001, 8), 255).save(tmp_path / "wide.png")
    (tmp_path / "m.yaml").write_text("image: wide.png\nresolution: 0.05\norigin: [0, 0, 0]\n"
                                     "start: [1, 0.2]\ntarget: [2, 0.2]\n")
    with pytest.raises(ArenaError, match="2001 x 8 pixels, more than 2000 per side; downsample it") as info:
        load_map(tmp_path / "m.yaml")
    assert "\n" not in str(info.value)
