"""`bugjax episode` end to end on a hand-made arena file: every output, their agreement, refusals of
bad input and of existing outputs, the transition log, the video (where offscreen GL works)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from bugjax._src.cli import main
from bugjax._src.control import state as S
from bugjax._src.episode import transitions as T
from envgen.arena import from_boxes
from envgen.io_json import save

WALLS = [[0, 4.95, 5, 0.05], [0, -4.95, 5, 0.05], [4.95, 0, 0.05, 5], [-4.95, 0, 0.05, 5], [0, 0, 1, 1]]


@pytest.fixture(scope="module")
def arena_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("arena") / "box.json"
    save(from_boxes(WALLS, [-4.0, -4.0], [4.0, 4.0], size=10.0), path)
    return path


@pytest.fixture(scope="module")
def com1_run(arena_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("ep") / "com1"
    code = main(["episode", "--arena", str(arena_file), "--algorithm", "com1", "--time-limit", "80",
                 "--out", str(out)])
    assert code == 0
    return out


def test_episode_writes_consistent_outputs(com1_run):
    out = com1_run
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["trajectory.csv", "summary.json", "trajectory.png", "transitions.log"])
    summary = json.loads((out / "summary.json").read_text())
    assert summary["success"] and summary["algorithm"] == "com1" and summary["backend"] == "mujoco"
    for key in ("time_to_goal", "path_length", "optimal_length", "normalised_length", "hit_count"):
        assert key in summary
    table = pd.read_csv(out / "trajectory.csv")
    assert len(table) == summary["ticks"]
    np.testing.assert_allclose(table["time"].iloc[-1], summary["time_to_goal"], atol=1e-6)
    step = np.hypot(np.diff(table["x"]), np.diff(table["y"]))
    assert abs(step.sum() - summary["path_length"]) < 1e-3
    assert (table["event"] == "obstacle hit").sum() == summary["hit_count"] >= 1
    assert set(table["mode"]) <= set(S.MODE_NAMES) and {"r00", "r21"} <= set(table.columns)
    np.testing.assert_allclose(table[["est_x", "est_y"]].to_numpy(), table[["x", "y"]].to_numpy())
    log = (out / "transitions.log").read_text()
    assert "forward" in log and "obstacle hit" in log and "way toward target free" in log
    assert f"target reached at {summary['time_to_goal']:.1f} s" in log
    with Image.open(out / "trajectory.png") as png:
        assert png.size[0] > 300 and len(np.unique(np.asarray(png.convert("L")))) > 10


def test_transition_log_follows_the_mode_sequence(com1_run):
    table = pd.read_csv(com1_run / "trajectory.csv", keep_default_na=False)
    lines = (com1_run / "transitions.log").read_text().splitlines()[1:-1]
    labels = [m if m != "wall_following" else f"{m}/{w}" for m, w in zip(table["mode"], table["wf_mode"])]
    changes = [i for i in range(len(labels)) if (i and labels[i] != labels[i - 1]) or table["event"][i]]
    assert [int(line.split()[0]) for line in lines] == changes


def test_transitions_from_records():
    class Rec:
        mode = np.array([S.ROTATE_TO_TARGET, S.FORWARD, S.FORWARD, S.WALL_FOLLOWING, S.WALL_FOLLOWING, 0])
        wf_mode = np.array([0, 0, 0, S.WF_ALIGN, S.WF_FOLLOW, 0])
        event = np.array([0, S.EV_FACING, 0, S.EV_HIT, S.EV_ALIGNED, 0])
        tick = np.arange(6)
        done = np.array([False] * 5 + [True])

    got = T.transitions(Rec)
    assert [(t.tick, t.to_mode, t.reason) for t in got] == [
        (1, "forward", "heading toward target"),
        (3, "wall_following/rotate_to_align_wall", "obstacle hit"),
        (4, "wall_following/wall_following_and_aligning", "aligned with the wall"),
    ]


def test_existing_output_is_refused_unless_forced(com1_run, arena_file, capsys):
    before = (com1_run / "summary.json").read_text()
    args = ["episode", "--arena", str(arena_file), "--algorithm", "com", "--time-limit", "5", "--out", str(com1_run)]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert "already exists" in err and "--force" in err and "\n" not in err
    assert (com1_run / "summary.json").read_text() == before  # nothing lost


def test_force_replaces_the_folder(arena_file, tmp_path):
    out = tmp_path / "run"
    out.mkdir()
    (out / "stale.txt").write_text("old")
    assert main(["episode", "--arena", str(arena_file), "--algorithm", "wf", "--time-limit", "3",
                 "--out", str(out), "--force"]) == 0
    assert not (out / "stale.txt").exists() and (out / "summary.json").exists()
    assert not any(p.name.startswith(".run.") for p in tmp_path.iterdir())  # no temporary left


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--algorithm", "bug_2"], "did you mean 'bug2'"),
        (["--algorithm", "com", "--odometry-sigma", "-1"], "odometry noise must be"),
        (["--algorithm", "com", "--p-fp", "1.5"], "false-positive rate"),
        (["--algorithm", "com", "--backend", "gpu"], "unknown backend"),
        (["--algorithm", "com", "--time-limit", "0"], "--time-limit"),
        (["--algorithm", "com", "--side", "up"], "wall-following side"),
        (["--algorithm", "com", "--time-limit", "1e12"], "--time-limit must be <= 3600 (seconds per episode)"),
        (["--algorithm", "com", "--time-limit", "inf"], "--time-limit must be a positive number"),
        (["--algorithm", "com", "--episode-seed", "2147483648"], "--episode-seed must be <= 2147483647, got 2147483648"),
        (["--algorithm", "com", "--boxes", "3"], "--size, --boxes and --pillars apply to --seed"),
    ],
)
def test_bad_input_is_a_one_line_error(arena_file, tmp_path, capsys, extra, message):
    out = tmp_path / "bad"
    assert main(["episode", "--arena", str(arena_file), "--out", str(out)] + extra) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
    assert not out.exists()


def test_missing_arena_file_and_viewer_without_display(tmp_path, capsys, monkeypatch, arena_file):
    assert main(["episode", "--arena", str(tmp_path / "nope.json"), "--algorithm", "com",
                 "--out", str(tmp_path / "o")]) == 2
    assert "does not exist" in capsys.readouterr().err
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if sys.platform.startswith("linux"):
        assert main(["episode", "--arena", str(arena_file), "--algorithm", "com", "--viewer",
                     "--out", str(tmp_path / "v")]) == 2
        assert "needs a display" in capsys.readouterr().err


def _offscreen_gl_works() -> bool:
    probe = ("import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"1\"/>"
             "</worldbody></mujoco>'); r = mujoco.Renderer(m, 32, 32); d = mujoco.MjData(m); "
             "r.update_scene(d); r.render()")
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    return subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, timeout=120).returncode == 0


def _episode_cli(arena_file, tmp_path, gl, *extra):
    env = dict(os.environ, MUJOCO_GL=gl)
    cmd = [sys.executable, "-m", "bugjax", "episode", "--arena", str(arena_file), "--algorithm", "bug2",
           "--time-limit", "12", "--out", str(tmp_path / "out"), *extra]
    # cwd outside the checkout: the test exercises the installed package, not the source tree
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=600, cwd=tmp_path)


@pytest.mark.filterwarnings("ignore:os.fork")  # subprocesses of a process that imported JAX
@pytest.mark.slow  # minutes of CPU compile; run with -m slow
def test_video_is_rendered_offscreen_or_refused_in_one_line(arena_file, tmp_path):
    """With a working offscreen backend the MP4 has the expected frames; without one the CLI
    refuses in one line with exit 2 and writes nothing (never a traceback)."""
    import imageio

    gl = os.environ.get("MUJOCO_GL", "egl")
    video = tmp_path / "ep.mp4"
    done = _episode_cli(arena_file, tmp_path, gl, "--video", str(video))
    if not _offscreen_gl_works():
        assert done.returncode == 2, done.stderr[-2000:]
        assert "MUJOCO_GL" in done.stderr and "Traceback" not in done.stderr
        assert not video.exists() and not (tmp_path / "out").exists()
        return
    assert done.returncode == 0, done.stderr[-2000:]
    with imageio.get_reader(str(video)) as reader:
        frames = [f for f in reader]
    assert len(frames) == 30  # 120 ticks at 4x real time, 10 frames per second
    assert frames[0].std() > 5 and not np.array_equal(frames[0], frames[-1])  # an image that moves


@pytest.mark.slow
def test_mjx_backend_matches_mujoco(arena_file, tmp_path, com1_run):
    out = tmp_path / "mjx"
    assert main(["episode", "--arena", str(arena_file), "--algorithm", "com1", "--time-limit", "80",
                 "--backend", "mjx", "--out", str(out)]) == 0
    a = json.loads((out / "summary.json").read_text())
    b = json.loads((com1_run / "summary.json").read_text())
    assert a["success"] == b["success"] and a["hit_count"] == b["hit_count"]
    assert abs(a["path_length"] - b["path_length"]) < 0.05


def test_unloadable_gl_backend_is_a_one_line_error(arena_file, tmp_path):
    """MuJoCo loads MUJOCO_GL's backend on import; a bad one is a clear exit-2 message."""
    done = _episode_cli(arena_file, tmp_path, "no-such-backend", "--video", str(tmp_path / "v.mp4"))
    assert done.returncode == 2
    err = [line for line in done.stderr.splitlines() if "warp" not in line]
    assert len(err) == 1 and "MUJOCO_GL=no-such-backend" in err[0]
    assert not (tmp_path / "out").exists() and not (tmp_path / "v.mp4").exists()


@pytest.mark.parametrize("extra, message", [
    (["--size", "9"], "whole number of cell_size"),
    (["--size", "500"], "--size must be in (0, 200] m"),
    (["--pillars", "300"], "--pillars must be <= 256, got 300"),
])
def test_bad_generated_arena_options_are_one_line_errors(tmp_path, capsys, extra, message):
    out = tmp_path / "bad"
    assert main(["episode", "--seed", "1", "--algorithm", "com", "--out", str(out)] + extra) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
    assert not out.exists()
