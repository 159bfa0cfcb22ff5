"""The bad-input corpus: every CLI command against a table of bad inputs.

Each case runs ``bugjax._src.cli.main(argv)`` in-process and asserts exit status 2, exactly one line
on stderr that names the offending input, and nothing written or changed under the case's folder
(a pre-existing output folder ``out/`` holds a sentinel file; every file's mtime is compared). Every
input is one that validation catches before any XLA compile, so the whole table runs in seconds.
Noise flags are looked up at test time (``_flag``), so renamed flags keep their cases.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import socket
import sys
import types
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from bugjax._src.cli import main
from bugjax._src.cli import episode as episode_cli
from bugjax._src.control import network
from bugjax._src.sweep import storage

DATA = Path(__file__).parent / "data"
PLUGINS = DATA / "bad_plugins"
MAPS = DATA / "maps"


def _flag(*names: str) -> str:
    """The first of ``names`` that ``bugjax episode`` has (flags renamed over time keep their case)."""
    p = argparse.ArgumentParser()
    episode_cli.register(p)
    for n in names:
        if n in p._option_string_actions:
            return n
    raise AssertionError(f"bugjax episode has none of {names}")


@dataclasses.dataclass(frozen=True)
class Case:
    id: str
    argv: tuple  # "{tmp}", "{out}", "{plugins}", "{maps}", "{etc_passwd}" are filled in; callables get tmp
    needle: str | tuple  # a substring the stderr line must hold (the offending input); a tuple: any of them


def C(id, needle, *argv):
    return Case(id, argv, needle)


EP = ("episode", "--seed", "0", "--out", "{tmp}/ep")  # a new folder that must stay absent
EP_ALG = EP + ("--algorithm", "com")
SW = ("--out", "{out}")
REP = ("--out", "{tmp}/rep")

CASES = [
    # --- the four inputs ---
    C("plugin-wrong-shape", "leave returned bool[3], expected bool[]",
      *EP, "--algorithm", "{plugins}/wrong_shape.py:WrongShape"),
    C("plugin-raises", "algorithm raises ({plugins}/raises.py): hook leave raised RuntimeError: boom",
      *EP, "--algorithm", "{plugins}/raises.py:Raises"),
    C("plugin-path-etc-passwd", "passwd: not a .py file", *EP, "--algorithm", "{etc_passwd}:X"),
    C("report-truncated-chunk", "part-00001.parquet is corrupt", "report", "{tmp}/truncated", *REP),
    # --- plug-ins ---
    C("plugin-wrong-arc", "leave_arc returned float32[2], expected (float32[], float32[])",
      *EP, "--algorithm", "{plugins}/wrong_arc.py:WrongArc"),
    C("plugin-float-leave", "leave returned float32[], expected bool[]",
      *EP, "--algorithm", "{plugins}/float_leave.py:FloatLeave"),
    C("plugin-bad-track", "track returned {'best': float32[]}", *EP, "--algorithm", "{plugins}/bad_track.py:BadTrack"),
    C("plugin-syntax-error", "syntax_error.py: syntax error at line 3", *EP,
      "--algorithm", "{plugins}/syntax_error.py:X"),
    C("plugin-import-raises", "import_error.py: importing it raised ImportError", *EP,
      "--algorithm", "{plugins}/import_error.py:X"),
    C("plugin-missing-name", "has no attribute 'Nope'", *EP, "--algorithm", "{plugins}/wrong_shape.py:Nope"),
    C("plugin-builtin-name", "name 'com' is a built-in", *EP, "--algorithm", "{plugins}/builtin_name.py:Com"),
    C("plugin-not-a-spec", "NotASpec: is a dict", *EP, "--algorithm", "{plugins}/not_a_spec.py:NotASpec"),
    C("plugin-missing-file", "nowhere.py: no such file", *EP, "--algorithm", "{tmp}/nowhere.py:X"),
    C("plugin-folder", "bad_plugins: is a folder", *EP, "--algorithm", "{plugins}:X"),
    C("plugin-yaml", "house.yaml: not a .py file", *EP, "--algorithm", "{maps}/house.yaml:X"),
    C("plugin-no-attr-name", "algorithm reference", *EP, "--algorithm", "{plugins}/raises.py:"),
    # --- episode ---
    C("episode-unknown-algorithm", "'bugg2'", *EP, "--algorithm", "bugg2"),
    C("episode-unknown-backend", "'cuda'", *EP_ALG, "--backend", "cuda"),
    C("episode-unknown-side", "'up'", *EP_ALG, "--side", "up"),
    C("episode-time-limit-nan", "--time-limit", *EP_ALG, "--time-limit", "nan"),
    C("episode-time-limit-inf", "--time-limit", *EP_ALG, "--time-limit", "inf"),
    C("episode-time-limit-huge", "--time-limit", *EP_ALG, "--time-limit", "1e12"),
    C("episode-time-limit-negative", "--time-limit", *EP_ALG, "--time-limit", "-5"),
    C("episode-negative-episode-seed", "--episode-seed", *EP_ALG, "--episode-seed", "-1"),
    C("episode-negative-seed", "--seed", "episode", "--seed", "-3", "--out", "{tmp}/ep", "--algorithm", "com"),
    C("episode-huge-seed", "--seed", "episode", "--seed", str(2**40), "--out", "{tmp}/ep", "--algorithm", "com"),
    C("episode-unknown-robot", "'tank'", *EP_ALG, "--robot", "tank"),
    C("episode-encoders-planar", "--odometry-model encoders", *EP_ALG, "--odometry-model", "encoders"),
    C("episode-unknown-odometry-model", "warp", *EP_ALG, "--odometry-model", "warp"),
    C("episode-unknown-fp-model", "sometimes", *EP_ALG, "--fp-model", "sometimes"),
    C("episode-fp-above-one", ("2.0", "p_fp", "p-fp", "false-positive"), *EP_ALG, lambda: _flag("--fp", "--p-fp"), "2"),
    C("episode-fn-nan", ("nan", "p_fn", "p-fn"), *EP_ALG, lambda: _flag("--fn", "--p-fn"), "nan"),
    C("episode-odometry-noise-nan", "nan", *EP_ALG, lambda: _flag("--odometry-sigma", "--odometry-noise"), "nan"),
    C("episode-odometry-noise-negative", "-0.1", *EP_ALG, lambda: _flag("--odometry-sigma", "--odometry-noise"),
      "-0.1"),
    C("episode-distance-noise-inf", "inf", *EP_ALG, lambda: _flag("--distance-sigma", "--distance-noise"), "inf"),
    C("episode-range-noise-huge", ("50", "range"), *EP_ALG, lambda: _flag("--range-sigma", "--range-noise"), "50"),
    C("episode-dropout-above-one", ("1.5", "dropout"), *EP_ALG, lambda: _flag("--range-dropout"), "1.5"),
    C("episode-nlos-bias-huge", ("1000", "nlos"), *EP_ALG, lambda: _flag("--nlos-bias"), "1000"),
    C("episode-alias-scale-zero", ("aliasing scale", "alias"), *EP_ALG, lambda: _flag("--alias-scale"), "0"),
    C("episode-floor-friction-zero", ("floor friction", "friction"), *EP_ALG, lambda: _flag("--floor-friction"), "0"),
    C("episode-size-huge", "--size", *EP_ALG, "--size", "1e9"),
    C("episode-size-nan", "--size", *EP_ALG, "--size", "nan"),
    C("episode-boxes-huge", "--boxes", *EP_ALG, "--boxes", "100000"),
    C("episode-missing-arena", "nowhere.json", "episode", "--arena", "{tmp}/nowhere.json", "--algorithm", "com",
      "--out", "{tmp}/ep"),
    C("episode-binary-arena", "binary.json", "episode", "--arena", "{tmp}/binary.json", "--algorithm", "com",
      "--out", "{tmp}/ep"),
    C("episode-out-not-empty", "out", "episode", "--seed", "0", "--algorithm", "com", "--out", "{out}"),
    C("episode-missing-required", "--algorithm", "episode", "--seed", "0", "--out", "{tmp}/ep"),
    C("episode-rerun-exists", "old.rrd already exists", *EP_ALG, "--rerun", "{tmp}/old.rrd"),
    C("episode-rerun-unwritable", "sentinel.txt is not a writable folder", *EP_ALG,
      "--rerun", "{out}/sentinel.txt/ep.rrd"),
    C("episode-rerun-a-folder", "is a folder", *EP_ALG, "--rerun", "{tmp}/folder.rrd"),
    C("episode-rerun-not-rrd", "must end in .rrd", *EP_ALG, "--rerun", "{tmp}/ep.mp4"),
    # --- arena ---
    C("arena-neither-seed-nor-map", "--seed", "arena", *SW),
    C("arena-negative-seed", "--seed", "arena", "--seed", "-1", *SW),
    C("arena-count-zero", "--count", "arena", "--seed", "0", "--count", "0", *SW),
    C("arena-count-huge", "--count", "arena", "--seed", "0", "--count", "1000000000", *SW),
    C("arena-size-inf", "--size", "arena", "--seed", "0", "--size", "inf", *SW),
    C("arena-max-walls-zero", "--max-walls", "arena", "--seed", "0", "--max-walls", "0", *SW),
    C("arena-negative-boxes", "--boxes", "arena", "--seed", "0", "--boxes", "-1", *SW),
    C("arena-missing-map", "nowhere.yaml", "arena", "--from-map", "{tmp}/nowhere.yaml", *SW),
    C("arena-binary-map", "binary.yaml", "arena", "--from-map", "{tmp}/binary.yaml", *SW),
    C("arena-map-and-count", "--count", "arena", "--from-map", "{maps}/house.yaml", "--count", "3", *SW),
    C("arena-out-is-a-file", "sentinel.txt", "arena", "--seed", "0", "--out", "{out}/sentinel.txt"),
    C("arena-unknown-mesh", "invalid choice", "arena", "--seed", "0", "--mesh", "fbx", *SW),
    # --- sweep ---
    C("sweep-missing-config", "nowhere.toml", "sweep", "{tmp}/nowhere.toml", *SW),
    C("sweep-unknown-builtin", "quik", "sweep", "quik", *SW),
    C("sweep-binary-toml", "binary.toml", "sweep", "{tmp}/binary.toml", *SW),
    C("sweep-toml-syntax", "syntax.toml", "sweep", "{tmp}/syntax.toml", *SW),
    C("sweep-unknown-key", "colour", "sweep", "{tmp}/unknown_key.toml", *SW),
    C("sweep-unknown-algorithm", "bugg2", "sweep", "{tmp}/unknown_algorithm.toml", *SW),
    C("sweep-plugin-wrong-shape", "leave returned bool[3]", "sweep", "{tmp}/plugin_shape.toml", *SW),
    C("sweep-plugin-raises", "hook leave raised RuntimeError: boom", "sweep", "{tmp}/plugin_raises.toml", *SW),
    C("sweep-time-limit-huge", "time_limit", "sweep", "{tmp}/time_limit.toml", *SW),
    C("sweep-time-limit-nan", "time_limit", "sweep", "{tmp}/time_limit_nan.toml", *SW),
    C("sweep-negative-seed", "seeds", "sweep", "{tmp}/negative_seed.toml", *SW),
    C("sweep-huge-count", "count", "sweep", "{tmp}/huge_count.toml", *SW),
    C("sweep-noise-negative", "odometry_sigma", "sweep", "{tmp}/noise_negative.toml", *SW),
    C("sweep-p-fp-above-one", "p_fp", "sweep", "{tmp}/p_fp.toml", *SW),
    C("sweep-unknown-robot", "tank", "sweep", "{tmp}/robot.toml", *SW),
    C("sweep-unknown-length-metric", "studdy", "sweep", "{tmp}/length_metric.toml", *SW),
    C("sweep-study-length-off-grid", "length_metric: 'study'", "sweep", "{tmp}/study_length_size.toml", *SW),
    C("sweep-control-period-zero", "control_period", "sweep", "{tmp}/control_period.toml", *SW),
    C("sweep-chunk-size-zero", "--chunk-size", "sweep", "quick", "--chunk-size", "0", *SW),
    C("sweep-chunk-size-word", "--chunk-size", "sweep", "quick", "--chunk-size", "lots", *SW),
    C("sweep-max-chunks-negative", "--max-chunks", "sweep", "quick", "--max-chunks", "-1", *SW),
    C("sweep-devices-zero", "--devices", "sweep", "quick", "--devices", "0", *SW),
    C("sweep-unknown-backend", "invalid choice", "sweep", "quick", "--backend", "cuda", *SW),
    C("sweep-out-holds-a-non-json-manifest", "not_json/manifest.json: not JSON", "sweep", "quick", "--out",
      "{tmp}/not_json"),
    C("sweep-out-holds-another-config", "holds results of another config", "sweep", "quick", "--out",
      "{tmp}/truncated"),
    C("sweep-out-holds-another-format", "table format 99", "sweep", "quick", "--out", "{tmp}/format99"),
    # --- report ---
    C("report-missing-folder", "nowhere", "report", "{tmp}/nowhere", *REP),
    C("report-not-a-sweep", "holds no sweep", "report", "{out}", *REP),
    C("report-manifest-not-json", "manifest.json: not JSON", "report", "{tmp}/not_json", *REP),
    C("report-manifest-binary", "manifest.json: unreadable manifest", "report", "{tmp}/binary_manifest", *REP),
    C("report-manifest-a-list", "not a bugjax sweep manifest", "report", "{tmp}/list_manifest", *REP),
    C("report-other-format", "table format 99", "report", "{tmp}/format99", *REP),
    C("report-chunk-other-format", "part-00000.parquet is a table of format 7", "report", "{tmp}/chunk_format7", *REP),
    C("report-foreign-chunk", "part-00000.parquet is not a bugjax episode table", "report", "{tmp}/foreign", *REP),
    C("report-no-chunks", "no episode results", "report", "{tmp}/no_chunks", *REP),
    C("explore-missing-folder", "nowhere", "explore", "{tmp}/nowhere", "--no-browser"),
    C("explore-not-a-sweep", "holds no sweep", "explore", "{out}", "--no-browser"),
    C("explore-manifest-not-json", "manifest.json: not JSON", "explore", "{tmp}/not_json", "--no-browser"),
    C("explore-other-code-version", ("code version unversioned", "--allow-other-versions"), "explore",
      "{tmp}/unversioned", "--no-browser"),
    C("explore-port-range", "--port", "explore", "{tmp}/unversioned", "--port", "70000", "--no-browser"),
    C("explore-port-in-use", "in use", "explore", "{tmp}/unversioned", "--allow-other-versions", "--no-browser",
      "--port", lambda: str(_taken_port())),
    C("explore-html-exists", "sentinel.txt exists", "explore", "{tmp}/unversioned", "--allow-other-versions",
      "--html", "{out}/sentinel.txt"),
    C("explore-html-no-folder", "does not exist", "explore", "{tmp}/unversioned", "--allow-other-versions",
      "--html", "{tmp}/nowhere/overview.html"),
    C("report-resamples-huge", "--resamples", "report", "{tmp}/truncated", *REP, "--resamples", "1000000000"),
    C("report-negative-seed", "--seed", "report", "{tmp}/truncated", *REP, "--seed", "-1"),
    C("report-out-exists", "exists", "report", "{tmp}/truncated", "--out", "{out}"),
    # --- reproduce ---
    C("reproduce-unknown-study", "fig99", "reproduce", *SW, "--studies", "fig99"),
    C("reproduce-binary-toml", "binary.toml", "reproduce", *SW, "--studies", "{tmp}/binary.toml"),
    C("reproduce-same-name-twice", "share the name", "reproduce", *SW, "--studies", "quick", "quick"),
    C("reproduce-batch-zero", "--batch", "reproduce", *SW, "--batch", "0"),
    C("reproduce-devices-zero", "--devices", "reproduce", *SW, "--studies", "quick", "--devices", "0"),
    C("reproduce-chunk-size-negative", "--chunk-size", "reproduce", *SW, "--studies", "quick", "--chunk-size", "-4"),
    C("reproduce-missing-out", "--out", "reproduce", "--studies", "quick"),
    # --- demo ---
    C("demo-unknown-config", "quik", "demo", *SW, "--config", "quik"),
    C("demo-binary-toml", "binary.toml", "demo", *SW, "--config", "{tmp}/binary.toml"),
    C("demo-unknown-key", "colour", "demo", *SW, "--config", "{tmp}/unknown_key.toml"),
    C("demo-plugin-raises", "hook leave raised RuntimeError: boom", "demo", *SW, "--config", "{tmp}/plugin_raises.toml"),
    # --- bench ---
    C("bench-unknown-target", "physix", "bench", "physix"),
    C("bench-ticks-negative", "--ticks", "bench", "physics", "--ticks", "-1"),
    C("bench-ticks-huge", "--ticks", "bench", "physics", "--ticks", "1000000000"),
    C("bench-arenas-zero", "--arenas", "bench", "physics", "--arenas", "0"),
    C("bench-batch-word", "--batch", "bench", "physics", "--batch", "8,lots"),
    C("bench-batch-huge", "--batch", "bench", "physics", "--batch", str(2**30)),
    C("bench-unknown-rays", "laser", "bench", "physics", "--rays", "laser"),
    # --- train, and the policy algorithm in a sweep ---
    C("train-missing-config", "nowhere.toml", "train", "{tmp}/nowhere.toml", "--out", "{tmp}/tr"),
    C("train-unknown-strategy", "open_ess", "train", "{tmp}/train_strategy.toml", "--out", "{tmp}/tr"),
    C("train-odd-population", "population", "train", "{tmp}/train_population.toml", "--out", "{tmp}/tr"),
    C("train-unknown-architecture", "lstm", "train", "{tmp}/train_arch.toml", "--out", "{tmp}/tr"),
    C("train-on-test-arenas", "are test arenas of test_study.toml", "train", "{tmp}/train_overlap.toml",
      "--out", "{tmp}/tr"),
    C("train-resume-nothing", "--resume", "train", "{tmp}/train_ok.toml", "--out", "{tmp}/tr", "--resume"),
    C("train-generations-zero", "--generations", "train", "{tmp}/train_ok.toml", "--out", "{tmp}/tr",
      "--generations", "0"),
    C("sweep-policy-without-checkpoint", "needs its checkpoint", "sweep", "{tmp}/policy.toml", *SW),
    C("sweep-policy-on-its-training-arenas", "trained on 1 of this sweep's arenas", "sweep", "{tmp}/policy.toml",
      "--set", "policy.checkpoint={tmp}/trained_on_0.npz", *SW),
    C("episode-policy-without-checkpoint", "needs its checkpoint", *EP, "--algorithm", "policy"),
    C("episode-policy-checkpoint-missing", "none.npz", *EP, "--algorithm", "policy", "--set",
      "policy.checkpoint={tmp}/none.npz"),
    C("sweep-policy-checkpoint-missing", "none.npz", "sweep", "{tmp}/policy.toml", "--set",
      "policy.checkpoint={tmp}/none.npz", *SW),
    C("sweep-policy-not-a-checkpoint", "not a bugjax policy checkpoint", "sweep", "{tmp}/policy.toml", "--set",
      "policy.checkpoint={tmp}/binary.json", *SW),
    # --- the command line itself ---
    C("unknown-command", "invalid choice", "fly"),
]


_SOCKETS = []  # ports held for the explore-port-in-use case


def _taken_port() -> int:
    """A port on 127.0.0.1 that this process listens on (so `bugjax explore` cannot)."""
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    s.listen()
    _SOCKETS.append(s)
    return s.getsockname()[1]


def _toml(tmp: Path, name: str, text: str) -> None:
    (tmp / name).write_text(text)


def _sweep_folder(root: Path, manifest=None, chunks=2) -> Path:
    """A small sweep folder written through ``storage`` (rows of zeros): ``chunks`` chunks of 2 rows."""
    manifest = manifest or {"format": storage.FORMAT, "config_hash": "h", "name": "quick", "n_episodes": 2 * chunks,
                            "config": {}}
    storage.create(root, manifest)
    for i in range(chunks):
        cols = {}
        for f in storage.SCHEMA:
            if pa.types.is_string(f.type):
                cols[f.name] = np.array([""] * 2, object)
            elif pa.types.is_boolean(f.type):
                cols[f.name] = np.zeros(2, bool)
            elif pa.types.is_integer(f.type):
                cols[f.name] = np.arange(2 * i, 2 * i + 2)
            else:
                cols[f.name] = np.zeros(2)
        storage.write_chunk(root, i, cols, {"config_hash": "h"})
    return root


def _materials(tmp: Path) -> None:
    """The bad files the cases name, under ``tmp``."""
    (tmp / "out").mkdir()
    (tmp / "out" / "sentinel.txt").write_text("keep me\n")
    (tmp / "old.rrd").write_bytes(b"an earlier recording")
    (tmp / "folder.rrd").mkdir()
    binary = bytes(range(256)) * 4
    for name in ("binary.json", "binary.yaml", "binary.toml"):
        (tmp / name).write_bytes(binary)
    base = 'name = "bad"\nalgorithms = ["com"]\n[arenas]\nseeds = [0]\n'
    _toml(tmp, "syntax.toml", 'name = "bad\nalgorithms = [\n')
    _toml(tmp, "unknown_key.toml", base.replace('name = "bad"\n', 'name = "bad"\ncolour = "red"\n'))
    _toml(tmp, "unknown_algorithm.toml", base.replace('["com"]', '["com", "bugg2"]'))
    _toml(tmp, "plugin_shape.toml", base.replace('["com"]', f'["{PLUGINS}/wrong_shape.py:WrongShape"]'))
    _toml(tmp, "plugin_raises.toml", base.replace('["com"]', f'["{PLUGINS}/raises.py:Raises"]'))
    _toml(tmp, "time_limit.toml", base + "")
    (tmp / "time_limit.toml").write_text(base.replace('algorithms', 'time_limit = 1e12\nalgorithms'))
    (tmp / "time_limit_nan.toml").write_text(base.replace('algorithms', 'time_limit = nan\nalgorithms'))
    _toml(tmp, "negative_seed.toml", base + "[episodes]\nseeds = [-1]\n")
    _toml(tmp, "huge_count.toml", base.replace("seeds = [0]", "seeds = { start = 0, count = 2000000000 }"))
    _toml(tmp, "noise_negative.toml", base + "[noise]\nodometry_sigma = [-1.0]\n")
    _toml(tmp, "p_fp.toml", base + "[noise]\np_fp = [2.0]\n")
    _toml(tmp, "robot.toml", base.replace('algorithms', 'robot = "tank"\nalgorithms'))
    _toml(tmp, "length_metric.toml", base.replace('algorithms', 'length_metric = "studdy"\nalgorithms'))
    _toml(tmp, "study_length_size.toml",
          base.replace('algorithms', 'length_metric = "study"\nalgorithms') + "sizes = [10.0]\n")
    _toml(tmp, "control_period.toml", base + "[control]\ncontrol_period = 0\n")
    train = ('name = "t"\n[arenas]\nseeds = { start = 100, count = 4 }\n[strategy]\npopulation = 8\n')
    _toml(tmp, "train_ok.toml", train)
    _toml(tmp, "train_strategy.toml", train + 'name = "open_ess"\n')
    _toml(tmp, "train_population.toml", train.replace("population = 8", "population = 7"))
    _toml(tmp, "train_arch.toml", train + '[policy]\narchitecture = "lstm"\n')
    _toml(tmp, "test_study.toml", 'name = "s"\nalgorithms = ["com"]\n[arenas]\nseeds = { start = 102, count = 3 }\n')
    _toml(tmp, "train_overlap.toml", 'test_config = "test_study.toml"\n' + train)
    _toml(tmp, "policy.toml", base.replace('["com"]', '["com", "policy"]'))
    np.savez(tmp / "trained_on_0.npz", **{k: np.zeros(v, np.float32) for k, v in network.shapes("mlp", 4).items()},
             meta=np.asarray(json.dumps({"format": "bugjax-policy/1", "architecture": "mlp", "hidden": 4,
                                         "observation": network.OBS_SPEC, "training": {"train_seeds": [0]}})))
    # sweep folders for `report`
    t = _sweep_folder(tmp / "truncated")
    chunk = storage.chunk_path(t, 1)
    chunk.write_bytes(chunk.read_bytes()[:200])
    for name, text in (("not_json", b"{not json"), ("binary_manifest", binary), ("list_manifest", b"[1, 2]\n"),
                       ("format99", json.dumps({"format": 99, "config_hash": "h", "name": "q",
                                                "n_episodes": 1}).encode())):
        (tmp / name).mkdir()
        (tmp / name / storage.MANIFEST).write_bytes(text)
    f = _sweep_folder(tmp / "foreign", chunks=1)
    pq.write_table(pa.table({"x": [1, 2]}), storage.chunk_path(f, 0))
    c7 = _sweep_folder(tmp / "chunk_format7", chunks=1)
    table = pq.read_table(storage.chunk_path(c7, 0))
    pq.write_table(table.replace_schema_metadata({"config_hash": "h", "format": "7"}), storage.chunk_path(c7, 0))
    _sweep_folder(tmp / "no_chunks", chunks=0)
    _sweep_folder(tmp / "unversioned", chunks=1)  # chunks without a code version (`explore` refuses them)


def _snapshot(root: Path) -> dict:
    return {str(p.relative_to(root)): (p.stat().st_mtime_ns, p.stat().st_size) if p.is_file() else None
            for p in sorted(root.rglob("*"))}


def _fill(arg, tmp: Path) -> str:
    if callable(arg):
        arg = arg()
    for key, value in (("{tmp}", tmp), ("{out}", tmp / "out"), ("{plugins}", PLUGINS), ("{maps}", MAPS),
                       ("{etc_passwd}", os.path.relpath("/etc/passwd", tmp))):
        arg = arg.replace(key, str(value))
    return arg


@pytest.fixture(scope="module")
def materials(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bad_input")
    _materials(tmp)
    return tmp


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_input_is_one_line_and_exit_2(case, materials, capsys, monkeypatch):
    tmp = materials
    monkeypatch.chdir(tmp)  # default output folders (out/<name>, bugjax-demo) land here, in the snapshot
    monkeypatch.setattr(sys, "dont_write_bytecode", True)  # no __pycache__ beside the plug-ins
    argv = [_fill(a, tmp) for a in case.argv]
    needles = [_fill(n, tmp) for n in (case.needle if isinstance(case.needle, tuple) else (case.needle,))]
    before = _snapshot(tmp)
    capsys.readouterr()
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's usage errors (one line, exit 2: cli._Parser)
        code = exc.code
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert code == 2, (argv, captured.err[-2000:])
    assert len(lines) == 1, (argv, captured.err[-2000:])
    assert any(n in lines[0] for n in needles), (needles, lines[0])
    assert _snapshot(tmp) == before, "the command wrote or changed files"


@pytest.mark.parametrize("installed", ["nothing", "another-rerun"])
def test_episode_rerun_without_the_sdk_says_how_to_install_it(installed, materials, capsys, monkeypatch):
    # None: `import rerun` raises ImportError, as when not installed; a bare module: PyPI's other `rerun`
    fake = None if installed == "nothing" else types.ModuleType("rerun")
    if fake is not None:
        fake.__file__ = f"{materials}/rerun/__init__.py"
    monkeypatch.setitem(sys.modules, "rerun", fake)
    before = _snapshot(materials)
    capsys.readouterr()
    code = main(["episode", "--seed", "0", "--algorithm", "com", "--out", f"{materials}/ep",
                 "--rerun", f"{materials}/new.rrd"])
    lines = capsys.readouterr().err.splitlines()
    assert code == 2 and len(lines) == 1 and "pip install 'bugjax[rerun]'" in lines[0], lines
    assert _snapshot(materials) == before


def test_the_corpus_is_large_and_covers_every_command():
    assert len(CASES) >= 60 and len({c.id for c in CASES}) == len(CASES)
    commands = {c.argv[0] for c in CASES}
    assert {"demo", "arena", "episode", "sweep", "report", "reproduce", "bench", "train", "explore"} <= commands
