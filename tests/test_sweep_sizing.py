"""``chunk_size = "auto"`` (``bugjax._src.sweep.sizing``): the chunk the device's memory holds, measured
from the compiled program, with the same table as any other chunk size; an explicit chunk that
does not fit and bad values are refused in one line.

The device's limit is faked with ``$BUGJAX_MEMORY_LIMIT`` at what the reference program (a's
chunk of 5, tests/data/union/a.toml) needs, so 5 episodes fit and its 16 do not.
"""

import math
import tomllib
from pathlib import Path

import pandas as pd
import pytest

from bugjax._src.cli import main
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import engine, shard, sizing, storage, toml_config

DATA = Path(__file__).parent / "data" / "union"


@pytest.fixture(scope="module")
def reference(tmp_path_factory, sweep_programs):
    """a.toml run with its chunk of 5, and the bytes its compiled program needs (recording the 3
    trajectory episodes its third chunk holds)."""
    root = tmp_path_factory.mktemp("sizing")
    config = toml_config.load(DATA / "a.toml")
    engine.run(config, root / "ref", progress=False, programs=sweep_programs)
    program = sweep_programs.get(config, shard.local_devices(), 3)
    assert program.compiled is not None
    return config, root, sizing.program_bytes(program.compiled)


def _untracked():
    """a.toml without its trajectories (same hash; a program recording no episodes): only the chunks
    are sized, and its table equals the reference's, whose program recorded 3 episodes a chunk."""
    data = tomllib.loads((DATA / "a.toml").read_text())
    del data["trajectories"]
    return toml_config.parse(data, source=str(DATA / "a.toml"), chunk_size="auto")


def _table(folder):
    return storage.read_episodes(folder).drop(columns=["chunk"])


@pytest.mark.slow  # a sizing probe's compile; .ci/run runs it with -m slow
def test_auto_takes_every_episode_when_the_device_holds_them(reference, tmp_path, capsys, sweep_programs):
    config, root, _ = reference
    auto = toml_config.load(DATA / "a.toml", chunk_size="auto")
    assert auto.hash == config.hash  # the layout is not hashed
    run = engine.run(auto, tmp_path / "auto", progress=False, programs=sweep_programs)
    assert run.chunk_size == 16 and run.ran_chunks == [0]
    manifest = storage.read_manifest(tmp_path / "auto")
    assert manifest["chunk_size"] == 16 and manifest["n_chunks"] == 1
    record = manifest["chunk_sizing"]
    assert record["probes"][0][0] == 16 and record["limit_source"] == "physical memory"
    assert "a: chunk size auto -> 16 episodes, " in capsys.readouterr().err
    # the probe is the program that runs: its compile is the run's compile, not the sizing's
    assert run.phases["compile"] >= run.compile_s > 0 and run.phases["program"] > 0
    pd.testing.assert_frame_equal(_table(tmp_path / "auto"), _table(root / "ref"), check_exact=True)


@pytest.mark.slow  # compiles the program at a second size; .ci/run runs it with -m slow
def test_auto_under_a_small_memory_limit_takes_a_smaller_chunk(reference, tmp_path, monkeypatch, sweep_programs):
    config, root, five = reference
    limit = math.ceil(five / sizing.SAFETY) + 1  # 5 episodes fit within the safety share
    monkeypatch.setenv(sizing.ENV, str(limit))
    auto = _untracked()
    assert auto.hash == config.hash
    run = engine.run(auto, tmp_path / "small", progress=False, programs=sweep_programs)
    record = storage.read_manifest(tmp_path / "small")["chunk_sizing"]
    probes = dict(map(tuple, record["probes"]))
    assert probes[16] > sizing.SAFETY * limit  # the whole sweep did not fit ...
    assert run.chunk_size in (4, 5) and probes[run.chunk_size] <= sizing.SAFETY * limit  # ... the chosen chunk does
    assert record["chunk_size"] == run.chunk_size and record["limit_bytes"] == limit
    assert record["limit_source"] == f"${sizing.ENV}" and record["fixed_bytes"] is not None
    assert len(storage.chunk_info(tmp_path / "small")) == math.ceil(16 / run.chunk_size)
    pd.testing.assert_frame_equal(_table(tmp_path / "small"), _table(root / "ref"), check_exact=True)


def test_auto_resumes_with_the_chunk_size_on_disk(reference, tmp_path, sweep_programs):
    config, root, _ = reference
    engine.run(config, tmp_path / "part", progress=False, max_chunks=1, programs=sweep_programs)
    run = engine.run(toml_config.load(DATA / "a.toml", chunk_size="auto"), tmp_path / "part", progress=False,
                     programs=sweep_programs)
    assert run.chunk_size == 5 and run.skipped_chunks == [0] and run.ran_chunks == [1, 2, 3]
    assert run.sizing is None  # nothing measured: the layout on disk decides
    pd.testing.assert_frame_equal(storage.read_episodes(tmp_path / "part"), storage.read_episodes(root / "ref"))


