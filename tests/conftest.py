"""Test-session setup: one temporary persistent compilation cache for the whole session, never the
user's cache (``bugjax._src.compile_cache``). The test processes (the xdist workers) and the
commands they run, in process or as subprocesses, all compile into it, so a program that several
modules build (the same code and static sizes) compiles once per session, not once per module
and worker. It must be one folder: a command run in process points its process's JAX at
``$BUGJAX_CACHE_DIR`` for good (``compile_cache.apply``), so a second folder for the test
processes would split the workers between two caches."""

import functools
import importlib.util
import os
import shutil
import sys
import tempfile
from pathlib import Path

import pytest

from bugjax._src import compile_cache

# Made once by the xdist controller (or the only process) and inherited by the workers it starts.
_SHARED = "BUGJAX_TEST_SESSION_CACHE"
if not os.environ.get(_SHARED):
    os.environ[_SHARED] = tempfile.mkdtemp(prefix="bugjax-test-cache-")
_FOLDER = os.environ[_SHARED]
LAB = Path(__file__).resolve().parent.parent / "experiments" / "lab"


def lab(name: str):
    """The lab script ``experiments/lab/<name>.py`` as a module (the scripts are not in the wheel)."""
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, LAB / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def pytest_configure(config):
    os.environ[compile_cache.ENV] = _FOLDER  # the commands: compile_cache.enable() points them here
    os.environ.pop(compile_cache.JAX_ENV, None)
    if os.environ.get("BUGJAX_TEST_JAX_CACHE", "1") != "0":  # =0: every test process compiles on its own
        import jax

        jax.config.update("jax_compilation_cache_dir", _FOLDER)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)


# xdist work units (``--dist loadgroup``): each module is one unit, except modules that build the
# same compiled programs, which run together on one worker so that its in-process caches (the
# session fixtures, ``jax.jit``'s) serve all of them: ``lockstep``'s MuJoCo C tick of 16 planar
# episodes (which I-Bug's tick test calls too), ``step_batch``'s controller step of
# 16 (test_control.py's own batch), and the sweep program of tests/data/union/a.toml in
# ``sweep_programs``. Two workers compiling one program at the same time both miss the persistent
# cache, so sharing it through that cache alone depends on timing.
GROUPS = {
    "lockstep": ("test_golden.py", "test_rollout.py", "test_zoo.py", "test_zoo_noise.py", "test_ibug.py",
                 "test_study_fidelity.py", "test_sweep_engine.py", "test_tangentbug.py", "test_literature.py"),
    "step": ("test_control.py", "test_algorithms.py", "test_aliasing.py"),
    "sweep-a": ("test_sweep_sizing.py", "test_sweep_union.py"),
}
_GROUP_OF = {module: group for group, modules in GROUPS.items() for module in modules}
# Seconds of the longest units on 2 cores (measured; rough). With ``--no-loadscope-reorder`` the
# units are handed out in collection order, which this file sorts longest first, so that the
# workers finish together instead of one running a long module last while the other idles.
COST = {"lockstep": 180, "sweep-a": 100, "test_docs.py": 75, "step": 37, "test_algorithm_params.py": 33,
        "test_report.py": 30, "test_sensor_noise.py": 28, "test_obstacles.py": 25, "test_physics_parity.py": 20,
        "test_envgen.py": 14, "test_noise.py": 14, "test_episode.py": 10, "test_physics_options.py": 10}


def pytest_collection_modifyitems(config, items):
    for item in items:
        item.add_marker(pytest.mark.xdist_group(_GROUP_OF.get(item.path.name, item.path.name)))
    unit = lambda item: _GROUP_OF.get(item.path.name, item.path.name)  # noqa: E731
    items.sort(key=lambda item: -COST.get(unit(item), 0))  # stable: a module's own order is kept


def pytest_unconfigure(config):
    if not hasattr(config, "workerinput"):  # the controller, after its workers
        shutil.rmtree(_FOLDER, ignore_errors=True)
        os.environ.pop(_SHARED, None)


STEP_BATCH = 16  # the batch of every ``step_batch`` call, and of the controller tests' own step calls


@functools.cache
def step_program():
    """The process's one jitted controller step, vmapped over ``(state, obs, key)`` with the params
    shared: ``step_batch``, test_control.py and test_zoo.py call this one object, so it traces once
    a process, not once a module."""
    import jax

    from bugjax._src.control import step

    return jax.jit(jax.vmap(step, in_axes=(None, 0, 0, 0)))


def stacked(trees):
    """Pytrees stacked leaf by leaf into numpy arrays: a batch whose leaves carry no JAX weak type,
    so that every module's batch of the same pytree has the same abstract values, and so one
    compiled program whoever built it (a Python float and a float32 array trace alike)."""
    import jax
    import numpy as np

    return jax.tree.map(lambda *xs: np.stack([np.asarray(x) for x in xs]), *trees)


