"""The sweep engine on a small real sweep: runner parity, resume, sharding, refusal of bad input.

One module-scoped uninterrupted run is the reference; the engine's in-process program cache
lets the resumed run reuse its compiled program.
"""

import json
import os
import shutil
import subprocess
import sys
import textwrap
import time
import tomllib

import numpy as np
import pandas as pd
import pytest

from bugjax._src.cli import main
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import backend, engine, mjx_program, storage, toml_config

# The program of tests/data/union/a.toml (the same arenas, algorithms, time limit, chunk size and
# episodes recorded per chunk: what a program is built from), which the session compiles once;
# noise values are arguments of the program, so its noise points are its own.
TINY = """
name = "tiny"
algorithms = ["com", "alg2"]
time_limit = 10.0
chunk_size = 5

[arenas]
seeds = [0, 1]

[noise]
odometry_sigma = [0.0, 0.1]

[[noise.points]]
p_fp = 0.05
distance_sigma = 1.0

[trajectories]
arenas = [1]
algorithms = ["com"]
every = 1
"""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory, compile_log):
    root = tmp_path_factory.mktemp("engine")
    path = root / "tiny.toml"
    path.write_text(TINY)
    config = toml_config.load(path)
    with compile_log() as events:
        t0 = time.perf_counter()
        run = engine.run(config, root / "full", progress=False, programs=PROGRAMS)
        ELAPSED.append(time.perf_counter() - t0)
    EVENTS.extend(events)
    COMPILED.update({b.record: b.compile_s for b in PROGRAMS._programs.values()})
    return config, root, run


PROGRAMS = mjx_program.Programs()  # the module's compiled programs, shared by its runs
EVENTS = []  # what the programs of the full run did (conftest's compile_log)
COMPILED = {}  # episodes recorded per chunk (K) -> the seconds that program compiled in the full run
ELAPSED = []  # the full run's seconds, end to end


def _episodes(folder):
    return storage.read_episodes(folder)


def _trajectories(folder):
    return pd.read_parquet(folder / storage.TRAJECTORIES)


def test_full_run_writes_every_episode_once(tiny):
    config, root, run = tiny
    df = _episodes(root / "full")
    assert run.ran_chunks == [0, 1, 2] and run.skipped_chunks == []
    assert len(df) == config.n_episodes == 2 * 2 * 3
    assert df["episode"].tolist() == list(range(12)) and df["chunk"].tolist() == [0] * 5 + [1] * 5 + [2] * 2
    assert (df["config_hash"] == config.hash).all()
    # (arena, algorithm, noise, seed) row-major; the explicit point is the third noise point
    assert df.loc[4, ["arena_seed", "algorithm", "odometry_sigma", "p_fp", "distance_sigma"]].tolist() == [
        0, "alg2", 0.1, 0.0, 0.0]
    assert df.loc[5, ["algorithm", "p_fp", "distance_sigma"]].tolist() == ["alg2", 0.05, 1.0]
    assert np.allclose(df["normalised_length"], df["path_length"] / df["optimal_length"])
    assert (df["path_length"] > 1.0).all() and (df["ticks"] <= 100).all()
    manifest = json.loads((root / "full" / storage.MANIFEST).read_text())
    assert manifest["config_hash"] == config.hash and manifest["config"]["algorithms"] == list(config.algorithms)


def test_trajectories_agree_with_the_metrics(tiny):
    _, root, _ = tiny
    df, traj = _episodes(root / "full"), _trajectories(root / "full")
    expected = df[(df["arena_index"] == 1) & (df["algorithm"] == "com")]
    assert sorted(traj["episode"].unique()) == expected["episode"].tolist()
    for _, row in expected.iterrows():
        t = traj[traj["episode"] == row["episode"]].sort_values("tick")
        assert t["tick"].tolist() == list(range(row["ticks"]))
        steps = np.hypot(np.diff(t["x"]), np.diff(t["y"]))
        # the metric sums displacements up to the last tick run, the records stop at its start
        assert steps.sum() == pytest.approx(row["path_length"], abs=0.05)


def test_one_program_runs_the_chunks_and_records_the_trajectories(tiny):
    """The full run compiles one program, recording K = 3 episodes of a chunk (the trajectory
    episodes 6-8, all in chunk 1), and asks for records only from the chunk that holds them."""
    _, _, run = tiny
    assert EVENTS == [("compiled", 3), ("run", 3, 0), ("run", 3, 3), ("run", 3, 0)]
    assert sorted(COMPILED) == [3] and run.compile_s == pytest.approx(COMPILED[3])


