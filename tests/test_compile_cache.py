"""The persistent compilation cache: where it lives, that a second process loads what the first
wrote, and that ``--no-compile-cache`` writes nothing."""

import os
import subprocess
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from bugjax._src import compile_cache
from envgen.arena import from_boxes
from envgen.io_json import save

WALLS = [[0, 4.95, 5, 0.05], [0, -4.95, 5, 0.05], [4.95, 0, 0.05, 5], [-4.95, 0, 0.05, 5], [0, 0, 1, 1]]


def test_folder_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.setenv(compile_cache.ENV, str(tmp_path / "mine"))
    assert compile_cache.folder() == tmp_path / "mine"
    monkeypatch.delenv(compile_cache.ENV)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert compile_cache.folder() == tmp_path / "xdg" / "bugjax" / "jax"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert compile_cache.folder() == tmp_path / "home" / ".cache" / "bugjax" / "jax"


# Runs `bugjax episode` in this process and prints how many programs came from the cache.
COUNT_HITS = """
import sys, jax
from bugjax._src import compile_cache
from bugjax._src.cli import main
hits = []
jax.monitoring.register_event_listener(lambda e, **_: hits.append(e) if e == compile_cache.HITS_EVENT else None)
assert main(sys.argv[1:]) == 0
print("hits", len(hits))
"""


def _episode(arena, out, folder, *extra, script=None):
    env = {**os.environ, compile_cache.ENV: str(folder), "JAX_PLATFORMS": "cpu"}
    env.pop(compile_cache.JAX_ENV, None)
    argv = ["episode", "--arena", str(arena), "--algorithm", "com", "--time-limit", "1", "--out", str(out), *extra]
    cmd = [sys.executable, "-c", script, *argv] if script else [sys.executable, "-m", "bugjax", *argv]
    return subprocess.run(cmd, env=env, check=True, capture_output=True, text=True, timeout=600,
                          cwd=Path(out).parent).stdout  # outside the checkout: the installed package


@pytest.fixture(scope="module")
def arena(tmp_path_factory):
    path = tmp_path_factory.mktemp("arena") / "box.json"
    save(from_boxes(WALLS, [-4.0, -4.0], [4.0, 4.0], size=10.0), path)
    return path


@pytest.mark.slow  # minutes of CPU compile; run with -m slow
def test_a_second_process_loads_the_first_ones_programs(arena, tmp_path):
    off = tmp_path / "off"
    _episode(arena, tmp_path / "e0", off, "--no-compile-cache")
    assert compile_cache.entries(off) == []
    on = tmp_path / "on"
    _episode(arena, tmp_path / "e1", on)
    advance = lambda: [p for p in compile_cache.entries(on) if p.name.startswith("jit_advance")]  # noqa: E731
    written = advance()
    stamp = written[0].stat().st_mtime_ns
    assert len(written) == 1  # the per-tick controller program (the others may compile under the 1 s floor)
    out = _episode(arena, tmp_path / "e2", on, script=COUNT_HITS)
    assert int(out.split("hits")[-1]) >= 1
    assert advance() == written and written[0].stat().st_mtime_ns == stamp  # loaded, not written again
    assert Path(tmp_path / "e2" / "summary.json").read_text() == Path(tmp_path / "e1" / "summary.json").read_text()


def test_a_kept_export_is_loaded_instead_of_traced(tmp_path):
    """``compile_program`` keeps the exported lowering: a second compile under the same key loads
    it without tracing the function again and gives the same outputs (as a pytree); a damaged file
    is exported again; another key or the cache off does not load it."""
    traces = []

    @jax.jit
    def program(x, params):
        traces.append(1)
        return {"sum": x.sum(axis=1) * params["scale"], "steps": (x.max(axis=1), jnp.cumsum(x, axis=1))}

    args = (np.arange(12, dtype=np.float32).reshape(3, 4), {"scale": np.float32(2.0)})
    direct = jax.tree.map(np.asarray, program(*args))
    jax.clear_caches()
    traces.clear()
    with compile_cache.using(tmp_path / "c"):
        first = compile_cache.compile_program(program, args, key="program-a")
        kept = sorted(p.name for p in (tmp_path / "c" / "exported").iterdir())
        assert len(kept) == 2 and {Path(k).suffix for k in kept} == {".stablehlo", ".tree"}
        assert len(traces) == 1
        jax.clear_caches()
        second = compile_cache.compile_program(program, args, key="program-a")
        assert len(traces) == 1  # loaded, not traced
        for out in (first(*args), second(*args)):
            jax.tree.map(np.testing.assert_array_equal, jax.tree.map(np.asarray, out), direct)
        (tmp_path / "c" / "exported" / kept[0]).write_bytes(b"not a program")
        jax.clear_caches()
        again = compile_cache.compile_program(program, args, key="program-a")
        assert len(traces) == 2  # the damaged file was exported anew
        jax.tree.map(np.testing.assert_array_equal, jax.tree.map(np.asarray, again(*args)), direct)
        jax.clear_caches()
        compile_cache.compile_program(program, args, key="program-b")
        assert len(traces) == 3 and len(list((tmp_path / "c" / "exported").iterdir())) == 4
    compile_cache.disable()
    jax.clear_caches()
    try:
        compile_cache.compile_program(program, args, key="program-a")
        assert len(traces) == 4  # cache off: compiled directly
    finally:
        compile_cache.enable(Path(os.environ[compile_cache.ENV]))


def test_a_program_export_refuses_is_compiled_directly_and_nothing_is_kept(tmp_path):
    """A host callback cannot be serialised by ``jax.export``: ``compile_program`` compiles the
    function as it is (the right outputs, JAX's own executable) and keeps no exported file."""
    program = jax.jit(lambda x: jax.pure_callback(lambda a: np.asarray(a) * 2, jax.ShapeDtypeStruct(x.shape, x.dtype),
                                                  x) + 1)
    x = np.arange(3.0, dtype=np.float32)
    with compile_cache.using(tmp_path / "c"):
        compiled = compile_cache.compile_program(program, (x,), key="callback")
        np.testing.assert_array_equal(compiled(x), [1.0, 3.0, 5.0])
        assert not isinstance(compiled, compile_cache.Executable)
        assert not (tmp_path / "c" / "exported").exists()
    assert "host_callbacks" in compile_cache.REFUSED["callback"]


def test_an_export_that_cannot_be_written_is_compiled_without_a_second_trace(tmp_path, monkeypatch):
    """No ``flatbuffers`` (or a read-only folder): the export is compiled as it is, traced once, with
    the right outputs, and nothing is kept."""
    traces = []

    @jax.jit
    def program(x):
        traces.append(1)
        return x * 3 + 1

    def unwritable(*_):
        raise ImportError("no module named flatbuffers")

    monkeypatch.setattr(compile_cache, "_store", unwritable)
    x = np.arange(4.0, dtype=np.float32)
    jax.clear_caches()
    with compile_cache.using(tmp_path / "c"):
        compiled = compile_cache.compile_program(program, (x,), key="unwritable")
        np.testing.assert_array_equal(compiled(x), [1.0, 4.0, 7.0, 10.0])
        assert isinstance(compiled, compile_cache.Executable) and len(traces) == 1
        assert not (tmp_path / "c" / "exported").exists()
