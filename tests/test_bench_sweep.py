"""`bugjax bench sweep` / `scaling` / `parts` on a tiny real workload: what they measure and compare.

One module-scoped `bench sweep` run of a small config (2 arenas x 2 algorithms x 2 odometry
levels, 300 ticks) through the CLI is shared: its JSON must hold the measured fields, and the
sweep engine's MuJoCo C process pool must give the same episodes' metrics as its MJX program.
The profile's physics part, replaying the snapshot's commands, must move the robots as the
episode program does, so the profile times the real thing. Rates are never asserted.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from bugjax._src.bench import parts, workload
from bugjax._src.cli import main

TINY = """
name = "tiny_bench"
algorithms = ["com", "alg2"]
time_limit = 30.0
chunk_size = 5

[arenas]
seeds = [0, 1]
# The bugjax_v1 generator's arenas (envgen.spec.BUGJAX_V1) with the target moved:
# arena 0: hits, no success in 30 s; arena 1: success at 24.4 s
spec = { target = [4.0, -5.5], edge = "turn", walk = "agents", max_agent_ticks = 10000, clear_centre = "point", outline = "outer", room_split = "halve", door_fraction = 0.01, door_shape = "line", border_width = 0.1 }

[noise]
odometry_sigma = [0.0, 0.1]
"""
EPISODES = 8


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    root = tmp_path_factory.mktemp("bench")
    path = root / "tiny.toml"
    path.write_text(TINY)
    out = root / "bench.json"
    assert main(["bench", "sweep", "--config", str(path), "--cpu-sample", str(EPISODES), "--processes", "2",
                 "--json", str(out)]) == 0
    return workload.load(str(path)), path, json.loads(out.read_text())


@pytest.mark.slow  # the bench sweep fixture compiles for minutes; run with -m slow
def test_json_holds_the_measured_fields(tiny):
    config, _, result = tiny
    assert result["target"] == "sweep"
    for key in ("device", "platform", "jax", "jaxlib", "mujoco", "bugjax", "x64", "load_start", "load_end"):
        assert key in result, key
    w = result["workload"]
    assert (w["episodes"], w["sample"], w["cpu_sample"], w["ticks"], w["substeps"]) == (EPISODES, EPISODES, EPISODES,
                                                                                        300, 10)
    assert w["config_hash"] == config.hash and w["algorithms"] == ["com", "alg2"]
    mjx, c = result["rows"]
    assert (mjx["backend"], c["backend"]) == ("mjx", "mujoco-c")
    # chunk_size 5 over 8 episodes: two chunks of one compiled size
    assert (mjx["batch"], mjx["chunks"], c["devices"], c["warmed_workers"]) == (5, 2, 2, 2)
    assert mjx["episodes"] == c["episodes"] == EPISODES
    assert result["best_cpu"] == "mujoco-c (batch 4)" and c["worker_jax"] == ["cpu x1"]  # 8 episodes, 2 workers
    # cold: the run's own compile into an empty cache; warm: a fresh process that loaded it
    cache = result["compile_cache"]
    assert cache["cold_s"] == mjx["compile_s"] and cache["entries"] >= 1
    assert cache["warm_cache_hits"] >= 1 and cache["warm_s"] > 0


@pytest.mark.slow  # the bench sweep fixture compiles for minutes; run with -m slow
def test_mujoco_c_pool_gives_the_same_episodes_as_mjx(tiny):
    _, _, result = tiny
    a = result["agreement"]
    assert a["episodes"] == EPISODES and [p["episode"] for p in a["pairs"]] == list(range(EPISODES))
    assert a["same_success"] == a["same"] == EPISODES and a["differ"] == [], a["pairs"]
    assert a["max_path_rel"] < 1e-3
    live = sum(p["mujoco-c"]["ticks"] for p in a["pairs"])
    assert [p["mjx"]["success"] for p in a["pairs"]] == [False] * 4 + [True] * 4
    assert all(p["mjx"]["hit_count"] > 0 for p in a["pairs"][:4]) and live < EPISODES * 300


@pytest.mark.slow  # minutes of CPU compile; run with -m slow
def test_profile_physics_part_replays_the_episodes(tiny):
    """The physics part, fed the snapshot's recorded commands, moves every live robot exactly as
    the episode program's next ticks do (a command off by one tick would move it elsewhere)."""
    import jax

    from bugjax._src.rollout import mjx as R

    config, _, _ = tiny
    k = 6
    snap = parts.snapshot(config, EPISODES, warm=60, k=k)
    init, program = parts.programs(snap.arenas, k)["physics"]
    data, _ = program(snap.ep, init(snap.ep, snap.carry, snap.commands))
    idx, noise, cparams = snap.ep
    real = jax.jit(jax.vmap(lambda i, n, c, carry: R.simulate(snap.arenas, i, n, c, carry, k)[0]))(
        idx, noise, cparams, snap.carry)
    live = ~np.asarray(real.state.done)
    assert live.sum() >= 4
    moved = np.abs(np.asarray(real.data.qpos) - np.asarray(snap.carry.data.qpos))[live].max()
    assert moved > 1e-3  # the robots moved in those ticks
    np.testing.assert_allclose(np.asarray(data.qpos)[live], np.asarray(real.data.qpos)[live], atol=1e-5)


