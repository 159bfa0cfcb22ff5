"""Sweep configs: the study's grids expand as the paper's, bad input fails with one clear line."""

import json
import textwrap

import numpy as np
import pytest

from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import builtin, toml_config

BASE = """
algorithms = ["com", "alg2"]
[arenas]
seeds = { start = 3, count = 4 }
"""


def _parse(text, **kw):
    import tomllib

    return toml_config.parse(tomllib.loads(textwrap.dedent(text)), source="t.toml", **kw)


def test_study_configs_expand_to_the_papers_grids():
    fig11 = toml_config.load("fig11_odometry")
    assert fig11.n_episodes == 200 * 6 * 5 * 3 and fig11.seeds == (0, 1, 2)  # three episode seeds per arena
    assert [p.odometry_sigma for p in fig11.noise] == [0.0, 0.05, 0.10, 0.15, 0.20]
    fig13 = toml_config.load("fig13_recognition.toml")
    pts = [(p.p_fp, p.p_fn) for p in fig13.noise]
    # union of the p_FP sweep at p_FN = 0 and the p_FN sweep at p_FP = 0; (0, 0) once
    assert pts == [(fp, 0.0) for fp in (0.0, 0.005, 0.01, 0.015, 0.02, 0.025)] + [
        (0.0, fn) for fn in (0.2, 0.4, 0.6, 0.8, 1.0)]
    assert fig13.n_episodes == 100 * 2 * 11 * 3
    fig14 = toml_config.load("fig14_distance")
    assert [p.distance_sigma for p in fig14.noise] == [0, 1, 2, 3, 4, 5, 6] and fig14.algorithms == ("com1", "alg2")
    quick = toml_config.load("quick")
    assert set(quick.algorithms) == {"wf", "com", "com1", "bug2", "alg1", "alg2"} and quick.ticks == 3000
    assert {"fig11_odometry", "fig13_recognition", "fig14_distance", "quick"} <= set(builtin.names())


def test_grid_points_and_seeds():
    c = _parse(BASE + """
        [noise]
        odometry_sigma = [0.0, 0.1]
        p_fn = [0.0, 0.5]
        [[noise.points]]
        distance_sigma = 2.0
        [[noise.points]]
        odometry_sigma = 0.1
        p_fn = 0.5
        [episodes]
        seeds = [5, 9]
    """)
    assert [(p.odometry_sigma, p.p_fn, p.distance_sigma) for p in c.noise] == [
        (0.0, 0.0, 0.0), (0.0, 0.5, 0.0), (0.1, 0.0, 0.0), (0.1, 0.5, 0.0), (0.0, 0.0, 2.0)]
    assert [a.seed for a in c.arenas] == [3, 4, 5, 6] and c.seeds == (5, 9)
    assert c.n_episodes == 4 * 2 * 5 * 2 and c.n_chunks == 1


def test_hash_tracks_results_not_cosmetics(tmp_path):
    a = _parse(BASE)
    assert _parse('name = "x"\ndescription = "y"\n' + BASE).hash == a.hash
    assert _parse(BASE.replace("count = 4", "count = 5")).hash != a.hash
    assert _parse("time_limit = 100.0\n" + BASE).hash != a.hash
    assert _parse(BASE, backend="mujoco").hash != a.hash
    # layout and the trajectory subset do not change episodes: same hash
    relaid = _parse("chunk_size = 3\n" + BASE + "[trajectories]\narenas = [1]\n")
    assert relaid.hash == a.hash and relaid.trajectory_hash != a.trajectory_hash
    assert _parse(BASE, chunk_size=5).chunk_size == 5
    f = tmp_path / "a.json"
    f.write_text("{}")
    text = 'algorithms = ["com"]\n[arenas]\nfiles = ["a.json"]\n'
    h1 = _parse(text, base=tmp_path).hash
    f.write_text('{"changed": 1}')
    assert _parse(text, base=tmp_path).hash != h1  # arena files count by content


