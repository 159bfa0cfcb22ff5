"""Generated arenas kept on disk, by generator version, settings and seed.

A sweep's arena is a pure function of the generator's code, its settings (the ``ArenaSpec``
after the config's overrides and size) and the seed, yet building one takes tens of milliseconds
(the layout, the wall merge, the optimal path, the study's A*), and the process pool that builds
many pays seconds to start. So a generated arena, once built, is written as one ``.npz`` file
(no pickle) into ``arenas/`` of the compilation cache folder (``bugjax._src.compile_cache``:
``$BUGJAX_CACHE_DIR``), named by a digest of :func:`generator_version`, the spec's every field,
the size and the seed; the file repeats that key. A file whose key differs is a miss (and left
alone); one that cannot be read is a miss and is removed. The cache is on whenever the compilation cache is
(``compile_cache.enable`` exports ``JAX_COMPILATION_CACHE_DIR``, which worker processes inherit;
``--no-compile-cache`` turns both off). Arenas read from files are not kept. A read-only folder
keeps nothing and fails nothing. Deleting the folder is always safe.

:func:`generator_version` is the digest of envgen's source (``bugjax._src.sweep.version``) and
numpy's version (the generator draws from numpy's ``Generator``): a change to either misses.
"""

from __future__ import annotations

import hashlib
import json
import os
import uuid
from functools import lru_cache
from pathlib import Path

import numpy as np

from bugjax._src.sweep import version
from envgen import ArenaSpec
from envgen.arena import Arena

FOLDER = "arenas"
JAX_ENV = "JAX_COMPILATION_CACHE_DIR"  # compile_cache.JAX_ENV (not imported: that module imports jax)
ARRAYS = ("grid", "origin", "walls", "start", "target", "obstacles", "pillars")
SCALARS = ("seed", "resolution", "wall_height", "heading", "optimal_length", "source")


@lru_cache(maxsize=1)
def generator_version() -> str:
    """16 hex digits naming the generator: envgen's source and numpy's version."""
    files = {rel: path.read_bytes() for rel, path in version.source_files(("envgen",)).items()}
    files["numpy"] = np.__version__.encode()
    return version.digest(files)


def folder() -> Path | None:
    """Where arenas are kept, or None when the compilation cache is off."""
    root = os.environ.get(JAX_ENV, "").strip()
    return Path(root) / FOLDER if root else None


def key(spec: ArenaSpec, seed: int) -> str:
    """The JSON text an arena of ``spec`` and ``seed`` is kept under (with the generator version)."""
    return json.dumps({"generator": generator_version(), "spec": spec.to_dict(), "seed": int(seed)},
                      sort_keys=True, default=float)


def _path(where: Path, text: str) -> Path:
    return where / f"{hashlib.sha256(text.encode()).hexdigest()[:32]}.npz"


def load(spec: ArenaSpec, seed: int, where: Path | None = None) -> Arena | None:
    """The kept arena of ``spec`` and ``seed``, or None (cache off, absent, unreadable, another key)."""
    where = folder() if where is None else where
    if where is None:
        return None
    text = key(spec, seed)
    path = _path(where, text)
    try:
        with np.load(path, allow_pickle=False) as data:
            if str(data["key"]) != text:
                return None  # another arena's file under this name: never loaded, left alone
            meta = json.loads(str(data["meta"]))
            arena = Arena(spec=ArenaSpec.from_dict(meta.pop("spec")), **{n: data[n] for n in ARRAYS},
                          **{n: meta[n] for n in SCALARS})
            study = float(data["study_optimal_length"])
    except FileNotFoundError:
        return None
    except Exception:  # noqa: BLE001 (cut short or written by something else: built again)
        path.unlink(missing_ok=True)
        return None
    arena.__dict__["study_optimal_length"] = study  # the cached property, as computed when kept
    return arena


def store(arena: Arena, spec: ArenaSpec, seed: int, where: Path | None = None) -> bool:
    """Keep ``arena`` (generated from ``spec`` and ``seed``); False when the cache is off or the
    folder cannot be written."""
    where = folder() if where is None else where
    if where is None:
        return False
    text = key(spec, seed)
    path = _path(where, text)
    meta = {"spec": arena.spec.to_dict(), **{n: getattr(arena, n) for n in SCALARS}}
    tmp = path.with_name(f".{path.stem}.{uuid.uuid4().hex}.tmp.npz")
    try:
        where.mkdir(parents=True, exist_ok=True)
        np.savez(tmp, key=np.array(text), meta=np.array(json.dumps(meta)),
                 study_optimal_length=np.float64(arena.study_optimal_length),
                 **{n: np.asarray(getattr(arena, n)) for n in ARRAYS})
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)
        return False
    return True