@pytest.mark.slow  # the bench sweep fixture compiles for minutes; run with -m slow
def test_spread_mixes_the_workload_and_cycles(tiny):
    config, _, _ = tiny
    four = workload.spread(config, 4)
    assert four.arena.tolist() == [0, 0, 1, 1] and four.algorithm.tolist() == [0, 1, 0, 1]
    assert workload.spread(config, 10).arena.tolist() == [0] * 4 + [1] * 4 + [0, 0]  # past 8 it cycles
    only = workload.spread(config, 3, keep=[1])
    assert set(only.arena.tolist()) == {1}


def test_agreement_names_the_episodes_that_differ():
    ref = {"success": np.array([True, False, True]), "ticks": np.array([50, 200, 80]),
           "hit_count": np.array([1, 3, 2]), "collision_count": np.array([0, 0, 1]),
           "path_length": np.array([5.0, 20.0, 8.0])}
    other = {k: v.copy() for k, v in ref.items()}
    other["ticks"][1] = 199
    other["path_length"][2] = 8.08
    a = workload.agreement(ref, other, np.array([10, 11, 12]))
    assert (a["same_success"], a["same"], a["identical"], a["differ"]) == (3, 2, 1, [11])
    assert a["max_path_rel"] == pytest.approx(0.01)
    assert a["pairs"][1] == {"episode": 11, "mjx": {"success": False, "ticks": 200, "hit_count": 3,
                                                    "collision_count": 0, "path_length": 20.0},
                             "mujoco-c": {"success": False, "ticks": 199, "hit_count": 3,
                                          "collision_count": 0, "path_length": 20.0}}


def test_host_devices_only_before_jax_starts(tmp_path):
    import jax

    from bugjax._src.bench import host

    jax.devices()  # this process's backends have started: too late to ask for host devices
    assert not host.host_devices(4) and len(jax.devices("cpu")) != 4
    code = ("import jax; from bugjax._src.bench import host; "
            "print(host.host_devices(3), len(jax.devices('cpu')))")
    env = {**os.environ, "XLA_FLAGS": "--xla_force_host_platform_device_count=9"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True,
                         cwd=tmp_path).stdout  # outside the checkout: the installed package
    assert out.split() == ["True", "3"]


@pytest.mark.parametrize(
    "argv, message",
    [
        (["sweep", "--sample", "0"], "--sample must be >= 1"),
        (["sweep", "--processes", "0"], "--processes must be >= 1"),
        (["sweep", "--processes", "100000"], "--processes must be <= "),
        (["sweep", "--chunk-size", "2000000"], "--chunk-size must be <= 1048576, got 2000000"),
        (["sweep", "--ticks", "1000000"], "--ticks must be <= 36000"),
        (["scaling", "--batch", "1,4000000"], "--batch values must be <= 1048576"),
        (["scaling", "--slots", "100000"], "--slots values must be <= 4096"),
        (["sweep", "--ticks", "0"], "--ticks must be >= 1"),
        (["sweep", "--mujoco-batch", "0"], "--mujoco-batch values must be >= 1"),
        (["sweep", "--config", "fig12_nothing"], "cannot read config"),
        (["scaling", "--batch", "1,x"], "--batch must be comma-separated integers"),
        (["scaling", "--slots", "0"], "--slots values must be >= 1"),
        (["parts", "--parts", "sence"], "unknown part 'sence' (did you mean 'sense'?)"),
        (["parts", "--warm", "0"], "--warm must be >= 1"),
    ],
)
def test_bad_input_is_one_line_exit_2(argv, message, capsys):
    assert main(["bench", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err


@pytest.mark.slow  # the bench sweep fixture compiles for minutes; run with -m slow
def test_sample_beyond_the_workload_and_slots_no_arena_fits(tiny, capsys):
    _, path, _ = tiny
    assert main(["bench", "sweep", "--config", str(path), "--sample", "9"]) == 2
    assert "--sample must be in 1..8" in capsys.readouterr().err
    assert main(["bench", "scaling", "--config", str(path), "--axis", "slots", "--slots", "8,64"]) == 2
    err = capsys.readouterr().err.strip()
    assert "has at most 8 walls" in err and "\n" not in err


@pytest.mark.slow
def test_scaling_and_parts_run_and_write_json(tiny, tmp_path):
    _, path, _ = tiny
    out = tmp_path / "scaling.json"
    assert main(["bench", "scaling", "--config", str(path), "--batch", "1,4", "--slots", "32,64",
                 "--slot-batch", "4", "--ticks", "5", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert [(r["axis"], r["batch"], r["wall_slots"]) for r in rows] == [
        ("batch", 1, 128), ("batch", 4, 128), ("wall_slots", 4, 32), ("wall_slots", 4, 64)]
    out = tmp_path / "parts.json"
    assert main(["bench", "parts", "--config", str(path), "--batch", "4", "--ticks", "3", "--warm", "3",
                 "--parts", "tick,sense,physics", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert [r["part"] for r in result["rows"]] == ["tick", "sense", "physics"]