def test_fp_model_in_noise_grids_and_points():
    c = _parse(BASE + """
        [noise]
        p_fp = [0.0, 0.01]
        fp_model = "paper"
        [[noise.grid]]
        p_fp = [0.01]
        fp_model = ["tick", "paper"]
        [[noise.points]]
        p_fp = 0.02
        fp_model = "paper"
    """)
    assert [(p.p_fp, p.fp_model) for p in c.noise] == [(0.0, "paper"), (0.01, "paper"), (0.01, "tick"), (0.02, "paper")]
    assert [p.fp_model for p in _parse(BASE + "[noise]\np_fp = 0.01\n").noise] == ["tick"]
    paper = toml_config.load("fig13_fp_paper")
    assert paper.algorithms == ("alg1", "alg2") and paper.n_episodes == 100 * 2 * 6 * 3
    assert [(p.p_fp, p.p_fn, p.fp_model) for p in paper.noise] == [
        (fp, 0.0, "paper") for fp in (0.0, 0.005, 0.01, 0.015, 0.02, 0.025)]


def test_hash_covers_both_noise_models():
    grid = BASE + "[noise]\np_fp = [0.0, 0.01]\n"
    plain = _parse(grid)
    assert plain.canonical()["noise"] == [
        {"odometry_sigma": 0.0, "odometry_model": "heading", "p_fp": fp, "p_fn": 0.0, "distance_sigma": 0.0,
         "fp_model": "tick", "wheel_radius_mismatch": 0.0, "wheel_base_error": 0.0, "encoder_ticks": 0,
         "calibration_sigma": 0.0, "floor_friction": 1.0} for fp in (0.0, 0.01)]
    assert _parse(grid + 'fp_model = "tick"\n').hash == plain.hash  # the default, written out
    assert _parse(grid + 'fp_model = "paper"\n').hash != plain.hash
    assert _parse(grid + 'odometry_model = "isotropic"\n').hash != plain.hash


