"""The sweep's arenas: generated from seeds with the config's spec overrides (at each of the
config's sizes), or read from files.

Runs before any compute, so a seed that cannot be generated or a malformed arena file stops
the sweep with a one-line error naming it.
"""

from __future__ import annotations

from functools import lru_cache

from bugjax.errors import BugjaxError
from bugjax.sweep.config import ArenaRef, SweepConfig


@lru_cache(maxsize=4096)
def _arena(ref: ArenaRef, spec: tuple):
    from envgen import ArenaError, ArenaSpec
    from envgen import generate as gen
    from envgen import io_json

    try:
        if ref.file:
            return io_json.load(ref.file)
        base = ArenaSpec.from_dict(dict(spec))
        return gen.generate(base.with_size(ref.size) if ref.size else base, ref.seed)
    except ArenaError as exc:
        what = f"arena file {ref.file}" if ref.file else f"arena seed {ref.seed}"
        what += f" at size {ref.size:g} m" if ref.size else ""
        raise BugjaxError(f"{what}: {exc}") from None


def arena(config: SweepConfig, index: int):
    """The ``envgen.arena.Arena`` at position ``index`` of the config's arena list (cached)."""
    return _arena(config.arenas[index], config.spec)


def arenas(config: SweepConfig) -> list:
    """Every arena of the sweep, in config order."""
    return [arena(config, i) for i in range(len(config.arenas))]
