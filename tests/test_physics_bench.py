"""`bugjax bench`: bad input is a one-line error with exit status 2; outputs are never clobbered."""

from __future__ import annotations

import json

import pytest

from bugjax._src.cli import main


@pytest.mark.parametrize(
    "argv, message",
    [
        (["physics", "--batch", "1,x"], "--batch must be comma-separated integers"),
        (["physics", "--batch", "0"], "--batch sizes must be >= 1"),
        (["physics", "--ticks", "0"], "--ticks must be >= 1"),
        (["physics", "--ticks", "1000000"], "--ticks must be <= 36000"),
        (["physics", "--arenas", "1000000000"], "--arenas must be <= 100000"),
        (["physics", "--batch", "1,99999999"], "--batch sizes must be <= 1048576"),
        (["physics", "--rays", "kast"], "unknown ray method 'kast' (did you mean 'cast'?)"),
        (["timestep", "--timesteps", "0.03"], "does not divide"),
    ],
)
def test_bad_input_is_one_line_exit_2(argv, message, capsys):
    assert main(["bench", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


def test_unknown_target_exits_2(capsys):
    with pytest.raises(SystemExit) as info:
        main(["bench", "phisics"])
    assert info.value.code == 2
    assert "phisics" in capsys.readouterr().err


def test_existing_json_is_kept_without_force(tmp_path, capsys):
    out = tmp_path / "bench.json"
    out.write_text("keep me")
    assert main(["bench", "physics", "--json", str(out)]) == 2
    assert out.read_text() == "keep me"
    assert "--force" in capsys.readouterr().err


@pytest.mark.slow
def test_physics_bench_runs_and_writes_json(tmp_path):
    out = tmp_path / "bench.json"
    assert main(["bench", "physics", "--batch", "1,4", "--ticks", "5", "--arenas", "2", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    rows = result["rows"]
    assert {(r["backend"], r["rays"], r["batch"]) for r in rows} == {
        ("mjx", "cast", 1), ("mjx", "cast", 4), ("mjx", "mjx", 1), ("mjx", "mjx", 4), ("mujoco-c", "native", 1)}
