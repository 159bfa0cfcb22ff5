"""Value checks shared by the sweep config's TOML sections (``bugjax._src.sweep.toml_config``,
``bugjax._src.sweep.noise_grid``): each one returns the validated value or raises a ``BugjaxError``
that names where in the config it is (``where``) and what is wrong, so every section reports a
bad number, key or seed list the same way.
"""

from __future__ import annotations

import math

from bugjax._src import limits
from bugjax._src.errors import BugjaxError, closest


def fail(where: str, message: str):
    raise BugjaxError(f"{where}: {message}")


def keys(table, known, where: str) -> dict:
    """``table`` itself, once it is a table whose every key is one of ``known``."""
    if not isinstance(table, dict):
        fail(where, f"must be a table, got {type(table).__name__}")
    for key in table:
        if key not in known:
            fail(where, f"unknown key {key!r}{closest(key, known)}; known: {', '.join(known)}")
    return table


def number(value, where: str, lo=None, hi=None, positive=False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        fail(where, f"must be a finite number, got {value!r}")
    value = float(value)
    if positive and value <= 0:
        fail(where, f"must be > 0, got {value:g}")
    if lo is not None and value < lo:
        fail(where, f"must be >= {lo:g}, got {value:g}" + (" (noise cannot be negative)" if lo == 0 else ""))
    if hi is not None and value > hi:
        fail(where, f"must be <= {hi:g}, got {value:g}" + (" (a probability is in [0, 1])" if hi == 1 else ""))
    return value


def integer(value, where: str, lo: int, hi: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        fail(where, f"must be an integer, got {value!r}")
    if not lo <= value <= hi:
        fail(where, f"must be in [{lo}, {hi}], got {value}")
    return value


def one_or_more(value, where: str) -> list:
    """A list as given, or a single value as a list of one; never empty."""
    items = value if isinstance(value, list) else [value]
    if not items:
        fail(where, "must not be empty")
    return items


def seeds(value, where: str, most: int) -> tuple[int, ...]:
    """Seeds as ``{start, count}`` or a list, at most ``most`` of them."""
    if isinstance(value, dict):
        keys(value, ("start", "count"), where)
        start = integer(value.get("start", 0), f"{where}.start", 0, limits.SEED_MAX)
        count = integer(value.get("count", 1), f"{where}.count", 1, most)
        if start + count - 1 > limits.SEED_MAX:
            fail(where, f"seeds {start}..{start + count - 1} pass the largest seed {limits.SEED_MAX}")
        return tuple(range(start, start + count))
    items = one_or_more(value, where)
    if len(items) > most:
        fail(where, f"lists {len(items)} seeds, more than {most}")
    out = tuple(integer(s, f"{where}[{i}]", 0, limits.SEED_MAX) for i, s in enumerate(items))
    if len(set(out)) != len(out):
        dup = next(s for s in out if out.count(s) > 1)
        fail(where, f"seed {dup} is listed twice")
    return out
