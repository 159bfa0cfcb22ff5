"""The corridor-agent generator: determinism, guarantees over 200 seeds, each of the study's
generator rules (walk, clearing, outline, rooms, doors, border), wall merging and spec bounds."""

from __future__ import annotations

import dataclasses
import hashlib
import json

import numpy as np
import pytest
from conftest import lab
from scipy import ndimage

from envgen import boxes, io_json, paths, stats
from envgen.errors import ArenaError
from envgen.generate import generate, generate_with_corridors, layout, walk_corridors
from envgen.spec import BUGJAX_V1, ArenaSpec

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
    # The JSON of seed 1 recorded when the generator was written (format version 1, before the
    # obstacle fields): any machine must reproduce it. Version 2 adds keys, not arena content.
    data = io_json.to_dict(generate(SPEC, 1))
    assert data.pop("obstacles") == [] and data.pop("pillars") == []
    data["version"] = 1
    for key in ("boxes", "box_min", "box_max", "pillars", "pillar_min", "pillar_max", "obstacle_yaw",
                "obstacle_gap"):
        del data["spec"][key]
    walls = data.pop("walls")
    lines = [f" {json.dumps(k)}: {json.dumps(v)}" for k, v in data.items()]
    lines.append(' "walls": [\n  ' + ",\n  ".join(json.dumps(w) for w in walls) + "\n ]")
    text = "{\n" + ",\n".join(lines) + "\n}\n"
    assert hashlib.sha256(text.encode()).hexdigest() == SEED_1_SHA256


SEED_1_SHA256 = "94b0455a0220f62ccd0814320382db193810e0b42bff60ce345dec154f57d752"


def test_bugjax_v1_rules_reproduce_the_earlier_generator_cell_for_cell():
    # sha256 of grid and wall bytes of seed 1 from the generator before it followed the study code.
    a = generate(ArenaSpec(**BUGJAX_V1), 1)
    assert hashlib.sha256(a.grid.tobytes() + a.walls.tobytes()).hexdigest() == V1_SEED_1_SHA256


V1_SEED_1_SHA256 = "a63dc8a298a8696f63696dba735b8686bccb5e3cfa2c35c49317ee2a1afd21c8"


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
    # The border wall, three cells thick (the study's thickness-3 rectangle on the image edge),
    # lies inside the arena square and closes it; the next cells inward are not all wall.
    for a in arenas:
        for rows in (a.grid[:3], a.grid[-3:], a.grid[:, :3].T, a.grid[:, -3:].T):
            assert rows.all()
        assert not a.grid[3].all() and not a.grid[:, 3].all()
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


def _straight_runs(cell, length, n=7):
    """The cells of every straight wrapped run of ``length`` cells starting at ``cell``."""
    runs = []
    for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0)):
        runs.append({((cell[0] + i * dr) % n, (cell[1] + i * dc) % n) for i in range(length)})
    return runs


def test_straight_agents_wrap_around_and_mark_the_cells_they_leave():
    # Never turning, each agent runs along its row or column through the edge; after 3 ticks it
    # has left 3 cells (its start among them) and stands on a 4th that is not yet corridor.
    spec = dataclasses.replace(SPEC, p_straight=1.0, p_left=0.0, p_right=0.0, max_agent_ticks=3)
    rng = np.random.Generator(np.random.PCG64(5))
    wrapped = 0
    for _ in range(40):
        corridors = walk_corridors(spec, rng)
        cells = {tuple(c) for c in np.argwhere(corridors).tolist()}
        assert any(cells == a | b for a in _straight_runs((0, 0), 3) for b in _straight_runs((5, 5), 3))
        wrapped += bool(cells & {(6, 0), (0, 6)})
    assert wrapped > 0  # the start agent heading west or south came back on the far side


def test_two_agents_in_one_cell_walk_as_one():
    # Start and target in one coarse cell: the agents share it, so a straight walk is one full row
    # or column (7 cells), never two; it stays short of the fraction and is kept after the ticks.
    spec = dataclasses.replace(SPEC, target=(-5.2, -5.2), p_straight=1.0, p_left=0.0, p_right=0.0)
    rng = np.random.Generator(np.random.PCG64(1))
    for _ in range(20):
        corridors = walk_corridors(spec, rng)
        assert corridors.sum() == 7 and (corridors[0].all() or corridors[:, 0].all())


def test_walk_stops_after_the_tick_that_passes_the_fraction():
    # Checked once per tick (both agents moved), the count ends at 20 or 21 of 49 cells; a check
    # before every move would always end at exactly 20.
    rng = np.random.Generator(np.random.PCG64(3))
    counts = [int(walk_corridors(SPEC, rng).sum()) for _ in range(200)]
    assert set(counts) == {20, 21}


