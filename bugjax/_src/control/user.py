"""User-written algorithms: ``path/to/file.py:NAME`` names an ``AlgorithmSpec`` in a Python file.

``registry_for(names, base)`` is the registry of one run: the built-ins, then each user
algorithm in the order named (ids assigned here, at run time), so built-ins and user algorithms
run vmapped in the same compiled program. A reference is told from a built-in name by its
``:``; a relative path is taken from ``base`` (a sweep config's folder, or the working folder
for ``bugjax episode``). Every problem with the file (missing, a syntax error, an exception while
importing, no such attribute, not a spec, a bad field, a path that is not a ``.py`` file) is a
one-line BugjaxError naming the file. A loaded spec is then held to the plug-in contract
(``bugjax._src.control.contract``): each hook runs once under ``jax.eval_shape`` and must return
its declared shape and dtype, before anything compiles; a hook that raises is reported as
``algorithm NAME (FILE): hook HOOK raised TYPE: message``.
"""

from __future__ import annotations

import hashlib
import importlib.util
import sys
from pathlib import Path

from bugjax._src.control import contract
from bugjax._src.control.registry import BUILTIN, Registry, _check
from bugjax._src.errors import BugjaxError


def is_reference(name: str) -> bool:
    """Whether ``name`` is a ``file.py:NAME`` reference rather than a built-in name."""
    return ":" in name


def split(ref: str, base: Path | str | None = None) -> tuple[Path, str]:
    """(absolute file path, attribute name) of ``ref``."""
    path, _, attr = ref.rpartition(":")
    if not path or not attr:
        raise BugjaxError(f"algorithm reference {ref!r} must be 'path/to/file.py:NAME'")
    p = Path(path).expanduser()
    if not p.is_absolute():
        p = Path(base or ".") / p
    return p.resolve(), attr


def file_sha256(ref: str, base=None) -> str:
    """SHA-256 of the referenced file's content (a config's hash covers it)."""
    path, _ = split(ref, base)
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as e:
        raise BugjaxError(f"algorithm file {path}: cannot read it ({e.strerror or e})") from None


_LOADED: dict = {}  # (path, content hash, attribute) -> spec: one object per file version


def load(ref: str, base=None):
    """The ``AlgorithmSpec`` that ``ref`` names, validated (the same object for the same file
    content, so repeated loads key the same compiled program)."""
    path, attr = split(ref, base)
    if path.is_dir():
        raise BugjaxError(f"algorithm file {path}: is a folder; give path/to/file.py:NAME")
    if not path.is_file():
        raise BugjaxError(f"algorithm file {path}: no such file; give path/to/file.py:NAME")
    if path.suffix != ".py":
        raise BugjaxError(f"algorithm file {path}: not a .py file; give path/to/file.py:NAME")
    cache = (str(path), file_sha256(str(path) + ":" + attr), attr)
    if cache not in _LOADED:
        spec = _load(path, attr)
        if spec.name in BUILTIN.names:
            raise BugjaxError(f"algorithm file {path}: name {spec.name!r} is a built-in algorithm's; "
                              "give the spec another name")
        given = ref.rpartition(":")[0]
        _LOADED[cache] = contract.check(spec, f"algorithm {spec.name} ({given})")
    return _LOADED[cache]


def _load(path: Path, attr: str):
    module_name = "bugjax_user_" + hashlib.sha256(str(path).encode()).hexdigest()[:12]
    spec = importlib.util.spec_from_file_location(module_name, path)
    if spec is None or spec.loader is None:
        raise BugjaxError(f"algorithm file {path}: Python cannot import it; give path/to/file.py:NAME")
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)
    except SyntaxError as e:
        raise BugjaxError(f"algorithm file {path}: syntax error at line {e.lineno}: {e.msg}") from None
    except Exception as e:  # the user's code: any failure is reported, in one line
        raise BugjaxError(f"algorithm file {path}: importing it raised {type(e).__name__}: {e}") from None
    sys.modules[module_name] = module
    if not hasattr(module, attr):
        raise BugjaxError(f"algorithm file {path}: has no attribute {attr!r}")
    return _check(getattr(module, attr), f"algorithm file {path}: {attr}")


def registry_for(names, base=None) -> tuple[Registry, tuple[str, ...]]:
    """(registry, algorithm names in ``names`` order): the built-ins plus the user algorithms."""
    extra, resolved = [], []
    for n in names:
        if is_reference(n):
            s = load(n, base)
            if s.name in BUILTIN.names:
                raise BugjaxError(f"algorithm file {split(n, base)[0]}: name {s.name!r} is a built-in "
                                  f"algorithm's; give the spec another name")
            if not any(s is e for e in extra):
                extra.append(s)
            resolved.append(s.name)
        else:
            resolved.append(BUILTIN.names[BUILTIN.id(n)])
    return BUILTIN.extended(extra), tuple(resolved)


def registry_of(users) -> Registry:
    """The registry of a sweep's ``user_algorithms`` rows ``(name, "file:attr", sha256)``; a file
    whose content changed since it was hashed is refused, so what runs is what the hash names."""
    for _, ref, sha in users:
        if file_sha256(ref) != sha:
            raise BugjaxError(f"algorithm file {split(ref)[0]}: changed since the config was read; "
                              "load the config again")
    return registry_for([ref for _, ref, _ in users])[0]