def per_key(params, state, obs, keys):
    """The new states (numpy, stacked over ``keys``) of one ``(state, obs)`` pair stepped once per
    key, ``STEP_BATCH`` keys a call through ``step_program()``: one compiled program whatever
    ``len(keys)`` (a multiple of ``STEP_BATCH``), for the rate statistics of the recognition draws."""
    import jax
    import numpy as np

    assert len(keys) % STEP_BATCH == 0
    st, ob = stacked([state] * STEP_BATCH), stacked([obs] * STEP_BATCH)
    news = [step_program()(params, st, ob, keys[i:i + STEP_BATCH])[0] for i in range(0, len(keys), STEP_BATCH)]
    return jax.tree.map(lambda *xs: np.concatenate([np.asarray(x) for x in xs]), *news)


@pytest.fixture(scope="session")
def step_batch():
    """``run(items, params)``: one vmapped, jitted controller step over ``(state, obs)`` pairs,
    padded to a fixed batch of 16 (one compile shared by every test that uses it, and the
    batch of tests/test_control.py's own calls of the same program); returns the
    new states (numpy, one per item) and the commands (n, 2)."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    from bugjax._src.control import ControlParams

    batched = step_program()
    size = STEP_BATCH

    def run(items, params=None):
        items = list(items)
        assert 0 < len(items) <= size
        padded = items + [items[-1]] * (size - len(items))
        states, obs = stacked([s for s, _ in padded]), stacked([o for _, o in padded])
        keys = jnp.stack([jax.random.PRNGKey(0)] * size)
        new, cmd = batched(ControlParams() if params is None else params, states, obs, keys)
        return ([jax.tree.map(lambda x: np.asarray(x[i]), new) for i in range(len(items))],
                np.asarray(cmd)[: len(items)])

    run.jitted, run.size = batched, size
    return run


@pytest.fixture(scope="session")
def sweep_programs():
    """One ``bugjax._src.sweep.mjx_program.Programs`` for the sweep tests of the session: a program two
    modules run (the same arenas, ticks and batch) compiles once."""
    from bugjax._src.sweep import mjx_program

    return mjx_program.Programs(most=8)


@pytest.fixture(scope="session")
def compile_log():
    """``with compile_log() as events``: what the MJX programs do meanwhile, in order:
    ``("compiled", K)`` when one compiled, ``("run", K, recorded)`` when one runs; ``K``: the
    episodes of a batch the program records, ``recorded``: how many of them this run asked for."""
    import contextlib

    from bugjax._src.sweep import mjx_program

    @contextlib.contextmanager
    def log():
        events = []
        compile, execute = mjx_program.MjxBackend.compile, mjx_program.MjxBackend.execute

        def logged_compile(self, args):
            before = self.compile_s
            out = compile(self, args)
            if self.compile_s != before:
                events.append(("compiled", self.record))
            return out

        def logged_execute(self, host_args, n, recorded=0):
            events.append(("run", self.record, recorded))
            return execute(self, host_args, n, recorded)

        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(mjx_program.MjxBackend, "compile", logged_compile)
            mp.setattr(mjx_program.MjxBackend, "execute", logged_execute)
            yield events

    return log


LOCKSTEP = 16  # the batch of every ``lockstep`` call: one MuJoCo C tick program per wall count


@pytest.fixture(scope="session")
def lockstep():
    """``run(items, ticks, robot="planar")``: MuJoCo C episodes ``(arena, algorithm, noise,
    episode_seed)`` run together (``rollout.mujoco.run_episodes``, which ends each as run alone),
    in batches padded to ``LOCKSTEP``; returns their ``EpisodeResult`` (records kept) in order.
    One batched controller call per tick instead of one per episode and tick. A padding slot
    (a copy of the batch's first episode) has a limit of one tick, so its physics stops at once."""
    import dataclasses

    import numpy as np

    from bugjax._src import noise as N
    from bugjax._src.rollout.mujoco import run_episodes

    def run(items, ticks, robot="planar"):
        items, out = list(items), []
        for start in range(0, len(items), LOCKSTEP):
            part = items[start:start + LOCKSTEP]
            padded = part + [part[0]] * (LOCKSTEP - len(part))
            limits = [ticks] * len(part) + [1] * (LOCKSTEP - len(part))
            noises = [N.make_noise() if n is None else n for _, _, n, _ in padded]
            noise = N.NoiseParams(**{f.name: np.stack([np.asarray(getattr(n, f.name)) for n in noises])
                                     for f in dataclasses.fields(N.NoiseParams)})
            got = run_episodes([a for a, *_ in padded], [g for _, g, *_ in padded], noise,
                               [s for *_, s in padded], ticks=np.array(limits), robot=robot, records=True)
            out += got[:len(part)]
        return out

    return run