def test_bugjax_v1_walk_keeps_two_trails_and_turns_at_the_edges():
    spec = ArenaSpec(**BUGJAX_V1)
    rng = np.random.Generator(np.random.PCG64(3))
    for _ in range(50):
        corridors = walk_corridors(spec, rng)
        assert corridors.sum() == 20 and corridors[0, 0] and corridors[5, 5]
        labels, count = ndimage.label(corridors)
        assert count <= 2 and {labels[0, 0], labels[5, 5]} >= set(range(1, count + 1))


def test_one_corridor_row_gives_the_known_walls():
    # Corridor cells (3, 0..6): pixels 60..79 widened by 4 to rows 56..83. The walls are that
    # region's own edge rows 56 and 83 (26 free rows between). The blocks below (rows 0..55) and
    # above (84..139) are 56 rows tall and 140 columns wide, so each is split once: rows at
    # offsets 0 and 28 of its box, columns at 0 and 70 (blocked cells only). Row 84 doubles the
    # corridor wall at row 83. The clear squares span pixels 0..30 and 90..130 (cell centres 10
    # and 110, +-20 cells).
    corridors = np.zeros((7, 7), dtype=bool)
    corridors[3] = True
    walls = layout(dataclasses.replace(SPEC, door_fraction=0.0), corridors, np.random.default_rng(0))
    col = 40
    assert walls[[56, 83], 3:-3].all()
    assert not walls[57:83, 3:-3].any()
    assert walls[[28, 84, 112], col].all() and walls[31:56, 70].all() and walls[84:, 70].all()
    assert not walls[[27, 29, 85, 111, 113], col].any()
    # The clear squares are free inside; the start square's edge cells (row and column 30) are
    # walls where the block lies beyond them.
    assert not walls[3:30, 3:30].any() and not walls[91:130, 91:130].any()
    assert walls[30, 3:30].all() and walls[3:30, 30].all()
    assert not walls[112, 91:130].any()  # the split row stops at the target's clear square


def test_clear_squares_centre_on_the_start_and_target_cells(arenas):
    for a in arenas:
        assert not a.grid[3:30, 3:30].any() and not a.grid[91:130, 91:130].any()
    # Centred on the point (-5.5, -5.5) instead, the start square would reach pixel 34.
    assert any(a.grid[30, 3:30].any() for a in arenas)


def test_rooms_are_split_once_so_rooms_reach_past_room_max_but_not_half_the_arena():
    spec = dataclasses.replace(SPEC, door_fraction=0.0)
    extents = []
    for seed in range(40):
        a, corridors = generate_with_corridors(spec, seed)
        space = stats.corridor_space(spec, corridors)
        labels, _ = ndimage.label(~a.grid)
        inside = set(np.unique(labels[space & ~a.grid]).tolist())
        for index, box in enumerate(ndimage.find_objects(labels), start=1):
            if index not in inside:
                extents.append(max(box[0].stop - box[0].start, box[1].stop - box[1].start) * a.resolution)
    assert max(extents) <= 7.0 and max(extents) > spec.room_max


def test_bugjax_v1_rooms_are_halved_below_room_max_without_doors():
    spec = ArenaSpec(**{**BUGJAX_V1, "door_fraction": 0.0})
    for seed in range(30):
        a = generate(spec, seed)
        labels, count = ndimage.label(~a.grid)
        main = labels[paths.cell_of(a.start, a.origin, a.resolution, a.grid.shape)]
        assert main == labels[paths.cell_of(a.target, a.origin, a.resolution, a.grid.shape)]
        for index, box in enumerate(ndimage.find_objects(labels), start=1):
            if index != main:
                extent = max(box[0].stop - box[0].start, box[1].stop - box[1].start) * a.resolution
                assert extent <= spec.room_max


def _removed(spec, seeds):
    closed_spec = dataclasses.replace(spec, door_fraction=0.0)
    for seed in seeds:
        with_doors, closed = generate(spec, seed), generate(closed_spec, seed)
        assert not (with_doors.grid & ~closed.grid).any()  # doors only remove walls
        yield closed.grid & ~with_doors.grid


def test_doors_are_door_width_squares_that_remove_every_wall_in_them():
    lengths, crossing = [], 0
    for removed in _removed(SPEC, range(40)):
        assert not removed[:3].any() and not removed[-3:].any()  # the border is drawn last
        assert not removed[:, :3].any() and not removed[:, -3:].any()
        labels, _ = ndimage.label(removed, structure=np.ones((3, 3)))
        for box in ndimage.find_objects(labels):
            h, w = box[0].stop - box[0].start, box[1].stop - box[1].start
            if min(h, w) == 1:
                lengths.append(max(h, w))
            else:
                crossing += 1  # a square opening took cells of two walls
    assert max(lengths) <= 2 * 27 and np.median(lengths) == 27 and crossing > 0


def test_bugjax_v1_doors_only_open_corridor_walls_along_one_line():
    opened = 0
    for removed in _removed(ArenaSpec(**BUGJAX_V1), range(30)):
        assert not removed[[0, -1], :].any() and not removed[:, [0, -1]].any()  # border stays
        blocks = removed[1:, 1:] & removed[:-1, 1:] & removed[1:, :-1] & removed[:-1, :-1]
        assert not blocks.any()
        opened += ndimage.label(removed)[1]
    assert opened > 0


