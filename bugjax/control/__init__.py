"""Branch-free bug-algorithm controllers: ``step(params, state, obs, key) -> (state, command)``.

Public API: ``ALGORITHMS`` (name -> id), ``algorithm_id``, ``ControlParams``, ``ControlState``,
``init_state``, ``Obs``, ``make_obs``, ``step``, and the mode/event codes in
``bugjax.control.state``. This package never imports a physics backend.
"""

from bugjax.control.algorithms import ALGORITHM_NAMES, ALGORITHMS, algorithm_id, step
from bugjax.control.obs import Obs, make_obs
from bugjax.control.params import ControlParams, default_params
from bugjax.control.state import ControlState, init_state

__all__ = [
    "ALGORITHMS",
    "ALGORITHM_NAMES",
    "ControlParams",
    "ControlState",
    "Obs",
    "algorithm_id",
    "default_params",
    "init_state",
    "make_obs",
    "step",
]