def test_an_explicit_chunk_too_big_for_the_device_is_refused_before_writing(reference, tmp_path, monkeypatch,
                                                                             sweep_programs):
    config, _, five = reference
    monkeypatch.setenv(sizing.ENV, str(five // 2))
    with pytest.raises(BugjaxError) as err:
        engine.run(config, tmp_path / "big", progress=False, programs=sweep_programs)  # compiled already: checked again
    message = str(err.value)
    assert message.startswith("--chunk-size 5: the compiled program needs ") and "\n" not in message
    most = int(message.split("use at most about ")[1].split()[0])
    assert 1 <= most < 5 and message.endswith("or --chunk-size auto")
    assert not (tmp_path / "big").exists()


def test_bad_chunk_sizes_are_one_line_errors(tmp_path, capsys, monkeypatch):
    ok = tmp_path / "ok.toml"
    ok.write_text('algorithms = ["com"]\n[arenas]\nseeds = [0]\n')
    cases = [(["sweep", str(ok), "--chunk-size", value], f"--chunk-size: {why}")
             for value, why in (("big", 'must be an integer in [1, 1048576] or "auto", got \'big\''),
                                ("0", "must be in [1, 1048576], got 0"), ("-3", "must be in [1, 1048576], got -3"))]
    for value, why in (('"big"', 'must be an integer in [1, 1048576] or "auto", got \'big\''),
                       ("0", "must be in [1, 1048576], got 0"), ("-1", "must be in [1, 1048576], got -1")):
        path = tmp_path / f"c{len(cases)}.toml"
        path.write_text(f"chunk_size = {value}\n" + ok.read_text())
        cases.append((["sweep", str(path)], f"chunk_size: {why}"))
    cases.append((["reproduce", "--studies", str(ok), "--batch", "many"], "--batch: must be an integer in "))
    for argv, message in cases:
        out = tmp_path / "out"
        argv = [*argv, "--out", str(out), "--quiet"]
        assert main(argv) == 2, argv
        lines = capsys.readouterr().err.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith(f"bugjax {argv[0]}: error: ") and message in lines[0], lines
        assert not out.exists()
    monkeypatch.setenv(sizing.ENV, "lots")
    assert main(["sweep", str(ok), "--chunk-size", "auto", "--out", str(tmp_path / "env"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == f"bugjax sweep: error: ${sizing.ENV} must be a positive number of bytes, got 'lots'; unset " \
                      "it to use the device's own limit"
    assert not (tmp_path / "env").exists()


def test_auto_sizes_a_config_before_its_chunk_size_is_known():
    auto = toml_config.load(DATA / "a.toml", chunk_size="auto")
    assert auto.auto_chunk and engine.manifest(auto)["chunk_size"] == "auto" and engine.manifest(auto)["n_chunks"] is None
    with pytest.raises(ValueError, match="chunk_size is still auto"):
        auto.n_chunks
    # The shipped studies keep theirs: the launch, not the chunk, is sized to the device.
    assert toml_config.load("fig11_odometry").chunk_size == 1000 and toml_config.load("quick").chunk_size == 120
    assert toml_config.load("scale").chunk_size == 10_000 and toml_config.load("scale").n_episodes == 600_000


def test_a_launch_holds_the_fewest_equal_batches_of_at_most_most(monkeypatch):
    """600,000 episodes at most 131,072 a launch: 5 launches of 120,000, the first probe the one that
    runs when it fits; when it does not, the line through two probes picks the largest that fits."""
    monkeypatch.setenv(sizing.ENV, str(10 ** 12))
    devices = shard.local_devices()
    measured = []

    def measure(batch):
        measured.append(batch)
        return 1_000_000 + 20_000 * batch

    chosen = sizing.choose(measure, 600_000, devices, most=sizing.LAUNCH_MOST)
    assert chosen.chunk_size == 120_000 and measured == [120_000]
    measured.clear()
    limit = int((1_000_000 + 20_000 * 50_000) / sizing.SAFETY)
    monkeypatch.setenv(sizing.ENV, str(limit))
    chosen = sizing.choose(measure, 600_000, devices, most=sizing.LAUNCH_MOST)
    assert measured[0] == 120_000 and 49_990 <= chosen.chunk_size <= 50_000 and chosen.fixed == 1_000_000
    assert dict(chosen.probes)[chosen.chunk_size] <= sizing.SAFETY * limit
