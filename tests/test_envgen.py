"""The corridor-agent generator: determinism, guarantees over 200 seeds, layout and wall merging."""

from __future__ import annotations

import dataclasses
import hashlib

import numpy as np
import pytest
from scipy import ndimage

from envgen import boxes, io_json, paths
from envgen.errors import ArenaError
from envgen.generate import generate, walk_corridors
from envgen.spec import ArenaSpec

SEEDS = range(200)
SPEC = ArenaSpec()


@pytest.fixture(scope="module")
def arenas():
    return [generate(SPEC, seed) for seed in SEEDS]


def test_same_seed_gives_identical_arena_and_bytes():
    a, b = generate(SPEC, 7), generate(SPEC, 7)
    assert a == b
    assert io_json.dumps(a) == io_json.dumps(b)


def test_seed_1_is_byte_identical_to_the_recorded_arena():
    # The JSON of seed 1 recorded when the generator was written: any machine must reproduce it.
    text = io_json.dumps(generate(SPEC, 1))
    assert hashlib.sha256(text.encode()).hexdigest() == SEED_1_SHA256


SEED_1_SHA256 = "46224a582260be687184eff7e2de19fd8e91e83811ad98bfae9445fac5e38317"


def test_different_seeds_give_different_arenas(arenas):
    grids = {a.grid.tobytes() for a in arenas}
    assert len(grids) == len(arenas)


def test_defaults_are_the_study_layout(arenas):
    a = arenas[0]
    assert a.grid.shape == (140, 140) and a.resolution == 0.1
    np.testing.assert_array_equal(a.origin, [-7.0, -7.0])
    np.testing.assert_array_equal(a.start, [-5.5, -5.5])
    np.testing.assert_array_equal(a.target, [4.0, 4.0])
    assert a.heading == 0.0 and a.wall_height == 0.5
    # The border wall lies inside the arena square and closes it.
    for a in arenas:
        assert a.grid[0].all() and a.grid[-1].all() and a.grid[:, 0].all() and a.grid[:, -1].all()
        xmin, xmax, ymin, ymax = a.extent
        lo = a.walls[:, :2] - a.walls[:, 2:]
        hi = a.walls[:, :2] + a.walls[:, 2:]
        assert lo.min() >= -7.0 - 1e-9 and hi.max() <= 7.0 + 1e-9


def _grid_clearance(arena, point) -> float:
    """Distance from a point to the nearest wall cell square, straight from the grid."""
    rows, cols = np.nonzero(arena.grid)
    x0 = arena.origin[0] + cols * arena.resolution
    y0 = arena.origin[1] + rows * arena.resolution
    dx = np.maximum(np.maximum(x0 - point[0], point[0] - (x0 + arena.resolution)), 0)
    dy = np.maximum(np.maximum(y0 - point[1], point[1] - (y0 + arena.resolution)), 0)
    return float(np.hypot(dx, dy).min())


def test_start_and_target_have_robot_clearance(arenas):
    for a in arenas:
        for point in (a.start, a.target):
            assert not a.grid[paths.cell_of(point, a.origin, a.resolution, a.grid.shape)]
            assert _grid_clearance(a, point) >= SPEC.robot_radius


def test_a_collision_free_disc_path_exists(arenas):
    r = SPEC.robot_radius
    for a in arenas:
        # Connected in the padded free space (8-connected, scipy, independent of the MCP search).
        free = ~paths.pad(a.grid, r, a.resolution)
        labels, _ = ndimage.label(free, structure=np.ones((3, 3)))
        s = paths.cell_of(a.start, a.origin, a.resolution, a.grid.shape)
        t = paths.cell_of(a.target, a.origin, a.resolution, a.grid.shape)
        assert labels[s] != 0 and labels[s] == labels[t]
        # The optimal path itself keeps the disc off every wall box, at its points and midpoints.
        length, points = paths.shortest_path(a.grid, a.origin, a.resolution, a.start, a.target, r)
        assert length == a.optimal_length
        mids = (points[1:] + points[:-1]) / 2
        for p in np.vstack([points, mids]):
            assert boxes.clearance(a.walls, p) >= r - 1e-12
        assert np.isclose(np.linalg.norm(np.diff(points, axis=0), axis=1).sum(), length)


def test_optimal_length_is_at_least_the_straight_line(arenas):
    for a in arenas:
        assert a.optimal_length >= np.linalg.norm(a.target - a.start)


def test_merged_boxes_reproduce_exactly_the_wall_cells(arenas):
    for a in arenas:
        np.testing.assert_array_equal(boxes.rasterise(a.walls, a.grid.shape, a.origin, a.resolution), a.grid)


