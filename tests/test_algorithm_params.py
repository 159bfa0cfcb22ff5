"""An algorithm's own parameters (``AlgorithmSpec.params``): declared by a plug-in, set and swept by
a config's ``[control.<algorithm>]`` table or ``--set``, carried per episode into the MJX program,
recorded in the table's ``params`` column and in the config hash."""

from __future__ import annotations

import dataclasses
import json
import tomllib

import pytest

from bugjax._src.cli.options import parse_sets
from bugjax._src.control.registry import _check
from bugjax._src.control.spec import Param, algo_params
from bugjax._src.control.user import load
from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import engine, mjx_program, storage, toml_config

PLUGIN = '''
from bugjax._src.control import AlgorithmSpec
from bugjax._src.control.spec import Param


def leave(params, state, obs, ctx):
    return ctx.free & (obs.distance < Reach.param(params, "reach"))


def leave_arc(params):
    return params.leave_straight_com, params.leave_radius_com


Reach = AlgorithmSpec(name="reach", leave=leave, leave_arc=leave_arc,
                      params=(Param("reach", 3.0, 0.0, 1000.0, "leave within this distance of the target, m"),))
'''

TINY = """
name = "params"
algorithms = ["com", "./reach.py:Reach"]
time_limit = 40.0
chunk_size = 16

[arenas]
seeds = [0, 1]

[control.reach]
reach = [0.0, 1000.0]
"""

PROGRAMS = mjx_program.Programs()


def config_of(folder, text=TINY):
    return toml_config.parse(tomllib.loads(text), source=str(folder / "c.toml"), base=folder)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    root = tmp_path_factory.mktemp("params")
    (root / "reach.py").write_text(PLUGIN)
    return root


@pytest.fixture(scope="module")
def table(folder):
    config = config_of(folder)
    engine.run(config, folder / "out", progress=False, programs=PROGRAMS)
    return config, storage.read_episodes(folder / "out")


def test_a_swept_parameter_lands_in_the_table_and_changes_the_episodes(table):
    config, df = table
    assert config.n_episodes == 2 * 3 and len(df) == 6  # com once, reach once per value
    reach = df[df.algorithm == "reach"]
    values = sorted(json.loads(p)["reach"] for p in reach.params)
    assert values == [0.0, 0.0, 1000.0, 1000.0]
    assert set(df[df.algorithm == "com"].params) == {"{}"}
    cols = ["arena_index", "success", "path_length", "hit_count", "ticks"]
    com = df[df.algorithm == "com"].sort_values("arena_index")[cols].reset_index(drop=True)
    for value, want_com in ((1000.0, True), (0.0, False)):
        rows = reach[[json.loads(p)["reach"] == value for p in reach.params]].sort_values("arena_index")
        same = rows[cols].reset_index(drop=True).equals(com)
        assert same == want_com, value  # a huge reach is Com; a reach of 0 never leaves
    never = reach[[json.loads(p)["reach"] == 0.0 for p in reach.params]]
    assert not never.success.any()


def test_the_hash_follows_the_values(folder):
    base = config_of(folder)
    other = config_of(folder, TINY.replace("[0.0, 1000.0]", "[0.0, 999.0]"))
    fixed = config_of(folder, TINY.replace("[0.0, 1000.0]", "2.0"))
    assert len({base.hash, other.hash, fixed.hash}) == 3
    assert fixed.n_episodes == 4 and fixed.algo == (("reach", "reach", (2.0,)),)
    assert toml_config.with_params(fixed, parse_sets(["reach.reach=7"])).algo == (("reach", "reach", (7.0,)),)


@pytest.mark.parametrize("table_text, message", [
    ("[control.reach]\nreach = -1.0\n", r"reach.reach must be a number in \[0, 1000\]"),
    ("[control.reach]\nreech = 1.0\n", r"unknown parameter of algorithm reach 'reech' \(did you mean 'reach'\?\)"),
    ("[control.com]\nradius = 1.0\n", "algorithm com declares no parameters"),
    ("[control.nope]\nradius = 1.0\n", "is not one of the sweep's algorithms"),
])
def test_bad_values_and_names_are_one_line_errors(folder, table_text, message):
    text = TINY.split("[control.reach]")[0] + table_text
    with pytest.raises(BugjaxError, match=message) as exc:
        config_of(folder, text)
    assert "\n" not in str(exc.value)


def test_cli_set_and_spec_checks(folder):
    with pytest.raises(BugjaxError, match="expected ALGORITHM.PARAM=VALUE"):
        parse_sets(["reach=1"])
    spec = load("./reach.py:Reach", folder)
    assert float(algo_params([spec], {("reach", "reach"): 5.0})["reach"]["reach"]) == 5.0
    with pytest.raises(BugjaxError, match=r"must be a number in \[0, 1000\]"):
        algo_params([spec], {("reach", "reach"): 2000.0})
    bad = dataclasses.replace(spec, params=(Param("x", 5.0, 0.0, 1.0),))
    with pytest.raises(BugjaxError, match="default"):
        _check(bad, "bad")
