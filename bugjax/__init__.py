"""bugjax: bug algorithms for robot navigation on MuJoCo physics, vmapped in JAX.

The public API (everything else lives in ``bugjax._src`` and is private):

- arenas: :func:`generate_arena`, :func:`load_arena`;
- one episode: :func:`run_episode` with :class:`Noise`, giving an :class:`Episode`;
- sweeps: :func:`sweep`, :func:`load_sweep`, :func:`load_config`, giving a :class:`SweepResult`,
  and :func:`report`;
- plug-ins: :class:`AlgorithmSpec`, its declared :class:`Param`, and the controller's
  :class:`ControlParams`;
- :data:`ALGORITHMS`: the built-in algorithm names;
- :mod:`bugjax.env`: the functional environment of the learned navigators (``bugjax train``).
"""

import importlib
from typing import TYPE_CHECKING

from bugjax._src.gl import check_backend

check_backend()  # before anything imports MuJoCo

from bugjax._src import __version__  # noqa: E402

# Each name is imported from its module on first use (PEP 562), so a command line that needs only
# the sweep engine does not import the report's statistics and plotting stack.
_PUBLIC = {
    "Episode": "bugjax._src.api", "Noise": "bugjax._src.api", "SweepResult": "bugjax._src.api",
    "generate_arena": "bugjax._src.api", "load_arena": "bugjax._src.api", "load_config": "bugjax._src.api",
    "load_sweep": "bugjax._src.api", "report": "bugjax._src.api", "run_episode": "bugjax._src.api",
    "sweep": "bugjax._src.api", "ALGORITHMS": "bugjax._src.control", "AlgorithmSpec": "bugjax._src.control",
    "ControlParams": "bugjax._src.control", "Param": "bugjax._src.control.spec", "env": "bugjax.env",
}
_RENAMED = {"ALGORITHMS": "ALGORITHM_NAMES"}

if TYPE_CHECKING:  # what type checkers and the API reference see
    from bugjax._src.api import (
        Episode,
        Noise,
        SweepResult,
        generate_arena,
        load_arena,
        load_config,
        load_sweep,
        report,
        run_episode,
        sweep,
    )
    from bugjax._src.control import ALGORITHM_NAMES as ALGORITHMS
    from bugjax._src.control import AlgorithmSpec, ControlParams
    from bugjax._src.control.spec import Param

    from bugjax import env


def __getattr__(name: str):
    if name not in _PUBLIC:
        raise AttributeError(f"module 'bugjax' has no attribute {name!r}")
    module = importlib.import_module(_PUBLIC[name])
    value = module if module.__name__ == f"bugjax.{name}" else getattr(module, _RENAMED.get(name, name))
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_PUBLIC))


__all__ = [  # _PUBLIC's names, spelled out for tools that read it statically
    "ALGORITHMS", "AlgorithmSpec", "ControlParams", "Episode", "Noise", "Param", "SweepResult", "__version__", "env",
    "generate_arena", "load_arena", "load_config", "load_sweep", "report", "run_episode", "sweep",
]