def test_wall_thickness_grows_interior_walls_toward_lower_x_and_y():
    thin = generate(SPEC, 6)
    thick = generate(dataclasses.replace(SPEC, wall_thickness=0.2), 6)
    inner = np.zeros_like(thin.grid)
    inner[4:-3, 4:-3] = True
    rows, cols = np.nonzero(thin.grid & inner)
    assert thick.grid[rows, cols].all() and thick.grid[rows - 1, cols - 1].all()
    assert thick.grid[rows - 1, cols].all() and thick.grid[rows, cols - 1].all()
    assert thick.grid.sum() > 1.5 * (thin.grid & inner).sum()


def test_raw_path_in_an_empty_arena_is_95_diagonal_cells():
    from envgen.arena import from_boxes

    border = [[0, 6.95, 7, 0.05], [0, -6.95, 7, 0.05], [6.95, 0, 0.05, 7], [-6.95, 0, 0.05, 7]]
    a = from_boxes(border, (-5.5, -5.5), (4.0, 4.0))
    assert np.isclose(stats.raw_path(a.grid, a.origin, a.resolution, a.start, a.target), 9.5 * np.sqrt(2))
    blocked = from_boxes(border + [[0, -3.0, 0.05, 4.0]], (-5.5, -5.5), (4.0, 4.0))
    assert stats.raw_path(blocked.grid, blocked.origin, 0.1, blocked.start, blocked.target) > 9.5 * np.sqrt(2) + 0.5


def test_dead_ends_count_corridor_cells_with_one_neighbour():
    corridors = np.zeros((7, 7), dtype=bool)
    corridors[3, 1:6] = True  # a straight corridor: two dead ends
    corridors[1:3, 3] = True  # a branch up from its middle: one more
    corridors[6, 6] = True  # an isolated cell has no neighbour: not a dead end
    assert stats.dead_ends(corridors) == 3


def test_arena_stats_count_doors_and_rooms_of_a_generated_arena():
    row = stats.arena_stats(SPEC, 3)
    closed = stats.arena_stats(dataclasses.replace(SPEC, door_fraction=0.0), 3)
    assert closed["doors"] == 0 and row["doors"] > 0 and row["rooms"] == closed["rooms"] > 0
    assert row["raw_path"] <= closed["raw_path"] and row["optimal_length"] >= row["raw_path"]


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
    ({"size": 1e6}, "spec size must be <= 200 m, got 1e\\+06"),
    ({"resolution": 0.001}, "14000 grid cells per side, more than 2000"),
    ({"max_walls": 10**6}, "spec max_walls must be <= 1024"),
    ({"max_attempts": 10**8}, "spec max_attempts must be <= 10000"),
    ({"max_agent_ticks": 10**9}, "spec max_agent_ticks must be <= 1000000"),
    ({"door_width": 500.0}, "spec door_width must be <= 200 m"),
    ({"edge": "wraps"}, "spec edge must be one of wrap, turn, got 'wraps' \\(did you mean 'wrap'\\?\\)"),
    ({"room_split": 2}, "spec room_split must be one of once, halve"),
    ({"border_width": 0.15}, "border_width 0.15 must be a whole number of resolution"),
])
def test_bad_specs_raise_one_line_errors(change, message):
    with pytest.raises(ArenaError, match=message) as info:
        generate(dataclasses.replace(SPEC, **change), 0)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("seed", [-1, 1.5, True, "3"])
def test_bad_seeds_raise(seed):
    with pytest.raises(ArenaError, match="seed"):
        generate(SPEC, seed)


def test_arena_stats_reads_the_sweeps_arenas(tmp_path):
    # The statistics tool takes seeds and spec overrides from a sweep config as `bugjax sweep`
    # does: fig11's 200 seeds, and a config's [arenas] spec applies to both generators.
    arena_stats = lab("arena_stats")

    seeds, overrides = arena_stats.arenas_of(arena_stats.CONFIG)
    assert seeds == list(range(200)) and overrides == {}
    config = tmp_path / "c.toml"
    config.write_text('algorithms = ["com"]\n[arenas]\nseeds = [4, 9]\nspec = { door_fraction = 0.0 }\n')
    out = tmp_path / "out"
    assert arena_stats.main(["--config", str(config), "--out", str(out)]) == 0
    result = json.loads((out / "arena_stats.json").read_text())["results"]
    assert [r["seed"] for r in result["study"]["rows"]] == [4, 9]
    assert all(r["doors"] == 0 for v in result.values() for r in v["rows"])
    assert result["study"]["rows"][0] == stats.arena_stats(ArenaSpec(door_fraction=0.0), 4)
    before = (out / "arena_stats.json").read_bytes()
    assert arena_stats.main(["--config", str(config), "--out", str(out)]) == 2  # no overwrite
    assert (out / "arena_stats.json").read_bytes() == before
