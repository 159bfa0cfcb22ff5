"""`bugjax arena`: the files it writes, overwrite protection and one-line errors with exit 2."""

from __future__ import annotations

from pathlib import Path

import mujoco
import pytest

from bugjax._src.cli import main
from envgen import io_json
from envgen.generate import generate

MAPS = Path(__file__).parent / "data" / "maps"


def _snapshot(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def test_writes_xml_png_json_for_each_seed(tmp_path, capsys):
    out = tmp_path / "arenas"
    assert main(["arena", "--seed", "3", "--count", "3", "--out", str(out)]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(f"arena-{s}{suf}" for s in (3, 4, 5) for suf in (".xml", ".png", ".json"))
    for seed in (3, 4, 5):
        assert io_json.load(out / f"arena-{seed}.json") == generate(seed=seed)
        model = mujoco.MjModel.from_xml_path(str(out / f"arena-{seed}.xml"))
        assert model.body("robot").id > 0
        assert (out / f"arena-{seed}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert str(out) in capsys.readouterr().out


def test_never_overwrites_without_force_and_then_writes_nothing(tmp_path, capsys):
    out = tmp_path / "arenas"
    assert main(["arena", "--seed", "3", "--count", "2", "--out", str(out)]) == 0
    (out / "arena-3.json").write_text("edited by the user")
    before = _snapshot(out)
    # Seeds 3..5: 3 and 4 exist, so not even seed 5 may be written.
    assert main(["arena", "--seed", "3", "--count", "3", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "already exist" in err and "--force" in err and err.count("\n") == 1
    assert _snapshot(out) == before
    assert main(["arena", "--seed", "3", "--count", "3", "--out", str(out), "--force"]) == 0
    assert io_json.load(out / "arena-3.json") == generate(seed=3)
    assert (out / "arena-5.xml").exists()


def test_mesh_and_size_options(tmp_path):
    out = tmp_path / "big"
    assert main(["arena", "--seed", "2", "--size", "20", "--mesh", "glb", "--out", str(out)]) == 0
    arena = io_json.load(out / "arena-2.json")
    assert arena.grid.shape == (200, 200) and arena.spec.size == 20.0
    assert (out / "arena-2.glb").read_bytes()[:4] == b"glTF"


def test_from_map_writes_the_same_files(tmp_path):
    out = tmp_path / "maps"
    argv = ["arena", "--from-map", str(MAPS / "house.yaml"), "--target", "2.5", "-1.0", "--out", str(out)]
    assert main(argv + ["--mesh", "stl"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [
        "arena-house.json", "arena-house.png", "arena-house.stl", "arena-house.xml"]
    arena = io_json.load(out / "arena-house.json")
    assert arena.target.tolist() == [2.5, -1.0] and arena.source == "map:house.pgm"
    mujoco.MjModel.from_xml_path(str(out / "arena-house.xml"))


def test_unreachable_map_is_refused_and_nothing_written(tmp_path, capsys):
    out = tmp_path / "maps"
    assert main(["arena", "--from-map", str(MAPS / "blocked.yaml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "no collision-free path" in err and err.count("\n") == 1
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("argv, message", [
    (["--count", "2"], "either --seed"),
    (["--seed", "1", "--from-map", "x.yaml"], "either --seed"),
    (["--seed", "1", "--count", "0"], "--count must be in [1, 10000], got 0"),
    (["--seed", "1", "--count", "1000000"], "--count must be in [1, 10000], got 1000000"),
    (["--seed", "-4"], "--seed must be in [0, 2147483647], got -4"),
    (["--seed", "2147483648"], "--seed must be in [0, 2147483647]"),
    (["--seed", "2147483647", "--count", "2"], "passes the largest seed 2147483647"),
    (["--seed", "1", "--size", "1e6"], "--size must be in (0, 200] m, got 1e+06"),
    (["--seed", "1", "--size", "-3"], "--size must be in (0, 200] m"),
    (["--seed", "1", "--max-walls", "100000"], "--max-walls must be in [1, 1024], got 100000"),
    (["--seed", "1", "--start", "1e9", "0"], "spec start must lie within 200 m of the origin"),
    (["--seed", "1", "--heading", "nan"], "spec heading must be a finite float"),
    (["--seed", "1", "--size", "9"], "whole number of cell_size"),
    (["--seed", "1", "--start", "-7", "0"], "inside the border wall"),
    (["--seed", "1", "--max-walls", "4"], "max_walls=4"),
    (["--from-map", "missing.yaml"], "cannot read map file"),
    (["--seed", "1", "--boxes", "1000"], "--boxes must be <= 256, got 1000"),
    (["--seed", "1", "--pillars", "-1"], "--pillars must be >= 0, got -1"),
    (["--seed", "1", "--obstacle-yaw", "ani"], "spec obstacle_yaw must be one of axis, any, got 'ani' (did you mean 'any'?)"),
    (["--from-map", "m.yaml", "--boxes", "2"], "--boxes and --pillars apply to generated arenas"),
])
def test_bad_arguments_exit_2_with_one_line(argv, message, tmp_path, capsys):
    assert main(["arena", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1 and err.startswith("bugjax arena: error:")


def test_unknown_option_exits_2(tmp_path):
    with pytest.raises(SystemExit) as info:
        main(["arena", "--seed", "1", "--bogus", "--out", str(tmp_path)])
    assert info.value.code == 2


def test_obstacle_options_write_an_arena_that_reloads(tmp_path, capsys):
    from envgen import io_json

    out = tmp_path / "o"
    assert main(["arena", "--seed", "2", "--size", "10", "--boxes", "3", "--pillars", "2",
                 "--obstacle-yaw", "any", "--out", str(out), "--mesh", "obj"]) == 0
    arena = io_json.load(out / "arena-2.json")
    assert arena.grid.shape == (100, 100) and 0 < len(arena.obstacles) + len(arena.pillars) <= 5
    assert arena.spec.obstacle_yaw == "any" and "pillar_0" in (out / "arena-2.xml").read_text()
