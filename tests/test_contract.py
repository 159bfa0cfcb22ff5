"""The plug-in contract (``bugjax._src.control.contract``): every built-in satisfies it, and a spec
that breaks it is refused in one line naming the algorithm, its file and the hook."""

import dataclasses

import jax.numpy as jnp
import pytest

from bugjax._src.control import contract
from bugjax._src.control.registry import BUILTIN, HOOK_OUTPUTS, _HOOK_DTYPES
from bugjax._src.errors import BugjaxError


def test_the_14_builtins_satisfy_the_contract():
    assert len(BUILTIN.specs) == 14
    for spec in BUILTIN.specs:
        assert contract.check(spec, f"algorithm {spec.name}") is spec


def test_every_hook_declares_an_output_and_its_cast_dtype():
    assert set(HOOK_OUTPUTS) == set(_HOOK_DTYPES)
    assert _HOOK_DTYPES["leave_arc"] == jnp.float32 and _HOOK_DTYPES["hit_side"] == jnp.int32


def _boom(*_):
    raise RuntimeError("boom")


@pytest.mark.parametrize("change, message", [
    (dict(leave=lambda p, st, obs, ctx: jnp.ones(3, bool)), "leave returned bool[3], expected bool[]"),
    (dict(leave=lambda p, st, obs, ctx: obs.distance), "leave returned float32[], expected bool[]"),
    (dict(leave_arc=lambda p: jnp.zeros(2)), r"leave_arc returned float32[2], expected (float32[], float32[])"),
    (dict(motion_to_goal=lambda p, st, obs: (1.0,)), "motion_to_goal returned (float32[]), expected"),
    (dict(hit_side=lambda p, st, obs, known: st.side * 1.0), "hit_side returned float32[], expected int32[]"),
    (dict(stop=lambda p, st, obs, f: None), "stop returned NoneType, expected bool[]"),
    (dict(turn_back=_boom), "hook turn_back raised RuntimeError: boom"),
    (dict(hit=lambda p, f: jnp.ones(2) + jnp.ones(3)), "hook hit raised TypeError"),
    (dict(extra={"n": ((), "int32")}, init_extra=lambda s, t: {"m": jnp.int32(0)}),
     "init_extra returned {'m': int32[]}, expected {'n': int32[]}"),
    (dict(extra={"n": ((), "int32")}, init_extra=lambda s, t: {"n": jnp.int32(0)},
          track=lambda p, st, obs, f: {"n": jnp.zeros(2, jnp.int32)}), "track returned {'n': int32[2]}"),
])
def test_a_broken_hook_is_one_line_naming_algorithm_file_and_hook(change, message):
    spec = dataclasses.replace(BUILTIN.spec("com"), name="mine", **change)
    with pytest.raises(BugjaxError) as err:
        contract.check(spec, "algorithm mine (./mine.py)")
    text = str(err.value)
    assert text.startswith("algorithm mine (./mine.py): ") and message in text and "\n" not in text


def test_python_scalars_and_tracks_returning_none_are_accepted():
    spec = dataclasses.replace(BUILTIN.spec("com"), name="mine", leave=lambda p, st, obs, ctx: True,
                               motion_to_goal=lambda p, st, obs: (0.3, 0), extra={"n": ((), "int32")},
                               init_extra=lambda s, t: {"n": jnp.int32(0)}, track=lambda p, st, obs, f: None)
    assert contract.check(spec, "mine") is spec


def test_debug_shows_the_rules_own_traceback(tmp_path):
    from pathlib import Path

    from bugjax._src.cli import main

    plugin = Path(__file__).parent / "data" / "bad_plugins" / "raises.py"
    with pytest.raises(BugjaxError, match="hook leave raised RuntimeError: boom") as err:
        main(["--debug", "episode", "--seed", "0", "--algorithm", f"{plugin}:Raises", "--out", str(tmp_path / "ep")])
    assert isinstance(err.value.__cause__, RuntimeError) and not (tmp_path / "ep").exists()


def test_a_rule_reads_its_declared_parameters_from_the_abstract_params():
    from bugjax._src.control.spec import Param

    spec = dataclasses.replace(BUILTIN.spec("com"), name="mine", params=(Param("radius", 3.0, 0.0, 10.0, "m"),),
                               leave=lambda p, st, obs, ctx: ctx.free & (obs.distance < p.algo["mine"]["radius"]))
    assert contract.check(spec, "mine") is spec
