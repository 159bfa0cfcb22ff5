"""Several sweeps as one program (``bugjax._src.sweep.union``, ``bugjax reproduce``) against each sweep run
alone with the engine: the same table episode for episode, however the union is batched, resumed
or not, and which sweeps may share a program at all.

``a`` and ``b`` (tests/data/union) differ in noise axis, algorithms and ``[control]``; ``b``'s one
arena is ``a``'s second, so the union's arenas are ``a``'s and its program at ``a``'s batch is
``a``'s own program (compiled once, in the session's ``sweep_programs``).
"""

import json
import re
import shutil
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from bugjax._src.cli.reproduce import reproduce
from bugjax._src.sweep import engine, storage, toml_config, union

DATA = Path(__file__).parent / "data" / "union"


@pytest.fixture(scope="module")
def alone(tmp_path_factory, sweep_programs):
    """Each sweep run alone by the engine: the reference tables."""
    root = tmp_path_factory.mktemp("alone")
    configs = [toml_config.load(DATA / "a.toml"), toml_config.load(DATA / "b.toml")]
    for c in configs:
        engine.run(c, root / c.name, progress=False, programs=sweep_programs)
    return configs, root


def _same_tables(out: Path, ref: Path, names=("a", "b"), same_batch: bool = True) -> None:
    """The episode tables equal bit for bit, and a's trajectory table too when its episodes were
    recorded at the batch size they ran at alone (``same_batch``); at another batch size XLA may
    round the last bit of a recorded float differently (the measured distance), so then the
    integer columns are equal and the floats within a few float32 ulps."""
    for name in names:
        pd.testing.assert_frame_equal(storage.read_episodes(out / name), storage.read_episodes(ref / name),
                                      check_exact=True)
    assert storage.read_manifest(out / "a")["config_hash"] == storage.read_manifest(ref / "a")["config_hash"]
    got, want = (pd.read_parquet(d / "a" / storage.TRAJECTORIES) for d in (out, ref))
    if same_batch:
        pd.testing.assert_frame_equal(got, want, check_exact=True)
        return
    floats = [c for c in want.columns if want[c].dtype.kind == "f"]
    pd.testing.assert_frame_equal(got.drop(columns=floats), want.drop(columns=floats), check_exact=True)
    pd.testing.assert_frame_equal(got[floats], want[floats], check_exact=False, rtol=1e-6, atol=1e-6)


def test_groups_join_sweeps_that_differ_only_in_per_episode_values(alone):
    configs, _ = alone
    a, b = configs
    text = (DATA / "a.toml").read_text()
    longer = toml_config.parse({**tomllib.loads(text), "name": "longer", "time_limit": 20.0}, source="longer.toml")
    mujoco = toml_config.parse({**tomllib.loads(text), "name": "cpu", "backend": "mujoco"}, source="cpu.toml")
    pillars = toml_config.parse({**tomllib.loads(text), "name": "pillars",
                                 "arenas": {"seeds": [0, 1], "spec": {"pillars": 2}}}, source="pillars.toml")
    groups, notes = union.groups([a, longer, b, mujoco, pillars])
    assert groups == [[0, 2], [1], [3], [4]]
    assert notes == [
        "longer: runs on its own (its program differs from a's in its time limit)",
        "cpu: runs on its own (backend mujoco: MuJoCo C workers run each sweep apart)",
        "pillars: runs on its own (its program differs from a's in its arena model sizes)",
    ]


def test_union_writes_each_sweep_as_it_runs_alone(alone, tmp_path, capsys, sweep_programs, compile_log):
    configs, ref = alone
    built = sweep_programs.compiles
    # on a CPU the union's batch is the largest chunk size of the sweeps: a's 5
    with compile_log() as events:
        reproduce([str(DATA / "a.toml"), str(DATA / "b.toml")], tmp_path, progress=False, resamples=200,
                  programs=sweep_programs)
    # the union dispatches to a's and b's algorithms: one program of its own, recording K = 3 episodes of a
    # batch (a's trajectory episodes 12-15: three in the third batch, one in the fourth)
    assert sweep_programs.compiles == built + 1
    assert events == [("compiled", 3), ("run", 3, 0), ("run", 3, 0), ("run", 3, 3), ("run", 3, 1)]
    _same_tables(tmp_path, ref)
    err = capsys.readouterr().err
    assert "union of a, b: 20 episodes as one program in 4 batches of 5, " in err
    assert "b: ran 4 episodes in 2 chunks in the union; 0 chunks resumed, 0 left" in err
    steps = re.search(r"union of a, b: [\d.]+ s in the engine: (.*)", err).group(1)
    assert [step.rsplit(" ", 2)[0] for step in steps.split(", ")] == [
        "setup", "arenas", "program", "compile", "chunks", "write", "trajectories"]
    before = re.search(r"reproduce: [\d.]+ s before the sweeps: (.*)", err).group(1)  # the arenas, the grouping
    assert [step.rsplit(" ", 2)[0] for step in before.split(", ")] == ["arenas", "program"]
    for name, chunks in (("a", [5, 5, 5, 1]), ("b", [3, 1])):
        folder = tmp_path / name
        files = sorted(p.name for p in (folder / storage.EPISODES).iterdir())
        assert files == [f"part-{i:05d}.parquet" for i in range(len(chunks))]  # the engine's layout
        assert [len(pd.read_parquet(folder / storage.EPISODES / f)) for f in files] == chunks
        infos = storage.chunk_info(folder)
        assert {json.loads(i["union"])["sweeps"] == ["a", "b"] for i in infos} == {True}
        assert len({i["run_id"] for i in infos}) == 1
    assert (tmp_path / "report" / "report.md").exists()


