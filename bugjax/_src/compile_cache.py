"""JAX's persistent compilation cache, on by default for the ``bugjax`` commands that compile.

An MJX sweep program takes 10-60 s to compile; with the cache a second run of the same program
(same config shape, same code, same JAX and device) loads it from disk instead. The cache lives
in a user cache folder: ``$BUGJAX_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/bugjax/jax``, else
``~/.cache/bugjax/jax``. ``--no-compile-cache`` turns it off for one command. :func:`enable`
also exports ``JAX_COMPILATION_CACHE_DIR``, so worker processes (the MuJoCo C pool) share it;
:func:`disable` clears both. JAX keys entries by the program, its compile options, the JAX
version and the device, so a stale entry is never loaded; deleting the folder is always safe.
"""

from __future__ import annotations

import os
import sys
from contextlib import contextmanager
from pathlib import Path

from jax.experimental.compilation_cache import compilation_cache as jax_cache

from bugjax._src.errors import BugjaxError

ENV = "BUGJAX_CACHE_DIR"
JAX_ENV = "JAX_COMPILATION_CACHE_DIR"
HITS_EVENT = "/jax/compilation_cache/cache_hits"  # jax.monitoring event of a program loaded from the cache


def folder() -> Path:
    """Where the cache lives (see the module docstring); not created here."""
    if os.environ.get(ENV):
        return Path(os.environ[ENV]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base).expanduser() / "bugjax" / "jax"


def enable(path: Path | None = None) -> Path:
    """Turn the persistent cache on in ``path`` (default :func:`folder`) for this process and
    the processes it starts; must run before the first compile to take effect. Does not import
    jax (which reads ``JAX_COMPILATION_CACHE_DIR`` when it starts), so XLA flags can still be set."""

    path = Path(path) if path is not None else folder()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise BugjaxError(f"cannot create the compilation cache folder {path} ({exc.strerror or exc}); set "
                          f"{ENV} to a writable folder or pass --no-compile-cache") from None
    os.environ[JAX_ENV] = str(path)
    _set(str(path))
    return path


def disable() -> None:
    """Turn the persistent cache off for this process and the processes it starts."""
    os.environ.pop(JAX_ENV, None)
    _set(None)


@contextmanager
def using(path: Path):
    """The cache in ``path`` for the ``with`` block, then back to what it was (on or off)."""
    before = os.environ.get(JAX_ENV)
    try:
        yield enable(path)
    finally:
        if before:
            enable(Path(before))
        else:
            disable()


def _set(value: str | None) -> None:
    """Point a running jax at ``value`` (a jax not yet imported reads the environment); JAX opens
    its cache once, so an open one is reset to be opened again in the new folder."""
    if "jax" in sys.modules:
        sys.modules["jax"].config.update("jax_compilation_cache_dir", value)
        jax_cache.reset_cache()


def add_flag(parser) -> None:
    """``--no-compile-cache`` on a subcommand's parser."""
    parser.add_argument("--no-compile-cache", dest="compile_cache", action="store_false",
                        help=f"do not use the persistent compilation cache (default: on, in {ENV} or "
                             "~/.cache/bugjax/jax)")


def apply(args) -> Path | None:
    """Enable or disable the cache as the parsed ``args`` ask; returns the folder when on."""
    if getattr(args, "compile_cache", True):
        return enable()
    disable()
    return None


def entries(path: Path) -> list[Path]:
    """The cache files under ``path`` (empty when it does not exist)."""
    path = Path(path)
    return sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else []
