"""The results version: a hash of the source code that decides an episode's outcome.

A sweep's config hash says *what* was run; the code version says *with which code*. Both go into
the manifest and every result row, a resumed sweep must match both, and ``bugjax report`` keeps
tables of different code versions apart. The versioned sources (:data:`VERSIONED`) are

* ``bugjax._src.control`` (the controllers), ``bugjax._src.rollout`` (the tick loop of both backends),
  ``bugjax._src.physics`` (MJX and MuJoCo C physics, rays, walls): every ``*.py`` file in them;
* ``bugjax._src.noise``, ``bugjax._src.robot`` (constants, command clipping) and ``bugjax._src.metrics``
  (success, path length, the counts in a result row);
* ``envgen`` (every ``*.py``): a generated arena is named by its seed, so the generator's code
  decides which arena an episode runs in, and ``envgen.paths`` its optimal length.

Not versioned: the robot MJCF, hashed by content in the config hash (only the model the config
uses, so adding a second robot model changes no footbot result); the sweep engine, storage,
report, CLI and bench (layout and bookkeeping: which row holds which episode is recorded in the
row's own labels). The files are read by module spec (``importlib.util.find_spec``, no import of
the packages themselves), named by their package path (``bugjax/_src/control/obs.py``), sorted, with
line endings normalised, so an installed wheel, an editable install and a source tree on
``PYTHONPATH`` give the same version.
"""

from __future__ import annotations

import hashlib
import importlib.util
from functools import lru_cache
from pathlib import Path

from bugjax._src.errors import BugjaxError

# Packages (every *.py below them) and single modules whose source is the results version.
VERSIONED = ("bugjax._src.control", "bugjax._src.rollout", "bugjax._src.physics", "bugjax._src.noise", "bugjax._src.robot",
             "bugjax._src.metrics", "envgen")
UNVERSIONED = "unversioned"  # what tables written before code versions existed read as


def source_files(names=VERSIONED) -> dict[str, Path]:
    """``{package path: file}`` of the versioned sources, e.g. ``'bugjax/_src/noise.py'``."""
    files = {}
    for name in names:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None and not spec.submodule_search_locations:
            raise BugjaxError(f"cannot find the source of {name}; reinstall bugjax")
        prefix = name.replace(".", "/")
        if spec.submodule_search_locations:  # a package: every *.py below it
            for root in map(Path, spec.submodule_search_locations):
                for path in root.rglob("*.py"):
                    rel = path.relative_to(root)
                    if "__pycache__" not in rel.parts:
                        files[f"{prefix}/{rel.as_posix()}"] = path
        else:
            files[f"{prefix}.py"] = Path(spec.origin)
    return files


def digest(files: dict[str, bytes]) -> str:
    """16 hex digits of SHA-256 over the sorted ``(path, content)`` pairs, CRLF read as LF."""
    h = hashlib.sha256()
    for rel in sorted(files):
        content = files[rel].replace(b"\r\n", b"\n")
        h.update(f"{rel}\0{hashlib.sha256(content).hexdigest()}\n".encode())
    return h.hexdigest()[:16]


@lru_cache(maxsize=1)
def code_version() -> str:
    """The results version of the installed code (computed once per process)."""
    return digest({rel: path.read_bytes() for rel, path in source_files().items()})


@lru_cache(maxsize=1)
def program_version() -> str:
    """A digest of the source a compiled sweep program is built from (the results version's, the
    sweep package's and the compile cache's): what a kept exported program
    (``compile_cache.compile_program``) must have been made by."""
    names = (*VERSIONED, "bugjax._src.sweep", "bugjax._src.compile_cache")
    return digest({rel: path.read_bytes() for rel, path in source_files(names).items()})


def mismatch(what: str, old: str, new: str) -> str:
    """One line naming two code versions, e.g. for a refused resume."""
    return f"{what} code version {old}, this code is version {new}"