@pytest.mark.parametrize(
    "text, message",
    [
        ('algorithm = ["com"]\n[arenas]\nseeds = [1]\n', "unknown key 'algorithm' (did you mean 'algorithms'?)"),
        ('algorithms = ["comm"]\n[arenas]\nseeds = [1]\n', "algorithms[0]: unknown algorithm 'comm' (did you mean 'com'"),
        (BASE + "[noise]\nodometry_sigma = [0.1, -0.05]\n", "noise.odometry_sigma[1]: must be >= 0, got -0.05"),
        (BASE + "[noise]\np_fn = [1.5]\n", "noise.p_fn[0]: must be <= 1, got 1.5"),
        (BASE + "[[noise.grid]]\np_fpp = [0.1]\n", "noise.grid[0]: unknown key 'p_fpp' (did you mean 'p_fp'?)"),
        (BASE + "[[noise.points]]\np_fp = [0.1, 0.2]\n", "noise.points[0].p_fp: a point takes one value"),
        (BASE + '[noise]\nodometry_model = "isotropc"\n', "unknown odometry model 'isotropc' (did you mean 'isotropic'?)"),
        (BASE + '[noise]\nfp_model = "papr"\n',
         "noise.fp_model: unknown false-positive model 'papr' (did you mean 'paper'?); known: aliasing, paper, tick"),
        (BASE + '[[noise.grid]]\nfp_model = ["tick", "tik"]\n', "noise.grid[0].fp_model: unknown false-positive model 'tik'"),
        (BASE + '[[noise.points]]\nfp_model = ["tick", "paper"]\n', "noise.points[0].fp_model: a point takes one model"),
        (BASE + "[noise]\nfp_model = 1\n", "noise.fp_model[0]: must be a false-positive model name, got 1"),
        (BASE + '[noise]\nfp_models = "paper"\n', "noise: unknown key 'fp_models' (did you mean 'fp_model'?)"),
        (BASE + "[episodes]\nseeds = { start = -1, count = 3 }\n", "episodes.seeds.start: must be in [0, 2147483647], got -1"),
        (BASE + "[episodes]\nseeds = { start = 0, count = 0 }\n", "episodes.seeds.count: must be in [1,"),
        (BASE + "[episodes]\nseeds = [1, 2, 1]\n", "episodes.seeds: seed 1 is listed twice"),
        ('algorithms = ["com"]\n[arenas]\nseeds = { begin = 0 }\n', "arenas.seeds: unknown key 'begin'"),
        ('algorithms = ["com"]\n[arenas]\nspec = { sise = 10.0 }\nseeds = [0]\n', "unknown field 'sise' (did you mean 'size'?)"),
        ('algorithms = ["com"]\n[arenas]\nfiles = ["nope.json"]\n', "arenas.files[0]: cannot read arena file"),
        ('algorithms = ["com"]\n[arenas]\n', "arenas: needs seeds"),
        (BASE + 'backend = "mjx"\n', "arenas: unknown key 'backend'"),  # TOML puts it in [arenas]
        ('backend = "mjxx"\n' + BASE, "backend: unknown backend 'mjxx' (did you mean 'mjx'?)"),
        ("time_limit = 0\n" + BASE, "time_limit: must be > 0"),
        ("chunk_size = 2.5\n" + BASE, "chunk_size: must be an integer"),
        (BASE + "[trajectories]\narenas = [7]\n", "trajectories.arenas[0]: must be in [0, 3], got 7"),
        (BASE + '[trajectories]\nalgorithms = ["bug2"]\n', "'bug2' is not one of the sweep's algorithms"),
        # every size, count and duration has an upper bound (bugjax._src.limits), checked before any allocation
        ("time_limit = 1e12\n" + BASE, "time_limit: must be <= 3600 s per episode, got 1e+12"),
        ("chunk_size = 2000000\n" + BASE, "chunk_size: must be in [1, 1048576], got 2000000"),
        ('algorithms = ["com"]\n[arenas]\nseeds = { start = 0, count = 2000000000 }\n',
         "arenas.seeds.count: must be in [1, 100000], got 2000000000"),
        (BASE + "[episodes]\nseeds = { count = 1000000 }\n", "episodes.seeds.count: must be in [1, 100000]"),
        ('algorithms = ["com", "com1", "bug2", "alg1", "alg2", "wf"]\n[arenas]\nseeds = { count = 100000 }\n'
         "[noise]\nodometry_sigma = [0.0, 0.1, 0.2]\n[episodes]\nseeds = { count = 100 }\n",
         "180000000 episodes is more than 50000000; split the sweep"),
        ("time_limit = 3600.0\n" + BASE + "[episodes]\nseeds = { count = 1000 }\n[trajectories]\narenas = [0, 1, 2, 3]\n",
         "trajectories: would record 42.9 GiB of ticks (more than 4 GiB)"),
        (BASE + "[trajectories]\nevery = 20000\n", "trajectories.every: must be in [1, 10000]"),
    ],
)
def test_bad_config_names_the_key(text, message):
    with pytest.raises(BugjaxError) as err:
        _parse(text)
    text_of = str(err.value)
    assert "\n" not in text_of and text_of.startswith("t.toml")
    assert message in text_of