@pytest.mark.slow  # a second union compile; the union's tables are checked at the chunk batch by the default suite
def test_union_in_other_batches_gives_the_same_tables(alone, tmp_path, sweep_programs):
    _, ref = alone
    configs = [toml_config.load(DATA / "a.toml"), toml_config.load(DATA / "b.toml")]
    run = union.run(configs, [tmp_path / c.name for c in configs], progress=False, batch="auto",
                    programs=sweep_programs)
    assert (run.batch, run.batches, run.episodes) == (20, 1, 20)  # the machine holds all: one batch
    assert run.sizing.probes[0][0] == 20 and storage.read_manifest(tmp_path / "a")["chunk_size"] == 5
    _same_tables(tmp_path, ref, same_batch=False)  # a's trajectories recorded in a batch of 20, alone of 5


def test_union_resumes_a_partly_done_sweep(alone, tmp_path, sweep_programs):
    _, ref = alone
    configs = [toml_config.load(DATA / "a.toml"), toml_config.load(DATA / "b.toml")]
    outs = [tmp_path / c.name for c in configs]
    engine.run(configs[0], outs[0], progress=False, max_chunks=1, programs=sweep_programs)
    first = (outs[0] / storage.EPISODES / "part-00000.parquet").read_bytes()
    run = union.run(configs, outs, progress=False, batch=5, programs=sweep_programs)
    assert run.episodes == 11 + 4  # only the episodes of chunks not on disk
    a, b = run.runs
    assert (a.skipped_chunks, sorted(a.ran_chunks), a.ran_episodes) == ([0], [1, 2, 3], 11)
    assert (b.skipped_chunks, sorted(b.ran_chunks)) == ([], [0, 1])
    assert (outs[0] / storage.EPISODES / "part-00000.parquet").read_bytes() == first  # not rewritten
    _same_tables(tmp_path, ref)
    again = union.run(configs, outs, progress=False, batch=5, programs=sweep_programs)
    assert again.episodes == 0 and [r.ran_chunks for r in again.runs] == [[], []]


def test_union_records_the_trajectories_of_a_sweep_whose_chunks_are_done(alone, tmp_path, sweep_programs,
                                                                        compile_log):
    """a's chunks all on disk, its table deleted, b fresh: a's four trajectory episodes run after b's
    episodes (batches [b0-b3, a12], [a13-a15]) in the cached program, for their records alone; a's chunk
    files stay as they were."""
    _, ref = alone
    configs = [toml_config.load(DATA / "a.toml"), toml_config.load(DATA / "b.toml")]
    outs = [tmp_path / c.name for c in configs]
    shutil.copytree(ref / "a", outs[0])
    (outs[0] / storage.TRAJECTORIES).unlink()
    chunks = {p.name: p.read_bytes() for p in (outs[0] / storage.EPISODES).iterdir()}
    with compile_log() as events:
        run = union.run(configs, outs, progress=False, batch=5, programs=sweep_programs)
    assert [e for e in events if e[0] == "run"] == [("run", 3, 1), ("run", 3, 3)]
    assert (run.episodes, run.batches) == (4 + 4, 2)
    a, b = run.runs
    assert (a.ran_chunks, a.ran_episodes, sorted(b.ran_chunks)) == ([], 0, [0, 1])
    assert {p.name: p.read_bytes() for p in (outs[0] / storage.EPISODES).iterdir()} == chunks
    _same_tables(tmp_path, ref)


def test_union_arena_rows_point_at_each_sweeps_own_arenas(alone):
    """Host side: b's episodes run in the union's row of b's arena (a's arena 1)."""
    configs, _ = alone
    a, b = configs
    pairs = list(dict.fromkeys((r, c.spec) for c in configs for r in c.arenas))
    assert pairs == [(r, a.spec) for r in a.arenas]
    from bugjax._src.sweep import plan as P

    members = [union.Member(c, Path("."), {}, "new", np.array([pairs.index((r, c.spec)) for r in c.arenas]),
                            P.flatten(c)) for c in configs]
    who = np.array([0, 1, 1])
    episodes = np.array([15, 0, 3])
    arena, algorithm, noise, seed, _, control = union._args(members, who, episodes, 4)
    assert arena.tolist() == [1, 1, 1, 1]  # a's episode 15 is in its arena 1; b's only arena is that one
    ids = b.registry.ids
    assert algorithm.tolist() == [ids["alg2"], ids["alg2"], ids["bug2"], ids["bug2"]]
    assert np.allclose(noise.p_fp, [0.0, 0.0, 0.05, 0.05]) and np.allclose(noise.odometry_sigma, [0.1, 0, 0, 0])
    assert seed.tolist() == [1, 0, 0, 0]
    assert np.allclose(control.corner_reach, [a.control_params().corner_reach, 0.8, 0.8, 0.8])