def test_default_arenas_fit_in_96_wall_boxes(arenas):
    counts = np.array([len(a.walls) for a in arenas])
    assert counts.max() <= 96
    assert counts.min() >= 4  # at least the border


def test_too_many_walls_raises_instead_of_dropping():
    with pytest.raises(ArenaError, match="max_walls=5"):
        generate(dataclasses.replace(SPEC, max_walls=5), 1)


def test_merge_cells_is_exact_on_random_blobs():
    rng = np.random.default_rng(0)
    for _ in range(20):
        grid = ndimage.binary_dilation(rng.random((60, 45)) < 0.02, iterations=int(rng.integers(0, 3)))
        grid |= rng.random(grid.shape) < 0.01
        walls = boxes.merge_cells(grid, (1.0, -2.0), 0.05)
        np.testing.assert_array_equal(boxes.rasterise(walls, grid.shape, (1.0, -2.0), 0.05), grid)


def test_merge_keeps_straight_walls_whole_through_a_crossing():
    grid = np.zeros((21, 21), dtype=bool)
    grid[10, :] = True
    grid[:, 10] = True
    walls = boxes.merge_cells(grid, (0.0, 0.0), 0.1)
    assert len(walls) == 2


def test_corridor_walk_reaches_the_fraction_with_two_connected_trails():
    rng = np.random.Generator(np.random.PCG64(3))
    for _ in range(50):
        corridors = walk_corridors(SPEC, rng)
        assert corridors.sum() > SPEC.corridor_fraction * 49
        assert corridors[0, 0] and corridors[5, 5]  # the start and target cells
        labels, count = ndimage.label(corridors)
        assert count <= 2 and {labels[0, 0], labels[5, 5]} >= set(range(1, count + 1))


def test_rooms_are_halved_below_room_max_without_doors():
    spec = dataclasses.replace(SPEC, door_fraction=0.0)
    for seed in range(30):
        a = generate(spec, seed)
        labels, count = ndimage.label(~a.grid)
        main = labels[paths.cell_of(a.start, a.origin, a.resolution, a.grid.shape)]
        assert main == labels[paths.cell_of(a.target, a.origin, a.resolution, a.grid.shape)]
        for index, box in enumerate(ndimage.find_objects(labels), start=1):
            if index != main:
                extent = max(box[0].stop - box[0].start, box[1].stop - box[1].start) * a.resolution
                assert extent <= spec.room_max


def test_doors_only_open_corridor_walls():
    closed_spec = dataclasses.replace(SPEC, door_fraction=0.0)
    opened = 0
    for seed in range(30):
        with_doors, closed = generate(SPEC, seed), generate(closed_spec, seed)
        assert not (with_doors.grid & ~closed.grid).any()  # doors only remove walls
        removed = closed.grid & ~with_doors.grid
        assert not removed[[0, -1], :].any() and not removed[:, [0, -1]].any()  # border stays
        # Openings are cut along single wall lines: never a 2 x 2 block of removed cells.
        blocks = removed[1:, 1:] & removed[:-1, 1:] & removed[1:, :-1] & removed[:-1, :-1]
        assert not blocks.any()
        labels, count = ndimage.label(removed)
        opened += count
    assert opened > 0


def test_size_and_cell_size_are_parameters():
    big = generate(SPEC.with_size(20.0), 4)
    assert big.grid.shape == (200, 200)
    np.testing.assert_allclose(big.start, np.array(SPEC.start) * 20 / 14)
    coarse = generate(dataclasses.replace(SPEC, cell_size=3.5, corridor_width=4.3), 4)
    assert coarse.grid.shape == (140, 140)
    np.testing.assert_array_equal(boxes.rasterise(coarse.walls, (140, 140), coarse.origin, 0.1), coarse.grid)


@pytest.mark.parametrize("change, message", [
    ({"size": 9.0}, "whole number of cell_size"),
    ({"p_straight": 0.9}, "must be 1"),
    ({"corridor_fraction": 1.5}, "in \\[0, 1\\]"),
    ({"resolution": -0.1}, "must be > 0"),
    ({"start": (-6.99, 0.0)}, "inside the border wall"),
    ({"max_walls": 2.5}, "finite int"),
])
def test_bad_specs_raise_one_line_errors(change, message):
    with pytest.raises(ArenaError, match=message) as info:
        generate(dataclasses.replace(SPEC, **change), 0)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("seed", [-1, 1.5, True, "3"])
def test_bad_seeds_raise(seed):
    with pytest.raises(ArenaError, match="seed"):
        generate(SPEC, seed)
