"""The six algorithms reproduce, bit for bit, episodes recorded before the controller was split
into one module per algorithm.

``tests/data/golden/episodes.csv`` is the sweep engine's table of ``golden.toml`` (MJX on CPU)
and ``mujoco.json`` the MuJoCo C backend's episodes, both from the code as it stood before the
split. The MJX sweep also runs the README's user algorithm in the same compiled program, so the
built-ins' rows must not change when a user algorithm joins them.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

DATA = Path(__file__).parent / "data"
GOLDEN = DATA / "golden"
KEYS = ["arena_seed", "algorithm", "odometry_sigma", "p_fp", "p_fn", "distance_sigma", "seed"]


def test_mujoco_episodes_match_the_recorded_ones(lockstep):
    from bugjax._src.noise import make_noise
    from envgen.generate import generate

    wants = json.loads((GOLDEN / "mujoco.json").read_text())
    arenas = {seed: generate(seed=seed) for seed in {w["seed"] for w in wants}}
    noisy = make_noise(0.05, "heading", 0.02, 0.3, 0.5)
    # run together in lockstep, each as run alone
    runs = lockstep([(arenas[w["seed"]], w["algorithm"], noisy if w["seed"] == 1 else None, 3) for w in wants],
                    ticks=400)
    for want, r in zip(wants, runs):
        got = dict(ticks=len(r.records.tick), success=bool(r.summary["success"]),
                   path_length=float(r.summary["path_length"]), hits=int(r.summary["hit_count"]),
                   final_pose=[float(v) for v in np.asarray(r.records.pose[-1], np.float32)],
                   events=[int(v) for v in np.asarray(r.records.event)], n_hits=int(r.records.n_hits[-1]))
        assert got == {k: want[k] for k in got}, (want["seed"], want["algorithm"])


@pytest.mark.slow
def test_mjx_sweep_matches_the_recorded_table_with_a_user_algorithm_beside(tmp_path):
    from bugjax._src.sweep import engine, toml_config

    text = (GOLDEN / "golden.toml").read_text()
    user = (DATA / "user_algorithm" / "near_com.py").resolve()
    text = text.replace('"alg2"]', f'"alg2", "{user}:NearCom"]').replace("chunk_size = 36", "chunk_size = 42")
    (tmp_path / "golden.toml").write_text(text)
    config = toml_config.load(str(tmp_path / "golden.toml"))
    assert config.algorithms[-1] == "near_com" and config.n_chunks == 1
    engine.run(config, tmp_path / "out", progress=False)
    got = pd.read_parquet(tmp_path / "out" / "episodes.parquet")
    want = pd.read_csv(GOLDEN / "episodes.csv")
    assert (got["algorithm"] == "near_com").sum() == 6
    merged = want.merge(got, on=KEYS, suffixes=("_want", "_got"), validate="one_to_one")
    assert len(merged) == len(want) == 36
    for col in [c for c in want.columns if c not in KEYS]:
        a, b = merged[f"{col}_want"].to_numpy(), merged[f"{col}_got"].to_numpy()
        same = (a == b) | (pd.isna(a) & pd.isna(b))
        assert same.all(), (col, merged.loc[~same, KEYS].to_dict("records"))
