"""Branch-free bug-algorithm controllers: ``step(params, state, obs, key) -> (state, command)``.

Public API: ``ALGORITHMS`` (built-in name -> id), ``ALGORITHM_NAMES``, ``BUILTIN`` (the
``Registry`` of the built-ins), ``Registry``, ``AlgorithmSpec``, ``algorithm_id``,
``ControlParams``, ``ControlState``, ``init_state``, ``Obs``, ``make_obs``, ``step``, and the
mode/event codes in ``bugjax.control.state``. Each algorithm is one module of
``bugjax.control.algorithms``; user algorithms load through ``bugjax.control.user``. This
package never imports a physics backend.
"""

from bugjax.control.algorithms import ALGORITHM_NAMES, ALGORITHMS, BUILTIN, Registry, algorithm_id
from bugjax.control.machine import step
from bugjax.control.obs import Obs, make_obs
from bugjax.control.params import ControlParams, default_params
from bugjax.control.spec import AlgorithmSpec
from bugjax.control.state import ControlState, init_state

__all__ = [
    "ALGORITHMS",
    "ALGORITHM_NAMES",
    "AlgorithmSpec",
    "BUILTIN",
    "ControlParams",
    "ControlState",
    "Obs",
    "Registry",
    "algorithm_id",
    "default_params",
    "init_state",
    "make_obs",
    "step",
]