def test_unreadable_and_invalid_files(tmp_path):
    with pytest.raises(BugjaxError, match="cannot read config .*missing.toml.*built-in name: .*fig11_odometry"):
        toml_config.load(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("algorithms = [\n")
    with pytest.raises(BugjaxError, match="not valid TOML"):
        toml_config.load(bad)


def test_control_table_sets_controller_tunables_and_enters_the_hash():
    import dataclasses

    from bugjax._src.control import ControlParams

    plain = _parse(BASE)
    reach = _parse(BASE + "\n[control]\ncorner_reach = 1.0\nd_ref = 0.45\n")
    assert plain.control == () and reach.control == (("corner_reach", 1.0), ("d_ref", 0.45))
    assert reach.hash != plain.hash and reach.control_params().d_ref == 0.45
    assert _parse(BASE + "\n[control]\n").hash == plain.hash  # an empty table changes nothing
    # the hash covers values, not how they are written: a default set explicitly is the default
    assert _parse(BASE + f"\n[control]\nd_ref = {ControlParams().d_ref!r}\n").hash == plain.hash
    # every shared tunable is hashed, defaults included (the algorithms' own parameters are hashed
    # under algorithm_params); the recognition noise comes from [noise], and is no tunable
    hashed = plain.canonical()["control"]
    assert set(hashed) == {f.name for f in dataclasses.fields(ControlParams)} - {"algo"}
    assert not {"p_fp", "p_fn", "fp_model", "alias_scale"} & set(hashed)
    json.dumps(plain.to_dict(), allow_nan=False)  # strict JSON, an infinite default included
    with pytest.raises(BugjaxError, match=r"control: unknown key 'corner_rech'.*'corner_reach'"):
        _parse(BASE + "\n[control]\ncorner_rech = 1.0\n")
    with pytest.raises(BugjaxError, match=r"unknown key 'p_fp'"):  # recognition rates belong to [noise]
        _parse(BASE + "\n[control]\np_fp = 0.01\n")
    with pytest.raises(BugjaxError, match=r"control.corner_reach: must be >= 0"):
        _parse(BASE + "\n[control]\ncorner_reach = -1.0\n")


def test_a_changed_controller_default_changes_the_hash(monkeypatch):
    import dataclasses

    from bugjax._src.control import ControlParams
    from bugjax._src.sweep import config as sweep_config

    before = _parse(BASE)
    hashes = before.hash, before.trajectory_hash

    @dataclasses.dataclass(frozen=True)
    class Wider(ControlParams):
        t_d: float = ControlParams().t_d + 0.05

    monkeypatch.setattr(sweep_config, "ControlParams", Wider)
    after = _parse(BASE)
    assert after.control == () and after.control_params().t_d == Wider().t_d
    assert after.hash != hashes[0] and after.trajectory_hash != hashes[1]
    monkeypatch.undo()
    assert _parse(BASE).hash == hashes[0]


def test_the_robot_model_enters_the_hash_by_content(monkeypatch):
    from bugjax._src.physics import model
    from bugjax._src.sweep import config as sweep_config

    before = _parse(BASE).hash
    assert _parse(BASE).canonical()["robot_model"] == "footbot.xml"
    xml = model.robot_xml()
    monkeypatch.setattr(sweep_config, "robot_xml", lambda name="footbot.xml": xml.replace('timestep="0.01"', 'timestep="0.005"'))
    assert 'timestep="0.01"' in xml and _parse(BASE).hash != before


def test_control_table_takes_zero_margins_and_listed_model_switches():
    from bugjax._src.control import ControlParams
    from bugjax._src.sweep.mjx_program import program_args
    from bugjax._src.sweep.plan import flatten

    c = _parse(BASE + "\n[control]\nfree_box = 0.0\ncorner_model = 1\nwall_side = 1\n")
    assert dict(c.control) == {"free_box": 0.0, "corner_model": 1.0, "wall_side": 1.0}
    *_, side, params = program_args(c, flatten(c))
    assert set(side) == {1} and params.corner_model.dtype == np.int32 and set(params.corner_model) == {1}
    default = _parse(BASE)
    *_, side, _ = program_args(default, flatten(default))
    assert set(side) == {ControlParams().wall_side} == {-1}  # the study's left wall
    for bad, match in (("wall_side = 0", "must be one of -1, 1, got 0"),
                       ("corner_model = 1.0", r"must be one of 0, 1, got 1\.0"),
                       ("hit_model = 2", "must be one of 0, 1, got 2")):
        with pytest.raises(BugjaxError, match=match):
            _parse(BASE + "\n[control]\n" + bad + "\n")


def test_arena_sizes_cross_the_seeds_and_scale_the_spec():
    from bugjax._src.sweep import arenas as arena_io

    c = _parse(BASE + "sizes = [10.0, 28.0]\n")
    assert [(a.seed, a.size) for a in c.arenas] == [(s, z) for z in (10.0, 28.0) for s in (3, 4, 5, 6)]
    small, big = arena_io.arena(c, 0), arena_io.arena(c, 4)
    assert small.grid.shape == (100, 100) and big.grid.shape == (280, 280)
    np.testing.assert_allclose(big.start, np.array(c.arena_spec(c.arenas[4]).start))
    assert c.arena_spec(c.arenas[4]).clear_size == pytest.approx(8.0)
    # The sizes enter the hash; a config without sizes keeps its form (no size key).
    assert c.hash != _parse(BASE + "sizes = [10.0, 20.0]\n").hash
    assert _parse(BASE).canonical()["arenas"][0] == {"seed": 3}


@pytest.mark.parametrize("extra, message", [
    ("sizes = [9.0]\n", r"sizes\[0\].*whole number of cell_size"),
    ("sizes = [10.0, 10.0]\n", "lists a size twice"),
    ("sizes = [0.0]\n", "must be > 0"),
    ("sizes = [400.0]\n", "must be <= 200 m"),
])
def test_bad_arena_sizes_fail_in_one_line(extra, message):
    with pytest.raises(BugjaxError, match=message) as info:
        _parse(BASE + extra)
    assert "\n" not in str(info.value)


def test_time_limit_scales_with_the_optimal_path():
    text = BASE.replace("[arenas]", "time_limit = { per_metre = 20.0, min = 60.0, max = 900.0 }\n[arenas]")
    c = _parse(text)
    assert c.limit.seconds(1.0) == 60.0 and c.limit.seconds(20.0) == 400.0 and c.limit.seconds(100.0) == 900.0
    assert c.limit.ticks(20.0) == 4000 and c.ticks == 9000
    assert c.hash != _parse(text.replace("20.0", "25.0")).hash
    # A number is the fixed limit it always was, with the hash it always had.
    fixed = _parse(BASE)
    assert fixed.limit.ticks(5.0) == fixed.limit.ticks(50.0) == 3000
    assert fixed.canonical()["time_limit"] == 300.0


@pytest.mark.parametrize("value, message", [
    ("{ min = 5.0 }", "needs per_metre"),
    ("{ per_metre = -1.0 }", "per_metre: must be > 0"),
    ("{ per_metre = 10.0, min = 100.0, max = 50.0 }", "min 100 s is above max 50 s"),
    ("{ per_metre = 10.0, max = 1e6 }", r"time_limit.max: must be <= 3600"),
    ("{ per_metre = 10.0, most = 5.0 }", "unknown key 'most'"),
])
def test_bad_scaling_time_limits_fail_in_one_line(value, message):
    with pytest.raises(BugjaxError, match=message):
        _parse(BASE.replace("[arenas]", f"time_limit = {value}\n[arenas]"))


def test_physics_implementation_is_named_checked_and_hashed():
    jax_impl = _parse(BASE)
    warp = _parse('physics = "warp"\n' + BASE)
    assert (jax_impl.physics, warp.physics) == ("jax", "warp")
    assert _parse('physics = "jax"\n' + BASE).hash == jax_impl.hash  # the default keeps every hash
    assert warp.hash != jax_impl.hash and warp.canonical()["physics"] == "warp"
    assert _parse(BASE, physics="warp").hash == warp.hash  # --physics is the same setting
    with pytest.raises(BugjaxError, match="unknown physics 'wrap'.*warp"):
        _parse('physics = "wrap"\n' + BASE)
    with pytest.raises(BugjaxError, match="MJX implementation.*mujoco backend"):
        _parse('physics = "warp"\nbackend = "mujoco"\n' + BASE)
