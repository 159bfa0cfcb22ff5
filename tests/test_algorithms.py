"""The algorithm registry and user-written algorithms: ids and sides validated where they enter,
the README's example (``tests/data/user_algorithm/near_com.py``) loaded from its file and run in
the same compiled step as the built-ins, one-line errors for a broken user module."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax._src import robot
from bugjax._src.control import (
    BUILTIN,
    AlgorithmSpec,
    ControlParams,
    init_state,
    make_obs,
    step,
    user,
)
from bugjax._src.control import state as S
from bugjax._src.errors import BugjaxError

DATA = Path(__file__).parent / "data" / "user_algorithm"
EXAMPLE = DATA / "near_com.py"
README = Path(__file__).parent.parent / "README.md"
START, TARGET = np.array([0.0, 0.0]), np.array([10.0, 0.0])
KEY = jax.random.PRNGKey(0)


def test_readme_example_is_the_tested_file():
    text = README.read_text()
    block = re.search(r"\*\*Write your own algorithm\*\*.*?```python\n(.*?)```", text, re.S)
    assert block is not None and block.group(1) == EXAMPLE.read_text()


LABELS = ("WF", "Com", "Com1", "Bug2", "Alg1", "Alg2", "Bug1", "DistBug", "Rev1", "Rev2", "Fused", "TangentBug",
          "I-Bug", "Policy")


def test_a_study_figure_shows_every_algorithm_in_id_order_with_its_label_and_one_colour(tmp_path):
    """The figure of a study run on the algorithms in any order: the legend lists them in id order
    by their report labels (an unknown one last, by its name), every algorithm has a colour of its
    own, and its success bars and length boxes share it."""
    import matplotlib.pyplot as plt
    import pandas as pd

    from bugjax._src.report import analysis, figures, paper

    algos = [*BUILTIN.names[::-1], "mine"]
    rng = np.random.default_rng(0)
    df = pd.DataFrame([dict({axis: 0.0 for axis in paper.NOISE_AXES}, p_fn=level, algorithm=a, success=bool(i % 2),
                            normalised_length=1.0 + rng.random(), sweep="s", config_hash="h", arena_index=i)
                       for a in algos for level in (0.0, 0.5) for i in range(4)])
    result = analysis.analyse_study(df, paper.STUDIES["false_negative"], n_resamples=10)
    fig = figures.study_figure(result)
    ax_s, ax_l = fig.axes[:2]
    handles, labels = ax_s.get_legend_handles_labels()
    assert labels == [*LABELS, "mine"]
    bar = [tuple(h.patches[0].get_facecolor()) for h in handles]
    assert len(set(bar[:-1])) == len(LABELS)  # the built-ins: one colour each
    boxes = [tuple(p.get_facecolor()[:3]) for p in ax_l.patches]
    assert len(boxes) == 2 * len(algos)  # one box per algorithm and level, in legend order
    assert [boxes[2 * i] for i in range(len(algos) - 1)] == [c[:3] for c in bar[:-1]]
    assert boxes[-1] == (1.0, 1.0, 1.0)  # an algorithm of no registry: white boxes
    plt.close(fig)


@pytest.mark.parametrize("bad", [len(BUILTIN.specs), -1])
def test_out_of_range_ids_are_refused(bad):
    with pytest.raises(BugjaxError, match=f"algorithm id {bad} is out of range: ids are 0..{len(BUILTIN.specs) - 1}"):
        init_state(bad, START, TARGET)
    with pytest.raises(BugjaxError, match="out of range"):
        BUILTIN.check_ids(np.array([0, 3, bad]))


@pytest.mark.parametrize("side", [0, 2, -3])
def test_a_side_other_than_plus_or_minus_one_is_refused(side):
    with pytest.raises(BugjaxError, match="side must be -1 .* or \\+1"):
        init_state(1, START, TARGET, side=side)


def _write(tmp_path, text, name="bug.py"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, attr, message", [
    (None, "X", "no such file"),
    ("def f(:\n", "X", "syntax error at line 1"),
    ("raise RuntimeError('boom')\n", "X", "importing it raised RuntimeError: boom"),
    ("X = 1\n", "Y", "has no attribute 'Y'"),
    ("X = 1\n", "X", "X: is a int, not a bugjax._src.control.spec.AlgorithmSpec"),
    ("from bugjax._src.control import AlgorithmSpec\nX = AlgorithmSpec(name='x', leave=3)\n", "X",
     "leave must be a function"),
    ("from bugjax._src.control import AlgorithmSpec\nX = AlgorithmSpec(name='x y', leave=print)\n", "X",
     "name must be an identifier"),
    ("from bugjax._src.control import AlgorithmSpec\nX = AlgorithmSpec(name='x', leave=print, memory=1)\n", "X",
     "memory must be True or False"),
    ("from bugjax._src.control import AlgorithmSpec\nX = AlgorithmSpec(name='x', leave=print, extra={'q': 2})\n",
     "X", "extra\\['q'\\] must be \\(shape tuple, dtype\\)"),
    ("from bugjax._src.control import AlgorithmSpec\nX = AlgorithmSpec(name='com', leave=print)\n", "X",
     "name 'com' is a built-in"),
])
def test_broken_user_modules_are_one_line_errors_naming_the_file(tmp_path, text, attr, message):
    path = tmp_path / "bug.py" if text is None else _write(tmp_path, text)
    with pytest.raises(BugjaxError, match=message) as err:
        user.registry_for(["alg2", f"bug.py:{attr}"], base=tmp_path)
    assert str(path) in str(err.value) and "\n" not in str(err.value)


def test_a_broken_user_module_exits_2_from_the_cli(tmp_path, capsys):
    from bugjax._src.cli import main

    code = main(["episode", "--seed", "0", "--algorithm", str(tmp_path / "none.py") + ":X",
                 "--out", str(tmp_path / "ep")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and "none.py: no such file" in err and "\n" not in err
    assert not (tmp_path / "ep").exists()


def test_registry_refuses_a_name_twice():
    with pytest.raises(BugjaxError, match="'com' is used twice"):
        BUILTIN.extended([BUILTIN.spec("com")])


def test_user_ids_come_after_the_builtins_and_loading_twice_gives_one_spec():
    reg, names = user.registry_for(["alg2", f"{EXAMPLE}:NearCom", "wf"])
    n = len(BUILTIN.specs)
    assert names == ("alg2", "near_com", "wf") and reg.names[:n] == BUILTIN.names and reg.id("near_com") == n
    again, _ = user.registry_for([f"{EXAMPLE}:NearCom"])
    assert again == reg and hash(again) == hash(reg)  # the same static argument: no new compile


def test_near_com_leaves_only_within_three_metres_in_the_same_program_as_com():
    reg, _ = user.registry_for([f"{EXAMPLE}:NearCom"])
    reg = reg.only(["com", "near_com"])  # one program, dispatching to the two
    batched = jax.jit(jax.vmap(step, in_axes=(None, 0, 0, 0, None)), static_argnums=4)
    lost = np.full(22, 2.0)
    lost[robot.RIGHT] = 0.4 - robot.BODY_RADIUS  # wall beside, front ray lost: the way is free

    def case(name, xy):
        st = init_state(reg.id(name), START, TARGET, registry=reg)
        st = dataclasses.replace(st, mode=jnp.int32(S.WALL_FOLLOWING), wf_mode=jnp.int32(S.WF_FOLLOW),
                                 hit_xy=jnp.array([1.0, -1.0], jnp.float32), d_hit=jnp.float32(9.5))
        d = float(np.linalg.norm(TARGET - np.asarray(xy)))
        return st, make_obs(jnp.asarray(lost, jnp.float32), jnp.asarray(xy, jnp.float32), 0.0,
                            jnp.asarray(TARGET, jnp.float32), d)

    items = [case("com", (3.0, 1.0)), case("near_com", (3.0, 1.0)), case("near_com", (8.0, 1.0))]
    st = jax.tree.map(lambda *xs: jnp.stack(xs), *[s for s, _ in items])
    ob = jax.tree.map(lambda *xs: jnp.stack(xs), *[o for _, o in items])
    new, _ = batched(ControlParams(), st, ob, jnp.stack([KEY] * 3), reg)
    assert [int(m) for m in new.mode] == [S.ROTATE_TO_TARGET, S.WALL_FOLLOWING, S.ROTATE_TO_TARGET]
    assert int(new.event[2]) == S.EV_LEAVE_FREE


@pytest.mark.slow  # compiles the narrowed and the full program; .ci/run runs it with -m slow
def test_a_program_narrowed_to_its_algorithms_steps_them_as_the_full_one_and_refuses_the_others(step_batch):
    narrow = BUILTIN.only(["distbug", "com", "alg2"])
    assert narrow.dispatched == tuple(sorted(BUILTIN.id(a) for a in ("com", "alg2", "distbug")))
    assert narrow.ids == BUILTIN.ids and narrow.events == BUILTIN.events  # ids and event codes unchanged
    assert set(init_state(1, START, TARGET, registry=narrow).extra) == {"distbug"}
    lost = np.full(22, 2.0)
    lost[robot.RIGHT] = 0.4 - robot.BODY_RADIUS
    cases = [("com", S.WALL_FOLLOWING, (3.0, 1.0)), ("alg2", S.FORWARD, (1.0, 0.0)),
             ("distbug", S.WALL_FOLLOWING, (6.0, 0.5)), ("alg2", S.WALL_FOLLOWING, (2.0, -1.0))]

    def items(reg):
        out = []
        for name, mode, xy in cases:
            st = dataclasses.replace(init_state(BUILTIN.id(name), START, TARGET, registry=reg), mode=jnp.int32(mode),
                                     wf_mode=jnp.int32(S.WF_FOLLOW), hit_xy=jnp.array([1.0, -1.0], jnp.float32),
                                     d_hit=jnp.float32(9.5))
            out.append((st, make_obs(jnp.asarray(lost, jnp.float32), jnp.asarray(xy, jnp.float32), 0.3,
                                     jnp.asarray(TARGET, jnp.float32), float(np.linalg.norm(TARGET - np.asarray(xy))))))
        return out

    stack = lambda xs: jax.tree.map(lambda *v: jnp.stack(v), *xs)  # noqa: E731
    batched = jax.jit(jax.vmap(step, in_axes=(None, 0, 0, 0, None)), static_argnums=4)
    full, narrowed = items(BUILTIN), items(narrow)
    obs = [o for _, o in full]
    st = stack([s for s, _ in narrowed])
    for _ in range(6):  # a few ticks on, through the algorithms' own rules and tracked state
        states, commands = step_batch(full)  # the whole registry (the shared compiled step)
        full = list(zip(states, obs))
        st, cmd = batched(ControlParams(), st, stack(obs), jnp.stack([KEY] * len(cases)), narrow)
    want = stack([dataclasses.replace(s, extra=s.extra["distbug"]) for s, _ in full])
    got = dataclasses.replace(st, extra=st.extra["distbug"])
    for a, b in zip(jax.tree.leaves(want), jax.tree.leaves(got)):
        assert np.array_equal(np.asarray(a), np.asarray(b))
    assert np.array_equal(commands, np.asarray(cmd))
    off = r"algorithm bug2 \(id 3\) is not in this program; it runs com, alg2, distbug"
    with pytest.raises(BugjaxError, match=off):
        init_state(BUILTIN.id("bug2"), START, TARGET, registry=narrow)
    with pytest.raises(BugjaxError, match="unknown algorithm 'distbugg'.*distbug"):
        BUILTIN.only(["distbugg"])


def test_the_sweep_program_dispatches_to_the_sweeps_algorithms_only(tmp_path):
    from bugjax._src.sweep import mjx_program, toml_config

    (tmp_path / "s.toml").write_text('algorithms = ["alg2", "wf", "bug1"]\n[arenas]\nseeds = [0]\n')
    config = toml_config.load(tmp_path / "s.toml")
    assert mjx_program.program_key(config)[2] == ("wf", "alg2", "bug1")  # id order
    assert mjx_program.program_registry(config).dispatched == (0, 5, 6)
    assert mjx_program.program_key(config, algorithms=["com"])[:2] == mjx_program.program_key(config)[:2]


def test_extra_state_is_declared_tracked_and_its_events_get_codes():
    """A spec with state of its own (the closest distance so far) and an event of its own."""
    def track(p, st, obs, f):
        return {"closest": jnp.minimum(st.extra["closest_bug"]["closest"], obs.distance)}

    spec = AlgorithmSpec(name="closest_bug", leave=lambda p, st, obs, ctx: ctx.free, events=("closest left",),
                         leave_event="closest left", extra={"closest": ((), "float32")},
                         init_extra=lambda s, t: {"closest": jnp.float32(jnp.inf)}, track=track)
    reg = BUILTIN.extended([spec])
    own = len(BUILTIN.specs)
    assert reg.events[-1] == "closest left" and reg.leave_event(own) == len(BUILTIN.events)

    two = reg.only(["com", "closest_bug"])  # one compiled step dispatching to the two algorithms
    stepped = jax.jit(step, static_argnums=4)
    st = init_state(own, START, TARGET, registry=two)
    ranges = jnp.full(22, robot.RANGE_MAX, jnp.float32)
    for d in (7.0, 5.0, 6.0):
        st, _ = stepped(ControlParams(), st, make_obs(ranges, jnp.zeros(2), 0.0, jnp.asarray(TARGET), d), KEY, two)
    assert float(st.extra["closest_bug"]["closest"]) == 5.0
    com, _ = stepped(ControlParams(), init_state(1, START, TARGET, registry=two),
                     make_obs(ranges, jnp.zeros(2), 0.0, jnp.asarray(TARGET), 4.0), KEY, two)
    assert float(com.extra["closest_bug"]["closest"]) == np.inf  # only its own algorithm tracks it


def test_a_sweep_config_names_a_user_algorithm_relative_to_itself_and_hashes_its_content(tmp_path):
    from bugjax._src.sweep import toml_config

    (tmp_path / "algos").mkdir()
    bug = tmp_path / "algos" / "near.py"
    bug.write_text(EXAMPLE.read_text())
    cfg = tmp_path / "sweep.toml"
    cfg.write_text('algorithms = ["alg2", "./algos/near.py:NearCom"]\n[arenas]\nseeds = [0]\n')
    first = toml_config.load(str(cfg))
    assert first.algorithms == ("alg2", "near_com") and first.registry.id("near_com") == len(BUILTIN.specs)
    spec, first_hash = first.registry.spec("near_com"), first.hash
    bug.write_text(EXAMPLE.read_text().replace("3.0", "2.0"))
    with pytest.raises(BugjaxError, match="near.py: changed since the config was read"):
        first.registry
    second = toml_config.load(str(cfg))
    assert second.hash != first_hash and second.registry.spec("near_com") is not spec
    bug.unlink()
    with pytest.raises(BugjaxError, match=r"algorithms\[1\]: algorithm file .*near.py: no such file"):
        toml_config.load(str(cfg))
