"""Test-session setup: the persistent compilation cache of the commands the tests run goes to a
temporary folder, never to the user's cache (``bugjax._src.compile_cache``)."""

import importlib.util
import os
import shutil
import sys
import tempfile
from pathlib import Path

from bugjax._src import compile_cache

_FOLDER = tempfile.mkdtemp(prefix="bugjax-test-cache-")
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
    os.environ[compile_cache.ENV] = _FOLDER
    os.environ.pop(compile_cache.JAX_ENV, None)


def pytest_unconfigure(config):
    shutil.rmtree(_FOLDER, ignore_errors=True)


import pytest  # noqa: E402


@pytest.fixture(scope="session")
def step_batch():
    """``run(items, params)``: one vmapped, jitted controller step over ``(state, obs)`` pairs,
    padded to a fixed batch of 6 (one compile shared by every test that uses it); returns the
    new states (numpy, one per item) and the commands (n, 2)."""
    import jax
    import jax.numpy as jnp
    import numpy as np

    from bugjax._src.control import ControlParams, step

    batched = jax.jit(jax.vmap(step, in_axes=(None, 0, 0, 0)))
    size = 6

    def run(items, params=None):
        items = list(items)
        assert 0 < len(items) <= size
        padded = items + [items[-1]] * (size - len(items))
        stack = lambda *xs: jnp.stack(xs)  # noqa: E731
        states = jax.tree.map(stack, *[s for s, _ in padded])
        obs = jax.tree.map(stack, *[o for _, o in padded])
        keys = jnp.stack([jax.random.PRNGKey(0)] * size)
        new, cmd = batched(ControlParams() if params is None else params, states, obs, keys)
        return ([jax.tree.map(lambda x: np.asarray(x[i]), new) for i in range(len(items))],
                np.asarray(cmd)[: len(items)])

    run.jitted = batched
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