@pytest.mark.slow  # a long parity run; .ci/run runs it with -m slow
def test_trajectories_equal_the_record_everything_rollout(tiny):
    """The sweep's table, row for row, against ``make_rollout(..., trajectories=True)`` (every
    episode recorded, none picked) on the batch of chunk 1 as the sweep lays it out (episodes 5-9;
    the same layout, as XLA may round the last bit of a float differently at another batch size); its metrics equal the sweep's rows of the chunk. The sweep
    has no NLOS noise, so its program skips the NLOS wall count that the rollout makes."""
    import jax

    from bugjax._src.metrics import summarise
    from bugjax._src.rollout import mjx as R
    from bugjax._src.sweep import plan as P
    from bugjax._src.sweep import shard

    config, root, _ = tiny
    assert not config.nlos
    plan = P.flatten(config)
    chunk = P.chunk_ranges(len(plan), config.chunk_size)[1]
    traced = P.trajectory_rows(config, plan)
    assert traced.tolist() == [6, 7, 8] and set(traced) <= set(chunk)
    rows = shard.pad(np.arange(chunk.start, chunk.stop), config.chunk_size)
    arena_idx, algorithm, noise, seed, side, cparams = mjx_program.program_args(config, plan.take(rows))
    rollout = R.make_rollout(PROGRAMS.arenas(config), config.ticks, trajectories=True,
                             registry=mjx_program.program_registry(config))
    result = rollout(arena_idx, algorithm, noise, seed, side, cparams)
    records = jax.tree.map(lambda x: np.asarray(x)[traced - chunk.start], result.records)
    want = pd.DataFrame(backend.trajectory_table(config, traced, records))
    got = _trajectories(root / "full")
    assert len(got) == len(want) > 3 * 10
    pd.testing.assert_frame_equal(got, want, check_exact=True, check_dtype=False)
    metrics = jax.tree.map(lambda x: np.asarray(x)[:len(chunk)], result.metrics)
    arenas, idx = PROGRAMS.arenas(config), arena_idx[:len(chunk)]
    alone = pd.DataFrame(backend.metric_columns(summarise(metrics, arenas.optimal[idx], arenas.study_optimal[idx])))
    sweep = _episodes(root / "full").iloc[chunk.start:chunk.stop].reset_index(drop=True)
    pd.testing.assert_frame_equal(sweep[alone.columns], alone, check_exact=True, check_dtype=False)


def test_the_phases_of_a_run_add_up_to_its_time(tiny):
    """Each step of the full run is timed once, in order, and the steps hold what they name: the
    main compile inside ``compile``, the chunks' run inside ``chunks``, all within the call."""
    _, _, run = tiny
    assert list(run.phases) == ["setup", "arenas", "program", "compile", "chunks", "write", "trajectories"]
    assert set(run.phases) <= set(engine.PHASES) and min(run.phases.values()) >= 0
    assert run.phases["compile"] >= COMPILED[3] and run.phases["chunks"] >= run.wall_s
    assert sum(run.phases.values()) <= ELAPSED[0]


def test_trajectories_left_after_the_chunks_run_alone_alike(tiny, compile_log):
    """A folder whose chunks are all on disk but not its trajectories: the sweep's (cached) program
    runs the three trajectory episodes once more, for their records alone, and writes the full
    run's table; no chunk file is written again."""
    config, root, _ = tiny
    folder = root / "chunks-only"
    shutil.copytree(root / "full", folder)
    (folder / storage.TRAJECTORIES).unlink()
    chunks = {p.name: p.read_bytes() for p in (folder / storage.EPISODES).iterdir()}
    with compile_log() as events:
        again = engine.run(config, folder, progress=False, programs=PROGRAMS)
    assert (again.ran_chunks, again.compile_s, events) == ([], 0.0, [("run", 3, 3)])
    # one launch of the cached program: its run is "chunks" though no chunk is written
    assert list(again.phases) == ["setup", "arenas", "program", "compile", "chunks", "write", "trajectories"]
    assert again.phases["write"] < 0.01
    assert {p.name: p.read_bytes() for p in (folder / storage.EPISODES).iterdir()} == chunks
    pd.testing.assert_frame_equal(_trajectories(folder), _trajectories(root / "full"), check_exact=True)


