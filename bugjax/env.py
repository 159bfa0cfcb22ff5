"""The functional navigation environment (gymnax/brax style), public API.

    from bugjax import env
    e = env.Environment.of([bugjax.generate_arena(seed=s) for s in range(8)], ticks=3000)
    params = e.default_params(bugjax.Noise(odometry_sigma=0.1).params())
    obs, state = e.reset(key, params)
    obs, state, reward, done, info = e.step(key, state, action, params)

Pure, jittable and vmappable; built from the sweep program's pieces (``bugjax._src.learn.env``
says how). ``observation`` and ``command`` are the learned policy's observation and its action
scaling (``bugjax._src.control.network``).
"""

from bugjax._src.control.network import N_OBS, OBS_SPEC, command, observation
from bugjax._src.learn.env import Environment, EnvParams, EnvState
from bugjax._src.learn.fitness import SUCCESS_BONUS, TIME_PENALTY

__all__ = [
           "N_OBS",
           "OBS_SPEC",
           "SUCCESS_BONUS",
           "TIME_PENALTY",
           "EnvParams",
           "EnvState",
           "Environment",
           "command",
           "observation",
]
