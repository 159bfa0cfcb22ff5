"""The sensor-noise axes in sweep configs, the result rows and `bugjax episode`: grids, hashing
(old configs keep their hashes, new values change them), one-line errors, the studies' configs."""

from __future__ import annotations

import textwrap
import tomllib
from pathlib import Path

import numpy as np
import pytest

from bugjax._src.cli import main
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import mjx_program, plan, toml_config

BASE = """
algorithms = ["com1", "alg2"]
[arenas]
seeds = { start = 0, count = 2 }
"""
EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"


def _parse(text):
    return toml_config.parse(tomllib.loads(textwrap.dedent(text)), source="t.toml")


def test_sensor_axes_form_a_grid_and_reach_the_rollout_and_the_rows():
    c = _parse(BASE + """
        [noise]
        range_sigma = [0.0, 0.05]
        range_dropout = [0.0, 0.1]
        [[noise.points]]
        nlos_bias = 0.5
        nlos_sigma = 0.2
        [[noise.points]]
        p_fp = 0.2
        fp_model = "aliasing"
        alias_scale = 0.3
    """)
    assert [(p.range_sigma, p.range_dropout) for p in c.noise[:4]] == [(0, 0), (0, 0.1), (0.05, 0), (0.05, 0.1)]
    assert (c.noise[4].nlos_bias, c.noise[4].nlos_sigma) == (0.5, 0.2)
    assert (c.noise[5].fp_model, c.noise[5].alias_scale) == ("aliasing", 0.3)
    p = plan.flatten(c)
    noise = mjx_program.noise_params(c, p.noise)
    rows = plan.labels(c, p, np.arange(len(p)))
    for field, column in (("range_sigma", "range_sigma"), ("range_dropout", "range_dropout"),
                          ("nlos_bias", "nlos_bias"), ("nlos_sigma", "nlos_sigma"), ("alias_scale", "alias_scale")):
        np.testing.assert_allclose(getattr(noise, field), rows[column], err_msg=field)
    assert set(np.asarray(noise.fp_model)[rows["fp_model"] == "aliasing"]) == {2}


def test_only_a_program_that_counts_nlos_walls_runs_nlos_noise():
    """A sweep without NLOS noise compiles a program that skips the wall count; that program
    refuses an NLOS sweep, while a counting program runs both."""
    import jax

    plain = _parse(BASE + "[noise]\np_fp = [0.0, 0.01]\n")
    nlos = _parse(BASE + "[noise]\nnlos_bias = [0.0, 0.5]\n")
    assert not plain.nlos and nlos.nlos
    programs = mjx_program.Programs()
    counting = programs.get(nlos, jax.devices()[:1])
    skipping = programs.get(plain, jax.devices()[:1])
    assert counting.nlos and not skipping.nlos and programs.compiles == 2
    assert counting.bound(plain) is counting
    with pytest.raises(ValueError, match="needs another program"):
        skipping.bound(nlos)


def test_hash_keeps_old_configs_and_tracks_every_new_value():
    plain = _parse(BASE + "[noise]\np_fp = [0.0, 0.01]\n")
    defaults = _parse(BASE + "[noise]\np_fp = [0.0, 0.01]\nrange_sigma = 0.0\nnlos_bias = 0.0\nalias_scale = 0.1\n")
    assert defaults.hash == plain.hash
    assert "range_sigma" not in plain.canonical()["noise"][0]
    seen = {plain.hash}
    for extra in ("range_sigma = 0.01", "range_dropout = 0.01", "range_spurious = 0.01", "nlos_bias = 0.1",
                  "nlos_sigma = 0.1", 'fp_model = "aliasing"', 'fp_model = "aliasing"\nalias_scale = 0.2'):
        h = _parse(BASE + f"[noise]\np_fp = [0.0, 0.01]\n{extra}\n").hash
        assert h not in seen, extra
        seen.add(h)


@pytest.mark.parametrize("extra, message", [
    ("range_sigma = -0.01", "noise.range_sigma: must be >= 0, got -0.01"),
    ("range_sigma = 3.0", "noise.range_sigma: must be <= 1, got 3"),
    ("range_dropout = 1.5", "noise.range_dropout: must be <= 1, got 1.5 (a probability is in [0, 1])"),
    ("range_spurious = [0.1, 0.1]", "noise.range_spurious: lists a value twice"),
    ("nlos_bias = 11.0", "noise.nlos_bias: must be <= 10, got 11"),
    ("nlos_sigma = -1.0", "noise.nlos_sigma: must be >= 0"),
    ("alias_scale = 0.0", "noise.alias_scale: must be >= 0.001, got 0"),
    ("nlos_bais = 0.1", "noise: unknown key 'nlos_bais' (did you mean 'nlos_bias'?)"),
    ('fp_model = "alising"', "unknown false-positive model 'alising' (did you mean 'aliasing'?)"),
])
def test_bad_sensor_axes_are_one_line_errors(extra, message):
    with pytest.raises(BugjaxError) as err:
        _parse(BASE + f"[noise]\n{extra}\n")
    assert "\n" not in str(err.value) and message in str(err.value)


def test_study_configs_hold_their_grids():
    rn = toml_config.load(str(EXPERIMENTS / "range_noise.toml"))
    assert set(rn.algorithms) == {"wf", "com", "com1", "bug2", "alg1", "alg2"}
    assert {p.range_sigma for p in rn.noise} > {0.0} and {p.range_dropout for p in rn.noise} > {0.0}
    assert {p.range_spurious for p in rn.noise} > {0.0}
    nlos = toml_config.load(str(EXPERIMENTS / "nlos.toml"))
    assert set(nlos.algorithms) == {"com1", "alg2"}
    assert any(p.nlos_bias > 0 for p in nlos.noise) and any(p.distance_sigma > 0 and p.nlos_bias == 0
                                                            for p in nlos.noise)
    alias = toml_config.load(str(EXPERIMENTS / "aliasing.toml"))
    assert set(alias.algorithms) == {"alg1", "alg2"}
    assert {p.fp_model for p in alias.noise} == {"aliasing", "tick"}


@pytest.mark.parametrize("extra, message", [
    (["--range-dropout", "2"], "range dropout rate must be a probability"),
    (["--range-sigma", "-0.1"], "range noise must be in [0, 1] m"),
    (["--nlos-bias", "20"], "NLOS bias per wall must be in [0, 10] m"),
    (["--alias-scale", "0"], "aliasing scale must be in"),
    (["--fp-model", "alias"], "did you mean 'aliasing'"),
])
def test_episode_options_refuse_bad_values_in_one_line(tmp_path, capsys, extra, message):
    out = tmp_path / "bad"
    assert main(["episode", "--seed", "0", "--algorithm", "alg2", "--out", str(out)] + extra) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err
    assert not out.exists()