def test_metrics_equal_the_single_episode_runner(tiny, lockstep):
    """MJX sweep rows against the MuJoCo C runner (``bugjax._src.rollout.run_episodes``, each
    episode as run alone, in conftest's lockstep batches) on the same episodes."""
    from bugjax._src.noise import make_noise
    from bugjax._src.sweep import arenas

    config, root, _ = tiny
    df = _episodes(root / "full")
    traj = _trajectories(root / "full")
    items = [(arenas.arena(config, row["arena_index"]), row["algorithm"],
              make_noise(row["odometry_sigma"], row["odometry_model"], row["p_fp"], row["p_fn"],
                         row["distance_sigma"], row["fp_model"]), int(row["seed"])) for _, row in df.iterrows()]
    runs = lockstep(items, ticks=config.ticks)
    for (_, row), res in zip(df.iterrows(), runs):
        ref = res.summary
        for key in ("success", "hit_count", "collision_count", "ticks", "unstable"):
            assert row[key] == ref[key], (row["episode"], key)
        if row["path_length"] == pytest.approx(ref["path_length"], rel=1e-3):
            assert row["final_distance"] == pytest.approx(ref["final_distance"], abs=1e-2), row["episode"]
            continue
        _branch_flip_at_a_threshold(traj[traj.episode == row["episode"]], res.records, row["episode"])


def _branch_flip_at_a_threshold(mjx, c, episode):
    """Paths that part by more than the bound are allowed only where the two controllers took
    different branches at one tick while both robots stood within 1 mm of each other (a reading on
    a threshold, float32 against float64), shown by the episode's recorded trajectory."""
    assert len(mjx), f"episode {episode}: paths differ and no trajectory was recorded to show where"
    modes = np.stack([np.asarray(c.mode), np.asarray(c.wf_mode)], 1)[: len(mjx)]
    differ = np.nonzero((mjx[["mode", "wf_mode"]].to_numpy() != modes).any(1))[0]
    assert len(differ), f"episode {episode}: paths differ though every tick took the same branch"
    tick = differ[0]
    apart = np.hypot(mjx.x.to_numpy()[tick - 1] - np.asarray(c.pose)[tick - 1, 0],
                     mjx.y.to_numpy()[tick - 1] - np.asarray(c.pose)[tick - 1, 1])
    assert apart < 1e-3, (episode, tick, apart)


def test_fp_model_flows_into_the_noise_params_and_the_rows(tiny):
    from bugjax._src.noise import FP_MODELS
    from bugjax._src.sweep import plan as P

    config, root, _ = tiny
    assert (_episodes(root / "full")["fp_model"] == "tick").all()
    mixed = toml_config.parse(tomllib.loads(TINY + '[[noise.points]]\np_fp = 0.05\nfp_model = "paper"\n'),
                              source="m.toml")
    plan = P.flatten(mixed)
    noise = mjx_program.noise_params(mixed, plan.noise)
    rows = P.labels(mixed, plan, np.arange(len(plan)))
    expected = np.array([mixed.noise[n].fp_model for n in plan.noise])
    assert set(expected) == {"tick", "paper"}
    np.testing.assert_array_equal(rows["fp_model"], expected)
    np.testing.assert_array_equal(noise.fp_model, [FP_MODELS[m] for m in expected])
    assert noise.fp_model.dtype == np.int32


def test_resume_after_interruption_gives_the_same_parquet(tiny):
    config, root, _ = tiny
    part = root / "part"
    built = PROGRAMS.compiles
    first = engine.run(config, part, progress=False, max_chunks=1, programs=PROGRAMS)
    assert first.ran_chunks == [0] and not (part / storage.TRAJECTORIES).exists()
    # a crash mid-write leaves a hidden temporary file; a damaged chunk must be redone
    (part / storage.EPISODES / ".part-00001.parquet.abc.tmp").write_bytes(b"half a chunk")
    (part / storage.EPISODES / "part-00002.parquet").write_bytes(b"not parquet")
    again = engine.run(config, part, progress=False, programs=PROGRAMS)
    assert again.skipped_chunks == [0] and again.ran_chunks == [1, 2] and again.compile_s == 0.0
    assert PROGRAMS.compiles == built  # the resumed runs took the programs the full run compiled
    pd.testing.assert_frame_equal(_episodes(part), _episodes(root / "full"))
    pd.testing.assert_frame_equal(_trajectories(part), _trajectories(root / "full"))
    assert engine.run(config, part, progress=False, programs=PROGRAMS).ran_chunks == []  # nothing left to do


