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

from bugjax._src.gl import check_backend

check_backend()  # before anything imports MuJoCo

from bugjax._src import __version__  # noqa: E402
from bugjax._src.api import (  # noqa: E402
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
from bugjax._src.control import ALGORITHM_NAMES as ALGORITHMS  # noqa: E402
from bugjax._src.control import AlgorithmSpec, ControlParams  # noqa: E402
from bugjax._src.control.spec import Param  # noqa: E402
from bugjax import env  # noqa: E402

__all__ = [
    "ALGORITHMS",
    "AlgorithmSpec",
    "ControlParams",
    "Episode",
    "Noise",
    "Param",
    "SweepResult",
    "__version__",
    "env",
    "generate_arena",
    "load_arena",
    "load_config",
    "load_sweep",
    "report",
    "run_episode",
    "sweep",
]
