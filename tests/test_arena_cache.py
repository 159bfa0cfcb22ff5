"""Generated arenas kept on disk (``bugjax._src.sweep.arena_cache``): a kept arena is the arena the
generator makes, read back by a later build instead of generated; another generator version,
other settings or a damaged file miss; with the compilation cache off nothing is kept."""

from __future__ import annotations

import numpy as np
import pytest

from bugjax._src.sweep import arena_cache, toml_config
from bugjax._src.sweep import arenas as arena_io
from envgen import ArenaSpec
from envgen.generate import generate

SEEDS = [7, 3, 11]


@pytest.fixture
def cache(tmp_path, monkeypatch):
    """The compilation cache on in ``tmp_path`` (what ``compile_cache.enable`` exports), this
    process's built arenas forgotten before and after."""
    monkeypatch.setenv(arena_cache.JAX_ENV, str(tmp_path))
    monkeypatch.setattr(arena_io, "_built", {})
    return tmp_path / arena_cache.FOLDER


def _config(**arenas):
    return toml_config.parse({"name": "kept", "algorithms": ["com"], "arenas": {"seeds": SEEDS, **arenas}},
                             source="kept.toml")


def test_a_kept_arena_is_the_generated_one_and_is_read_back_instead_of_generated(cache, monkeypatch):
    config = _config()
    first = arena_io.arenas(config)
    assert len(list(cache.glob("*.npz"))) == len(SEEDS)
    monkeypatch.setattr(arena_io, "_built", {})  # a later process: nothing built in it yet

    def refuse(*_):
        raise AssertionError("generated although kept")

    monkeypatch.setattr(arena_io.gen, "generate", refuse)
    again = arena_io.arenas(config)
    spec = ArenaSpec.from_dict(dict(config.spec))
    for seed, a, b in zip(SEEDS, first, again):
        fresh = generate(spec, seed)
        assert a == fresh and b == fresh and b is not a
        assert b.study_optimal_length == fresh.study_optimal_length  # kept with it, not recomputed
        assert not b.grid.flags.writeable and not b.walls.flags.writeable


def test_another_generator_version_or_other_settings_miss(cache, monkeypatch):
    spec = ArenaSpec()
    arena = generate(spec, 5)
    assert arena_cache.store(arena, spec, 5)
    assert arena_cache.load(spec, 5) == arena
    assert arena_cache.load(spec, 6) is None
    assert arena_cache.load(spec.with_size(10.0), 5) is None
    monkeypatch.setattr(arena_cache, "generator_version", lambda: "another-envgen")
    assert arena_cache.load(spec, 5) is None


def test_the_generator_version_is_envgens_source(monkeypatch):
    arena_cache.generator_version.cache_clear()
    try:
        before = arena_cache.generator_version()
        real = arena_cache.version.source_files
        monkeypatch.setattr(arena_cache.version, "source_files", lambda names: {
            **real(names), "envgen/changed.py": real(names)["envgen/generate.py"]})
        arena_cache.generator_version.cache_clear()
        assert arena_cache.generator_version() != before
    finally:
        arena_cache.generator_version.cache_clear()


def test_a_damaged_file_is_a_miss_and_is_removed(cache):
    spec = ArenaSpec()
    assert arena_cache.store(generate(spec, 5), spec, 5)
    (path,) = cache.glob("*.npz")
    path.write_bytes(path.read_bytes()[:100])
    assert arena_cache.load(spec, 5) is None and not path.exists()


def test_with_the_compilation_cache_off_nothing_is_kept(tmp_path, monkeypatch):
    monkeypatch.delenv(arena_cache.JAX_ENV, raising=False)
    monkeypatch.setattr(arena_io, "_built", {})
    assert arena_cache.folder() is None
    got = arena_io.arenas(_config())
    assert [a.seed for a in got] == SEEDS and not list(tmp_path.rglob("*.npz"))


def test_arenas_at_other_sizes_are_kept_apart(cache):
    sized = toml_config.parse({"name": "kept", "algorithms": ["com"], "arenas": {"seeds": [3], "sizes": [10.0, 14.0]}},
                              source="kept.toml")
    a, b = arena_io.arenas(sized)
    assert a.grid.shape != b.grid.shape
    assert len(list(cache.glob("*.npz"))) == 2
    assert np.all(arena_cache.load(ArenaSpec.from_dict(dict(sized.spec)).with_size(10.0), 3).grid == a.grid)
