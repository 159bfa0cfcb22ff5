"""Report sections of the arena-size and obstacle studies: labels from the manifest, and the
regression finds a drift x size interaction that is there and none where there is none."""

import numpy as np
import pandas as pd

from bugjax._src.report import world


def _rows(n=400, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for alg in ("com1", "wf"):
        for size in (10.0, 14.0, 20.0, 28.0):
            for sigma in (0.0, 0.05, 0.1, 0.2):
                # com1: drift costs more the larger the arena; wf: one rate everywhere.
                logit = 3.0 - 1.5 * sigma * size if alg == "com1" else 0.5
                success = rng.random(n) < 1 / (1 + np.exp(-logit))
                out.append(pd.DataFrame({"algorithm": alg, "arena_size": size, "odometry_sigma": sigma,
                                         "success": success}))
    df = pd.concat(out, ignore_index=True)
    return df.assign(robot="planar", odometry_model="heading", p_fp=0.0, p_fn=0.0, distance_sigma=0.0,
                     furnished=False, arena_index=0, sized=True)


def test_size_regression_finds_the_interaction_only_where_it_is():
    fits = world.size_interaction(_rows())
    assert fits.loc["com1", "sigma:size"] < 0 and fits.loc["com1", "p"] < 1e-6
    assert fits.loc["wf", "p"] > 0.01
    text = world.size_section(_rows(), ["figures/arena_size.png"])
    assert "for: Com1." in text and "figures/arena_size.png" in text


def test_the_size_study_takes_the_sweeps_that_vary_the_size_only():
    """A fixed-size sweep at 14 m (another time limit, other algorithms) and a furnished one stay
    out of the size table and its regression."""
    sized = _rows()
    fixed = sized[sized["arena_size"] == 14.0].assign(sized=False, success=False)
    furnished = sized.assign(furnished=True, success=True)
    table = world.size_success(pd.concat([sized, fixed, furnished]))
    assert table.equals(world.size_success(sized))
    assert world.size_interaction(pd.concat([sized, fixed])).equals(world.size_interaction(sized))
    assert not world.has_size_study(pd.concat([fixed, furnished]))


def test_rows_are_labelled_with_their_arena_size_and_obstacles():
    manifest = {"config": {"spec": {"boxes": 3}, "arenas": [{"seed": 0, "size": 10.0}, {"seed": 0}]}}
    df = pd.DataFrame({"arena_index": [1, 0, 1]})
    labelled = world.label(df, manifest)
    assert labelled["arena_size"].tolist() == [14.0, 10.0, 14.0] and labelled["furnished"].all()
    assert labelled["sized"].all()
    plain = world.label(df, {"config": {"spec": {"size": 20.0}, "arenas": [{"seed": 0}, {"seed": 1}],
                                        "time_limit": {"per_metre": 20.0}}})
    assert plain["arena_size"].tolist() == [20.0] * 3 and not plain["furnished"].any() and not plain["sized"].any()
    assert set(plain["time_limit"]) == {'{"per_metre": 20.0}'}


def test_obstacle_section_compares_with_the_plain_arenas(tmp_path):
    df = _rows().assign(sized=False)
    df = df[df["arena_size"] == 14.0]
    furnished = df.assign(furnished=True)
    # With obstacles com1 loses half its successes at the largest sigma only.
    drop = (furnished["algorithm"] == "com1") & (furnished["odometry_sigma"] == 0.2)
    furnished.loc[drop, "success"] = furnished.loc[drop, "success"] & (np.arange(drop.sum()) % 2 == 0)
    paths = world.obstacle_figure(pd.concat([df, furnished]), tmp_path)
    assert [p.name for p in paths if p.suffix == ".png"] == ["obstacles.png"] and all(p.exists() for p in paths)
    text = world.obstacle_section(pd.concat([df, furnished]), [f"figures/{p.name}" for p in paths])
    assert "with obstacles" in text and "walls only" in text and "for: Com1." in text
    assert "![obstacles](figures/obstacles.png)" in text


def test_obstacle_section_pairs_the_plain_rows_by_arena_seed_and_level():
    """Plain rows of arenas or levels the furnished sweep did not run are left out of both the
    table and the regression: a comparison over other arenas would mix arena with obstacle effects."""
    rng = np.random.default_rng(1)
    base = dict(robot="planar", odometry_model="heading", p_fp=0.0, p_fn=0.0, distance_sigma=0.0, arena_size=14.0,
                arena_index=0, algorithm="com1")
    plain = pd.DataFrame({"arena_seed": np.repeat(np.arange(200), 3), "odometry_sigma": np.tile([0.0, 0.1, 0.15], 200)})
    plain = plain.assign(success=plain["arena_seed"] < 20, furnished=False, **base)  # only the first 20 succeed
    furnished = pd.DataFrame({"arena_seed": np.repeat(np.arange(20), 2), "odometry_sigma": np.tile([0.0, 0.1], 20)})
    furnished = furnished.assign(success=rng.random(40) < 0.5, furnished=True, **base)
    rows = world.paired_obstacle_rows(pd.concat([plain, furnished]))
    walls = rows[~rows["furnished"]]
    assert set(walls["arena_seed"]) == set(range(20)) and set(walls["odometry_sigma"]) == {0.0, 0.1}
    text = world.obstacle_section(pd.concat([plain, furnished]))
    line = next(r for r in text.splitlines() if r.startswith("| Com1 | walls only"))
    assert line.rstrip(" |").split(" | ")[2:] == ["100.0", "100.0"] and "sigma 0.15" not in text


def test_obstacle_comparison_takes_each_plain_episode_once_and_only_at_the_same_time_limit():
    base = dict(robot="planar", odometry_model="heading", p_fp=0.0, p_fn=0.0, distance_sigma=0.0, arena_size=14.0,
                arena_index=0, algorithm="com1", odometry_sigma=0.0, seed=0, sized=False)
    seeds = np.arange(40)
    furnished = pd.DataFrame({"arena_seed": seeds, "success": seeds % 2 == 0})
    furnished = furnished.assign(furnished=True, time_limit="300.0", **base)
    fig11 = pd.DataFrame({"arena_seed": seeds, "success": seeds < 30})
    fig11 = fig11.assign(furnished=False, time_limit="300.0", **base)
    zoo = pd.concat([fig11, fig11.assign(algorithm="bug1")])  # the same episodes again, and one not furnished
    scaled = fig11.assign(success=False, time_limit='{"per_metre": 20.0}')  # shorter limits: other episodes
    rows = world.paired_obstacle_rows(pd.concat([fig11, zoo, scaled, furnished]))
    walls = rows[~rows["furnished"]]
    assert len(walls) == 40 and walls["success"].mean() == 0.75
