"""The ``policy`` algorithm: checkpoints, configs, and a sweep running a policy beside a bug.

A checkpoint round-trips (weights, architecture, observation spec, training config); a changed
observation spec or weights that do not fit the architecture are one-line errors; a sweep
config names the checkpoint in ``[control.policy]`` (or ``--set``), its hash follows the
file's content, and ``bugjax sweep`` runs the policy and Com in one program into one table.
"""

import dataclasses
import json

import jax
import numpy as np
import pyarrow.parquet as pq
import pytest

from bugjax._src.cli import main
from bugjax._src.control import checkpoint, network
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import toml_config

TRAINING = {"name": "unit", "strategy": "open_es", "population": 8}


def _config(tmp_path, ckpt="policy.npz", algorithms='["com", "policy"]'):
    text = f"""name = "pol"
algorithms = {algorithms}
time_limit = 20.0
chunk_size = 4
[arenas]
seeds = {{ start = 0, count = 2 }}
[noise]
odometry_sigma = [0.0, 0.1]
"""
    if ckpt is not None:
        text += f'[control.policy]\ncheckpoint = "{ckpt}"\n'
    path = tmp_path / "pol.toml"
    path.write_text(text)
    return path


@pytest.fixture()
def ckpt(tmp_path):
    w = network.init(jax.random.PRNGKey(1), "gru", 6)
    return checkpoint.save(tmp_path / "policy.npz", w, TRAINING, {"generation": 4}), w


def test_checkpoint_round_trip(ckpt):
    path, w = ckpt
    c = checkpoint.load(path)
    assert (c.architecture, c.hidden, c.training, c.progress) == ("gru", 6, TRAINING, {"generation": 4})
    assert c.observation == network.OBS_SPEC and set(c.weights) == set(w)
    for k in w:
        np.testing.assert_array_equal(c.weights[k], np.asarray(w[k]))


def _rewrite(path, meta=None, **arrays):
    with np.load(path) as d:
        data = {k: d[k] for k in d.files}
    if meta is not None:
        data["meta"] = np.asarray(json.dumps(meta(json.loads(str(data["meta"])))))
    data.update(arrays)
    np.savez(path, **data)


@pytest.mark.parametrize("change, message", [
    (dict(meta=lambda m: {**m, "observation": {**m["observation"], "distance_scale": 5.0}}),
     "observation spec .* differs from this bugjax's"),
    (dict(meta=lambda m: {**m, "architecture": "lstm"}), "architecture must be one of"),
    (dict(w_h=np.zeros((6, 3), np.float32)), "do not fit a gru of 6 units"),
    (dict(meta=lambda m: {**m, "format": "other/9"}), "format 'other/9'"),
])
def test_a_checkpoint_that_does_not_match_is_a_one_line_error(ckpt, change, message):
    path, _ = ckpt
    _rewrite(path, **change)
    with pytest.raises(BugjaxError, match=message) as err:
        checkpoint.load(path)
    assert "\n" not in str(err.value)


def test_not_a_checkpoint(tmp_path):
    (tmp_path / "x.npz").write_text("hello")
    with pytest.raises(BugjaxError, match="not a bugjax policy checkpoint"):
        checkpoint.load(tmp_path / "x.npz")


def test_config_names_the_checkpoint_and_its_content_enters_the_hash(tmp_path, ckpt):
    hashed = toml_config.load(_config(tmp_path))
    before = hashed.hash
    np.testing.assert_array_equal(hashed.control_params().algo["policy"]["w_out"], np.asarray(ckpt[1]["w_out"]))
    new = network.init(jax.random.PRNGKey(2), "gru", 6)
    checkpoint.save(ckpt[0], new, TRAINING)
    with pytest.raises(BugjaxError, match="changed since the config was read"):
        hashed.control_params()  # what would run is not what the config hashed
    again = toml_config.load(_config(tmp_path))
    assert again.hash != before
    np.testing.assert_array_equal(again.control_params().algo["policy"]["w_out"], np.asarray(new["w_out"]))


def test_a_sweep_of_policy_needs_its_checkpoint(tmp_path):
    config = toml_config.load(_config(tmp_path, ckpt=None))
    with pytest.raises(BugjaxError, match=r"algorithm policy needs its checkpoint: set \[control.policy\]"):
        _ = config.hash


@pytest.mark.slow  # a compile (about a minute on 2 cores); tests/test_env.py has the program's parity
def test_cli_runs_policy_and_com_in_one_sweep_table(tmp_path, ckpt):
    cfg = _config(tmp_path, ckpt=None)
    out = tmp_path / "out"
    assert main(["sweep", str(cfg), "--out", str(out), "--quiet", "--set", f"policy.checkpoint={ckpt[0]}"]) == 0
    table = pq.read_table(out / "episodes.parquet").to_pandas()
    assert sorted(table.algorithm.unique()) == ["com", "policy"]
    assert len(table) == 2 * 2 * 2
    manifest = json.loads((out / "manifest.json").read_text())
    assert "policy.checkpoint" in json.dumps(manifest)


def test_an_explorer_replay_of_a_policy_row_runs_the_sweeps_checkpoint(tmp_path, ckpt):
    from bugjax._src.explore import replay
    from bugjax._src.sweep.config import NoisePoint
    from bugjax._src.sweep.manifest import manifest

    config = toml_config.load(_config(tmp_path))
    man = json.loads(json.dumps(manifest(config)))  # as read back from manifest.json
    noise = dataclasses.asdict(NoisePoint())
    row = {"algorithm": "policy", "arena_index": 0, "arena_seed": 0, "control": json.dumps(config.control_values()),
           "params": "{}", "seed": 0, "robot": "planar", "episode": 0, **noise}
    got = replay.settings(man, row).control.algo["policy"]
    for k, v in ckpt[1].items():
        np.testing.assert_array_equal(got[k], np.asarray(v))
    record = json.loads(json.dumps(replay.settings(man, row).record()))  # summary.json: the file, not its arrays
    assert record["files"]["policy.checkpoint"]["path"] == str(ckpt[0])
    assert len(record["files"]["policy.checkpoint"]["sha256"]) == 64
    assert all(isinstance(v, float) for v in record["params"].values())
    moved = tmp_path / "sweep" / "training"
    moved.mkdir(parents=True)
    ckpt[0].rename(moved / ckpt[0].name)  # the sweep folder came from another machine, its checkpoint in it
    got = replay.settings(man, row, near=(moved,)).control.algo["policy"]
    np.testing.assert_array_equal(got["w_out"], np.asarray(ckpt[1]["w_out"]))
    checkpoint.save(moved / ckpt[0].name, network.init(jax.random.PRNGKey(5), "gru", 6), TRAINING)
    with pytest.raises(BugjaxError, match="changed since the config was read"):
        replay.settings(man, row, near=(moved,))


def test_a_policy_is_never_scored_on_its_training_arenas(tmp_path):
    w = network.init(jax.random.PRNGKey(1), "mlp", 4)
    checkpoint.save(tmp_path / "policy.npz", w, {"train_seeds": {"start": 1, "count": 3}})
    with pytest.raises(BugjaxError, match=r"trained on 1 of this sweep's arenas \(first seed 1\)"):
        toml_config.load(_config(tmp_path))
    checkpoint.save(tmp_path / "other.npz", w, {"train_seeds": [5, 9]})
    config = toml_config.load(_config(tmp_path, ckpt="other.npz"))  # seeds 0 and 1: disjoint
    with pytest.raises(BugjaxError, match="first seed 1"):
        toml_config.with_params(config, {("policy", "checkpoint"): str(tmp_path / "policy.npz")})
