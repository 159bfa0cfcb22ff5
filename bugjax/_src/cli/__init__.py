"""The ``bugjax`` console script: a thin layer over the Python API.

Each subcommand is a module of this package with ``register(parser)``, which adds its arguments
and sets ``func`` to ``func(args) -> int``. Only the command being run is imported (its module
imports jax and mujoco at the top), so ``bugjax --help`` lists :data:`COMMANDS` without them.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from bugjax._src import __version__
from bugjax._src.errors import BugjaxError
from envgen.errors import ArenaError

# Subcommands in the order `bugjax --help` lists them, with their one-line help.
COMMANDS = {
    "demo": "run the embedded quick sweep and its report; print where results went",
    "arena": "generate arenas (or import a ROS map) and write MJCF, PNG, JSON, mesh",
    "episode": "run one episode (MuJoCo C or MJX): trajectory, plot, transition log, video",
    "sweep": "run a sweep config (TOML or built-in name) into DIR/episodes.parquet",
    "report": "figures and report.md (paper vs ours) from sweep folders",
    "reproduce": "run fig11, fig13 and fig14 and write the report",
    "bench": "measure throughput (physics, ...)",
    "explore": "browse sweeps in a local web page: overview, episode table, paired view, MuJoCo C replays",
    "train": "train a navigator (MLP or GRU) with evolution strategies into DIR/policy.npz",
}


# Libraries whose own warnings (deprecations, internal casts) never concern the user's run.
QUIET_MODULES = r"(jax|jaxlib|mujoco|ray|pyarrow|pandas|matplotlib|statsmodels|scipy|trimesh|imageio|absl)(\..*)?$"


def _quiet() -> None:
    """Each warning once per run, and none from the libraries' internals (bugjax's own warnings,
    which concern the run, still show)."""
    warnings.simplefilter("once")
    warnings.filterwarnings("ignore", module=QUIET_MODULES)


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error and exit status 2."""

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def _command(argv: list[str]) -> str | None:
    """The subcommand named in ``argv`` (the first word that is not an option), if known."""
    for word in argv:
        if not word.startswith("-"):
            return word if word in COMMANDS else None
    return None


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The parser; the arguments of the command named in ``argv`` only (all of them if None)."""
    parser = _Parser(prog="bugjax",
                     description="Bug algorithms for robot navigation on MuJoCo/MJX physics, vmapped in JAX.")
    parser.add_argument("--version", action="version", version=f"bugjax {__version__}")
    parser.add_argument("--debug", action="store_true", help="show full tracebacks of errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    chosen = None if argv is None else _command(argv)
    for name, text in COMMANDS.items():
        p = sub.add_parser(name, help=text)
        if argv is None or name == chosen:
            importlib.import_module(f"{__name__}.{name}").register(p)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv
    if not debug:
        _quiet()
    try:
        parser = build_parser(argv)
        args = parser.parse_args(argv)
        return int(args.func(args) or 0)
    except (BugjaxError, ArenaError) as exc:
        if debug:
            raise
        command = _command(argv)
        print(f"bugjax{' ' + command if command else ''}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bugjax: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
