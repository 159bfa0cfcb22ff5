"""Branch-free bug-algorithm controllers: ``step(params, state, obs, key) -> (state, command)``.

Public API: ``ALGORITHMS`` (built-in name -> id), ``ALGORITHM_NAMES``, ``BUILTIN`` (the
``Registry`` of the built-ins), ``Registry``, ``AlgorithmSpec``, ``algorithm_id``,
``ControlParams``, ``ControlState``, ``init_state``, ``Obs``, ``make_obs``, ``step``, and the
mode/event codes in ``bugjax._src.control.state``. Each algorithm is one module of
``bugjax._src.control.algorithms``; user algorithms load through ``bugjax._src.control.user``. This
package never imports a physics backend.
"""

from bugjax._src.control.machine import step
from bugjax._src.control.obs import Obs, make_obs
from bugjax._src.control.params import ControlParams, default_params
from bugjax._src.control.registry import (
    ALGORITHM_NAMES,
    ALGORITHMS,
    BUILTIN,
    Registry,
    algorithm_id,
    init_state,
)
from bugjax._src.control.spec import AlgorithmSpec
from bugjax._src.control.state import ControlState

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
