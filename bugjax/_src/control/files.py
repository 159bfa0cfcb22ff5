"""An algorithm's file settings (``AlgorithmSpec.files``): a path in a config, arrays in a run.

A sweep names each file of its algorithms once (``[control.<algorithm>] name = "path"``, a path
relative to the config, or ``--set <algorithm>.<name>=path``); the config keeps the rows
``(algorithm, name, absolute path, sha256)`` and hashes the content. ``arrays`` reads them, once
per file version, through the algorithm's ``load`` into the arrays that ride in
``ControlParams.algo``; a file whose content no longer has the recorded hash is refused at every
call, so what runs is what the hash names.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from bugjax._src.errors import BugjaxError

_LOADED: dict = {}  # (algorithm, ((name, path, sha), ...)) -> {key: array}


def sha256(path: Path, where: str) -> str:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError as exc:
        raise BugjaxError(f"{where}: cannot read {path} ({exc.strerror or exc})") from None


def row(spec, name: str, value, where: str, base=None) -> tuple[str, str, str, str]:
    """``(algorithm, name, path, sha256)`` of file setting ``name`` of ``spec`` set to ``value``
    (a path, relative to ``base``); one-line BugjaxError if it is not a readable file."""
    if not isinstance(value, str) or not value:
        raise BugjaxError(f"{where}.{name}: must be a file path (a string), got {value!r}")
    path = Path(value).expanduser()
    if not path.is_absolute() and base is not None:
        path = Path(base) / path
    path = path.resolve()
    if not path.is_file():
        raise BugjaxError(f"{where}.{name}: no such file {path}")
    spec.load({name: path})  # read it now: a bad file is refused before anything runs
    return spec.name, name, str(path), sha256(path, f"{where}.{name}")


def missing(specs, rows) -> None:
    """One-line BugjaxError naming the first file setting of ``specs`` that ``rows`` does not set."""
    have = {(a, n) for a, n, _, _ in rows}
    for spec in specs:
        for name in spec.files:
            if (spec.name, name) not in have:
                raise BugjaxError(f"algorithm {spec.name} needs its {name}: set [control.{spec.name}] "
                                  f'{name} = "file" in the config, or --set {spec.name}.{name}=FILE')


def arrays(specs, rows) -> dict:
    """``{algorithm: {key: array}}`` the files of ``rows`` give (each read once per version)."""
    by_name = {s.name: s for s in specs}
    out = {}
    for alg in sorted({a for a, _, _, _ in rows}):
        mine = tuple(sorted((n, p, h) for a, n, p, h in rows if a == alg))
        for n, p, h in mine:  # every time: a file changed on disk is refused, cached or not
            if sha256(Path(p), f"[control.{alg}].{n}") != h:
                raise BugjaxError(f"[control.{alg}].{n}: {p} changed since the config was read; load the "
                                  "config again")
        key = (alg, mine)
        if key not in _LOADED:
            _LOADED[key] = {k: np.asarray(v, np.float32) for k, v in
                            by_name[alg].load({n: Path(p) for n, p, _ in mine}).items()}
        out[alg] = _LOADED[key]
    return out


def check_arenas(specs, rows, seeds) -> None:
    """Each algorithm's ``check_arenas`` on its files and the sweep's generated arena ``seeds``."""
    for spec in specs:
        mine = {n: Path(p) for a, n, p, _ in rows if a == spec.name}
        if mine:
            spec.check_arenas(mine, tuple(seeds))
