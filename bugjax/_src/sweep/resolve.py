"""``chunk_size = "auto"``: the largest batch whose compiled program fits the device.

Probes compile the sweep's program at candidate batch sizes (kept in the run's
``mjx_program.Programs``, so the chosen one is not compiled again) and ``sizing.choose`` picks
the batch from XLA's memory analysis of each.
"""

from __future__ import annotations

import sys

import numpy as np

from bugjax._src.errors import BugjaxError
from bugjax._src.sweep import mjx_program, shard, sizing
from bugjax._src.sweep import plan as P
from bugjax._src.sweep.config import DEFAULT_CHUNK


def resolve(config, devices: int | None = None, ray: str | None = None, programs=None):
    """``(config with chunk_size auto fixed, Sizing or None, seconds compiled)`` for ``devices``
    of this machine (their count, default all), the choice's line on stderr; the probes' programs
    are kept in ``programs`` (an ``mjx_program.Programs``). MuJoCo C takes ``DEFAULT_CHUNK``."""
    if ray is not None:
        raise BugjaxError("chunk_size auto sizes the program on this machine's devices, not a Ray cluster's; give "
                          "--ray sweeps an explicit --chunk-size")
    if config.backend == "mujoco":
        print(f"{config.name}: chunk size auto sizes MJX programs; the mujoco backend takes {DEFAULT_CHUNK}",
              file=sys.stderr)
        return config.resolved(DEFAULT_CHUNK), None, 0.0
    programs = mjx_program.Programs() if programs is None else programs
    devs = shard.local_devices(devices)
    plan = P.flatten(config)
    traced = P.trajectory_rows(config, plan)  # a fresh sweep: every trajectory is pending
    spent = []

    def measure(batch: int) -> int:
        layout = config.resolved(batch)
        backend = programs.get(layout, devs, mjx_program.records_per_chunk(layout, traced), size=batch, check_memory=False)
        before = backend.compile_s
        compiled = backend.compile(backend.inputs(plan.take(np.arange(min(batch, len(plan))))))
        spent.append(backend.compile_s - before)
        return sizing.program_bytes(compiled)

    chosen = sizing.choose(measure, config.n_episodes, devs)
    print(chosen.line(config.name), file=sys.stderr)
    return config.resolved(chosen.chunk_size), chosen, sum(spent)