def test_changed_config_is_refused_and_force_replaces(tiny, tmp_path):
    config, root, _ = tiny
    before = (root / "full" / storage.MANIFEST).read_text()
    changed = toml_config.parse({**tomllib.loads(TINY), "time_limit": 20.0}, source="changed.toml")
    with pytest.raises(BugjaxError, match=r"holds results of another config .* pass --force"):
        engine.run(changed, root / "full", progress=False)
    assert (root / "full" / storage.MANIFEST).read_text() == before
    # --force clears the old sweep's files when the new one starts
    folder = tmp_path / "f"
    storage.create(folder, engine.manifest(config))
    storage.write_trajectories(folder, {k: np.zeros(1) for k in storage.TRAJECTORY_SCHEMA.names}, {})
    assert storage.check(folder, engine.manifest(changed), force=True) == "replace"
    storage.create(folder, engine.manifest(changed), replace=True)
    assert not (folder / storage.TRAJECTORIES).exists()
    assert storage.read_manifest(folder)["config_hash"] == changed.hash


def test_resume_with_another_chunk_size_is_refused(tiny):
    config, root, _ = tiny
    other = toml_config.load(root / "tiny.toml", chunk_size=7)
    assert other.hash == config.hash
    with pytest.raises(BugjaxError, match="was run with chunk_size 5, this run asks for 7; pass --chunk-size 5"):
        engine.run(other, root / "full", progress=False)


@pytest.mark.slow  # minutes of CPU compile; run with -m slow
def test_sharded_equals_unsharded_bit_for_bit(tiny):
    """Four forced host devices (padding 5 -> 8 episodes per chunk) against the one-device run,
    the trajectory episodes' records gathered across the devices (one program)."""
    config, root, _ = tiny
    script = textwrap.dedent(f"""
        import jax
        assert len(jax.local_devices()) == 4
        from bugjax._src.sweep import engine, toml_config
        engine.run(toml_config.load({str(root / 'tiny.toml')!r}), {str(root / 'sharded')!r}, devices=4, progress=False)
    """)
    env = {**os.environ, "XLA_FLAGS": "--xla_force_host_platform_device_count=4", "JAX_PLATFORMS": "cpu"}
    subprocess.run([sys.executable, "-c", script], env=env, check=True, timeout=900, cwd=root)  # installed package
    info = storage.chunk_info(root / "sharded")
    assert {i["device"] for i in info} == {"4 x cpu"}
    pd.testing.assert_frame_equal(_episodes(root / "sharded"), _episodes(root / "full"), check_exact=True)
    pd.testing.assert_frame_equal(_trajectories(root / "sharded"), _trajectories(root / "full"), check_exact=True)


@pytest.mark.slow  # a long parity run; .ci/run runs it with -m slow
def test_mujoco_backend_matches_the_runner_and_mjx(tiny):
    config, root, _ = tiny
    mj = toml_config.load(root / "tiny.toml", backend="mujoco")
    assert mj.hash != config.hash  # results of different backends never mix
    engine.run(mj, root / "mujoco", devices=2, progress=False, max_chunks=1)
    ours, ref = _episodes(root / "mujoco"), _episodes(root / "full").iloc[:5]
    assert (ours["backend"] == "mujoco").all() and len(ours) == 5
    assert ours["success"].tolist() == ref["success"].tolist()
    assert ours["hit_count"].tolist() == ref["hit_count"].tolist()
    assert np.allclose(ours["path_length"], ref["path_length"], rtol=1e-3)


