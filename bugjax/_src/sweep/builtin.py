"""The study's experiment configs shipped inside the package (``experiments/*.toml``).

``experiments/`` is installed as the package ``bugjax.experiments`` (see ``pyproject.toml``),
so ``bugjax sweep quick`` and ``bugjax demo`` find the configs in an installed wheel too; they
are read through ``importlib.resources``, never relative to a checkout.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

PACKAGE = "bugjax.experiments"


def _folder():
    return resources.files(PACKAGE)


def names() -> list[str]:
    """Built-in config names, e.g. ``["fig11_odometry", ..., "quick"]``."""
    return sorted(p.name[: -len(".toml")] for p in _folder().iterdir() if p.name.endswith(".toml"))


def text(name: str) -> str:
    """The TOML text of the built-in config ``name``."""
    return (_folder() / f"{name}.toml").read_text()


def resolve(arg) -> tuple[str | None, str, Path | None]:
    """``(toml_text, source, base_dir)`` for a config path or a built-in name.

    An existing file wins; otherwise a bare name (``quick``, ``fig11_odometry``, with or
    without ``.toml``) selects the built-in config. ``toml_text`` is None for a file, which
    the caller reads itself (so an unreadable file gets its own error).
    """
    path = Path(arg)
    if path.exists() or len(path.parts) > 1:
        return None, str(path), path.parent
    stem = path.name[: -len(".toml")] if path.name.endswith(".toml") else path.name
    if stem in names():
        return text(stem), f"{PACKAGE}/{stem}.toml", None
    return None, str(path), path.parent
