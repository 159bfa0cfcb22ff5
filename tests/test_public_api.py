"""The public namespace: ``import bugjax`` loads none of the heavy stacks, and every name it lists
resolves to the object of its home module on first use."""

import subprocess
import sys

import bugjax
from bugjax._src import api, control
from bugjax._src.control import spec


def test_every_listed_name_resolves_to_its_module_object():
    assert sorted(bugjax.__all__) == sorted([*bugjax._PUBLIC, "__version__"])
    assert bugjax.run_episode is api.run_episode and bugjax.Noise is api.NoisePoint
    assert bugjax.ALGORITHMS == control.ALGORITHM_NAMES and bugjax.Param is spec.Param
    assert bugjax.env.__name__ == "bugjax.env"
    assert set(dir(bugjax)) >= set(bugjax.__all__)


def test_importing_bugjax_loads_neither_jax_nor_the_report_stack():
    code = ("import sys, bugjax; heavy = [m for m in ('jax', 'mujoco', 'statsmodels', 'matplotlib', 'pandas') "
            "if m in sys.modules]; print(heavy); bugjax.Param; print('jax' in sys.modules)")
    out = subprocess.run([sys.executable, "-P", "-c", code], capture_output=True, text=True, check=True,
                         timeout=300).stdout.split("\n")
    assert out[0] == "[]" and out[1] == "True"  # a name's first use imports its module, and only then
