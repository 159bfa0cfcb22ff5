"""The ``bugjax`` console script.

Each subcommand lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` to a callable
``func(args) -> int``. Modules import heavy dependencies (jax, mujoco) inside
``func``, so ``bugjax --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from bugjax._src import __version__
from bugjax._src.errors import BugjaxError
from envgen.errors import ArenaError

# Subcommand modules, in the order `bugjax --help` lists them.
COMMANDS = ("demo", "arena", "episode", "sweep", "report", "reproduce", "bench")


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error and exit status 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="bugjax",
        description="Bug algorithms for robot navigation on MuJoCo/MJX physics, vmapped in JAX.",
    )
    parser.add_argument("--version", action="version", version=f"bugjax {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMANDS:
        importlib.import_module(f"bugjax._src.cli.{name}").register(sub)
    return parser


def _check_gl_backend() -> None:
    """Import MuJoCo now if ``MUJOCO_GL`` is set: MuJoCo loads that OpenGL backend on import, and
    an unavailable one (e.g. osmesa without libosmesa) would otherwise crash deep in a command."""
    import os

    gl = os.environ.get("MUJOCO_GL")
    if not gl:
        return
    try:
        import mujoco  # noqa: F401
    except Exception as exc:  # noqa: BLE001 - any backend load failure is the same user problem
        raise BugjaxError(
            f"MuJoCo cannot load the OpenGL backend MUJOCO_GL={gl} ({type(exc).__name__}); use "
            "MUJOCO_GL=egl (GPU or Mesa EGL), install OSMesa (apt-get install libosmesa6) for "
            "MUJOCO_GL=osmesa, or unset MUJOCO_GL"
        ) from None


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        _check_gl_backend()
        return int(args.func(args) or 0)
    except (BugjaxError, ArenaError) as exc:
        print(f"bugjax {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bugjax: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