def test_bad_config_fails_before_any_compute(tmp_path, capsys):
    bad_arena = tmp_path / "arena.json"
    bad_arena.write_text('{"format": "bugjax-arena", "walls": []}')
    cases = {
        "negative noise": 'algorithms = ["com"]\n[arenas]\nseeds = [0]\n[noise]\nodometry_sigma = [-0.1]\n',
        "unknown algorithm": 'algorithms = ["bug3"]\n[arenas]\nseeds = [0]\n',
        "bad arena file": 'algorithms = ["com"]\n[arenas]\nfiles = ["arena.json"]\n',
        "ungeneratable arena": 'algorithms = ["com"]\n[arenas]\nseeds = [0]\nspec = { max_walls = 2 }\n',
    }
    import jax

    compiles = []
    jax.monitoring.register_event_duration_secs_listener(
        lambda event, _, **kw: compiles.append(event) if event == "/jax/core/compile/backend_compile_duration" else None)
    for name, text in cases.items():
        path = tmp_path / f"{name.replace(' ', '_')}.toml"
        path.write_text(text)
        out = tmp_path / f"out_{path.stem}"
        assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 2, name
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert err.startswith("bugjax sweep: error: "), (name, err)
        assert not out.exists(), name  # nothing written
    ok = tmp_path / "ok.toml"
    ok.write_text('algorithms = ["com"]\n[arenas]\nseeds = [0]\n')
    for flags, message in ((["--max-chunks", "0"], "--max-chunks must be >= 1"),
                           (["--max-chunks", "99999999999"], "--max-chunks must be <= 50000000"),
                           (["--devices", "0"], "--devices must be >= 1"),
                           (["--backend", "mujoco", "--devices", "100000"], "--devices must be <= "),
                           (["--chunk-size", "99999999"], "--chunk-size: must be in [1, 1048576]")):
        out = tmp_path / "out_flags"
        assert main(["sweep", str(ok), "--out", str(out), "--quiet", *flags]) == 2, flags
        err = capsys.readouterr().err.strip().splitlines()[-1]
        assert err.startswith("bugjax sweep: error: ") and message in err, (flags, err)
        assert not out.exists(), flags
    assert main(["reproduce", "--out", str(tmp_path / "r"), "--studies", str(ok), "--backend", "mujoco",
                 "--devices", "100000"]) == 2
    assert "--devices must be <= " in capsys.readouterr().err
    assert compiles == []  # and nothing compiled


def test_report_of_a_real_sweep(tiny, tmp_path):
    config, root, _ = tiny
    out = tmp_path / "report"
    assert main(["report", str(root / "full"), "--out", str(out), "--resamples", "200"]) == 0
    text = (out / "report.md").read_text()
    df = _episodes(root / "full")
    odo = df[(df["p_fp"] == 0) & (df["distance_sigma"] == 0)]
    for alg, rows in odo.groupby("algorithm"):
        rate = 100 * rows.loc[rows["odometry_sigma"] == 0.1, "success"].mean()
        name = {"com": "Com", "alg2": "Alg2"}[alg]
        assert f"| {name} | " in text and f" | {rate:.1f} (n=2)" in text.split(f"| {name} | ", 1)[1].split("\n")[0]
    assert (out / "figures" / "tiny_odometry.png").exists()
    assert main(["report", str(root / "full"), "--out", str(out)]) == 2  # exists: refused without --force


@pytest.mark.slow  # reproduce is run by the union tests of the default suite
def test_reproduce_runs_the_studies_and_the_report(tiny, tmp_path):
    """`bugjax reproduce` over a config file: one sub-folder per study plus the report."""
    _, root, _ = tiny
    out = tmp_path / "all"
    assert main(["reproduce", "--out", str(out), "--studies", str(root / "tiny.toml"), "--quiet"]) == 0
    pd.testing.assert_frame_equal(_episodes(out / "tiny"), _episodes(root / "full"))
    assert "## Fig. 11: Odometry drift (sweep `tiny`, 2 arenas" in (out / "report" / "report.md").read_text()
    # re-running resumes (nothing to do) and rewrites the derived report
    assert main(["reproduce", "--out", str(out), "--studies", str(root / "tiny.toml"), "--quiet"]) == 0


@pytest.mark.slow
def test_quick_sweep_and_report_end_to_end(tmp_path):
    """The embedded default: 20 arenas x 6 algorithms x 2 odometry levels (minutes on 2 cores)."""
    assert main(["reproduce", "--out", str(tmp_path), "--studies", "quick", "--quiet"]) == 0
    df = _episodes(tmp_path / "quick")
    assert len(df) == 240 and not df["unstable"].any()
    rate = df.groupby(["algorithm", "odometry_sigma"])["success"].mean()
    assert rate["wf", 0.0] <= 0.1  # the wall follower alone (almost) never reaches the target
    assert min(rate[a, 0.0] for a in ("com1", "bug2", "alg1", "alg2")) >= 0.7  # paper: ~90 %
    assert all(rate[a, 0.1] < rate[a, 0.0] for a in ("com1", "bug2", "alg1", "alg2"))
    findings = json.loads((tmp_path / "report" / "findings.json").read_text())
    assert findings["dist-com1-more"]["status"] == "not tested"  # quick has no distance study
