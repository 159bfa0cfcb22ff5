"""Options several commands share: how a sweep runs, and ``--set ALGORITHM.PARAM=VALUE`` (an
algorithm's own parameter)."""

from __future__ import annotations

from bugjax._src import compile_cache
from bugjax._src.errors import BugjaxError


def add_run_options(p, chunk_help: str) -> None:
    """``--backend``, ``--devices``, ``--chunk-size``, ``--physics``, ``--force``, ``--quiet`` and
    ``--no-compile-cache``, as ``sweep``, ``reproduce`` and ``demo`` share them."""
    p.add_argument("--backend", choices=("mjx", "mujoco"), help="override the config's backend")
    p.add_argument("--devices", type=int, metavar="N",
                   help="mjx: local JAX devices to shard over (default all); mujoco: worker processes "
                        "(default one per core)")
    p.add_argument("--chunk-size", metavar="K|auto", help=chunk_help)
    p.add_argument("--physics", choices=("jax", "warp"),
                   help="MJX's implementation (default: the config's, else jax); warp needs bugjax[warp] and a GPU")
    p.add_argument("--force", action="store_true", help="replace results of a different config in the folder")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    compile_cache.add_flag(p)


def add_set_option(p) -> None:
    """``--set NAME.PARAM=V``, repeatable: an algorithm's declared parameter (``AlgorithmSpec.params``)."""
    p.add_argument("--set", action="append", default=[], metavar="NAME.PARAM=V",
                   help="set an algorithm's own parameter, e.g. --set near_com.radius=2.5 (repeatable; "
                        "checked against the bounds the algorithm declares)")


def parse_sets(items, files=()) -> dict[tuple[str, str], float | str]:
    """``{(algorithm, param): value}`` of the ``--set`` items; a malformed one is a one-line BugjaxError.
    ``files``: ``(algorithm, name)`` pairs whose value is a path (``AlgorithmSpec.files``), kept as text."""
    out = {}
    for item in items or ():
        key, eq, text = item.partition("=")
        alg, dot, name = key.strip().partition(".")
        if not (eq and dot and alg and name):
            raise BugjaxError(f"--set {item!r}: expected ALGORITHM.PARAM=VALUE, e.g. near_com.radius=2.5")
        if (alg, name.strip()) in set(files):
            out[(alg, name.strip())] = text.strip()
            continue
        try:
            value = float(text)
        except ValueError:
            raise BugjaxError(f"--set {item!r}: {text.strip()!r} is not a number") from None
        out[(alg, name.strip())] = value
    return out
