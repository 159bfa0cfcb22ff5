"""JAX's persistent compilation cache, on by default for the ``bugjax`` commands that compile.

An MJX sweep program takes 10-60 s to compile; with the cache a second run of the same program
(same config shape, same code, same JAX and device) loads it from disk instead. The cache lives
in a user cache folder: ``$BUGJAX_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/bugjax/jax``, else
``~/.cache/bugjax/jax``. ``--no-compile-cache`` turns it off for one command. :func:`enable`
also exports ``JAX_COMPILATION_CACHE_DIR``, so worker processes (the MuJoCo C pool) share it;
:func:`disable` clears both. JAX keys entries by the program, its compile options, the JAX
version and the device, so a stale entry is never loaded; deleting the folder is always safe.

A warm compile from JAX's cache still traces and lowers the program first, seconds for a sweep
program. :func:`compile` skips both: it keeps the program's lowering, exported with
``jax.export`` (StableHLO), in ``exported/`` beside JAX's entries, under a digest of the caller's
key (what the program is built from: for a sweep, its program key and the code version), the
JAX version and the arguments' shapes, dtypes and shardings. A later process deserialises it
and compiles that, which JAX's cache answers; the exported module is the one compiled the first
time too, so both runs compile the same module.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import sys
import uuid
from contextlib import contextmanager, suppress
from pathlib import Path

import jax
import jaxlib
from jax.experimental.compilation_cache import compilation_cache as jax_cache

from bugjax._src.errors import BugjaxError

ENV = "BUGJAX_CACHE_DIR"
JAX_ENV = "JAX_COMPILATION_CACHE_DIR"
HITS_EVENT = "/jax/compilation_cache/cache_hits"  # jax.monitoring event of a program loaded from the cache
# Programs jax.export refused this process, by key: the first line of its reason (compiled directly).
REFUSED: dict[str, str] = {}
# The errors jax.export itself raises for a program it will not serialise, which then compiles
# directly: NotImplementedError("serialization of host_callbacks is not yet implemented") for a
# host callback (tests/test_compile_cache.py), ValueError for a custom call outside its
# compatibility guarantee (MuJoCo Warp's FFI call under physics = "warp").
EXPORT_REFUSALS = (NotImplementedError, ValueError)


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


def active() -> Path | None:
    """The cache folder this process compiles into, or None when the cache is off."""
    value = jax.config.jax_compilation_cache_dir
    return Path(value) if value else None


class Executable:
    """A compiled exported program called like the jitted function it came from: pytree
    arguments in, pytree outputs out (``out_tree``); ``memory_analysis`` as ``jax.stages.Compiled``'s."""

    def __init__(self, compiled, out_tree):
        self.compiled, self.out_tree = compiled, out_tree

    def __call__(self, *args):
        return jax.tree.unflatten(self.out_tree, self.compiled(*jax.tree.leaves(args)))

    def memory_analysis(self):
        return self.compiled.memory_analysis()


def _digest(key: str, leaves) -> str:
    h = hashlib.sha256(key.encode())
    h.update(f"{jax.__version__} {jaxlib.__version__} x64={jax.config.jax_enable_x64}".encode())
    for x in leaves:
        h.update(f"{x.shape} {x.dtype} {getattr(x, 'sharding', None)}".encode())
    return h.hexdigest()[:32]


def _load(path: Path):
    """``(Exported, out_tree)`` stored at ``path``, or None when absent or unreadable (then removed)."""
    try:
        blob = path.with_suffix(".stablehlo").read_bytes()
        out_tree = pickle.loads(path.with_suffix(".tree").read_bytes())
        return jax.export.deserialize(bytearray(blob)), out_tree
    except FileNotFoundError:
        return None
    except Exception:  # written by another JAX or cut short: export it again
        for suffix in (".stablehlo", ".tree"):
            path.with_suffix(suffix).unlink(missing_ok=True)
        return None


def _store(path: Path, exported, out_tree) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    for suffix, data in ((".tree", pickle.dumps(out_tree)), (".stablehlo", exported.serialize())):
        tmp = path.with_suffix(f".{uuid.uuid4().hex}.tmp")
        tmp.write_bytes(data)
        os.replace(tmp, path.with_suffix(suffix))


def compile_program(jitted, args: tuple, key: str):
    """``jitted`` compiled for ``args``: through its exported lowering kept under ``key`` in the
    cache folder when the cache is on (see the module docstring), else ``lower(...).compile()``.
    A program ``jax.export`` refuses (``EXPORT_REFUSALS``: a host callback, or a custom call such as
    MuJoCo Warp's FFI call under ``physics = "warp"``) is compiled directly, with the reason kept in
    ``REFUSED``. One it exports but
    cannot write (a read-only folder, no ``flatbuffers``) is compiled from that export, not traced again."""
    folder = active()
    if folder is None:
        return jitted.lower(*args).compile()
    leaves, in_tree = jax.tree.flatten(args)
    path = folder / "exported" / _digest(key, leaves)
    found = _load(path)
    if found is None:
        trees = []

        def flat(*xs):
            out = jitted(*jax.tree.unflatten(in_tree, xs))
            trees.append(jax.tree.structure(out))
            return jax.tree.leaves(out)

        try:
            exported = jax.export.export(jax.jit(flat))(*leaves)
        except EXPORT_REFUSALS as refusal:
            REFUSED[key] = str(refusal).splitlines()[0]
            return jitted.lower(*args).compile()
        found = exported, trees[-1]
        # a read-only folder, or no flatbuffers to write it with: the export runs without being kept
        with suppress(OSError, ImportError):
            _store(path, *found)
    exported, out_tree = found
    return Executable(jax.jit(exported.call).lower(*leaves).compile(), out_tree)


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
