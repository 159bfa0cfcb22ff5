"""What a sweep program's compile is made of: trace, lower, XLA compile (cold and from the cache).

    python experiments/lab/compile_profile.py fig11_odometry --batch 6000 --json out.json
    python experiments/lab/compile_profile.py quick --batch 240 --variants all one-alg no-nlos unroll10

Each variant is the sweep's MJX program (``mjx_program.MjxBackend``) with one thing changed:
``all`` as the sweep builds it; ``one-alg`` dispatching to the first algorithm only; ``all-algs``
to every registered algorithm (the registry's 13); ``nlos`` / ``no-nlos`` counting NLOS walls or
not; ``unrollN`` N physics substeps fused per loop iteration. Cold compiles use an empty
persistent cache; ``warm`` compiles the same lowering again from that cache in this process.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time

import jax
import numpy as np

from bugjax._src import compile_cache
from bugjax._src.control import BUILTIN
from bugjax._src.sweep import mjx_program, shard, sizing, toml_config
from bugjax._src.sweep import plan as P


def profile(config, batch: int, variant: str) -> dict:
    algorithms = None
    nlos = None
    unroll = 1
    if variant == "one-alg":
        algorithms = config.algorithms[:1]
    elif variant == "all-algs":
        algorithms = list(BUILTIN.names)
    elif variant in ("nlos", "no-nlos"):
        nlos = variant == "nlos"
    elif variant.startswith("unroll"):
        unroll = int(variant[len("unroll"):])
    devices = shard.local_devices(None)
    t0 = time.perf_counter()
    arenas = mjx_program.prepare(config, unroll=unroll)
    t_arenas = time.perf_counter() - t0
    layout = config.resolved(batch)
    plan = P.flatten(layout)
    traced = P.trajectory_rows(layout, plan)
    record = mjx_program.records_per_chunk(layout, traced)
    backend = mjx_program.MjxBackend(layout, devices, record=record, size=batch, arenas=arenas,
                                     check_memory=False, algorithms=algorithms, nlos=nlos)
    args = backend.inputs(plan.take(np.arange(min(batch, len(plan)))))
    t0 = time.perf_counter()
    traced_fn = backend.jitted.trace(*args)
    t_trace = time.perf_counter() - t0
    t0 = time.perf_counter()
    lowered = traced_fn.lower()
    t_lower = time.perf_counter() - t0
    hlo_bytes = len(lowered.as_text())
    with tempfile.TemporaryDirectory() as tmp, compile_cache.using(tmp):
        t0 = time.perf_counter()
        compiled = lowered.compile()
        t_cold = time.perf_counter() - t0
        jax.clear_caches()
        t0 = time.perf_counter()
        backend.jitted.trace(*args).lower().compile()
        t_warm = time.perf_counter() - t0
        t0 = time.perf_counter()
        leaves, in_tree = jax.tree.flatten(args)
        flat = jax.jit(lambda *xs: jax.tree.leaves(backend.jitted(*jax.tree.unflatten(in_tree, xs))))
        blob = jax.export.export(flat)(*leaves).serialize()
        t_export = time.perf_counter() - t0
        jax.clear_caches()
        t0 = time.perf_counter()
        exported = jax.export.deserialize(blob)
        jax.jit(exported.call).trace(*leaves).lower().compile()
        t_exported = time.perf_counter() - t0
        jax.clear_caches()
        t0 = time.perf_counter()
        exported = jax.export.deserialize(blob)
        jax.jit(exported.call).trace(*leaves).lower().compile()
        t_exported2 = time.perf_counter() - t0
    return dict(variant=variant, batch=batch, record=record, arenas_s=round(t_arenas, 2), trace_s=round(t_trace, 2),
                lower_s=round(t_lower, 2), compile_cold_s=round(t_cold, 2), compile_warm_s=round(t_warm, 2), export_s=round(t_export, 2),
                exported_cold_s=round(t_exported, 2), exported_warm_s=round(t_exported2, 2), export_bytes=len(blob),
                hlo_chars=hlo_bytes, program_bytes=sizing.program_bytes(compiled), device=shard.device_line(devices))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config")
    ap.add_argument("--batch", type=int, default=1000)
    ap.add_argument("--variants", nargs="+", default=["all"])
    ap.add_argument("--json")
    a = ap.parse_args()
    config = toml_config.load(a.config)
    rows = []
    for v in a.variants:
        row = profile(config, a.batch, v)
        rows.append(row)
        print(json.dumps(row), flush=True)
    if a.json:
        with open(a.json, "w") as f:
            json.dump({"config": a.config, "jax": jax.__version__, "rows": rows}, f, indent=1)


if __name__ == "__main__":
    main()
