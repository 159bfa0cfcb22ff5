"""``bugjax bench targets``: each shipped command end to end, cold and warm, beside its targets.

Every run is a fresh ``python -m bugjax`` process timed from its start (the user's wall time):
*cold* with an empty compilation cache, *warm* with the cache the cold run filled and a new output
folder. The phases come from the lines the commands print (``engine.PHASES``: arenas, program,
sizing, compile, chunks, write, trajectories, summed over the sweeps and unions of the process and
``reproduce``'s line of what it does before them; the report's time from ``reproduce``), the
import from a process that imports the command's module and exits. The table's *chunks* holds the
trajectories too; its *other*, the engine's setup and what is left of the wall time: the process's
start and exit, the device's start, the configs' loading. The GPU targets are those of the engine-speed work; on a CPU they are
printed for reference only.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from bugjax._src.errors import BugjaxError, lookup


@dataclass(frozen=True)
class Command:
    argv: tuple[str, ...]  # after ``bugjax``; ``{out}`` is the run's output folder
    module: str  # what the command imports (its import time)
    cold_s: float | None  # the targets, process wall time on one GPU
    warm_s: float | None


COMMANDS = {
    "fig11": Command(("sweep", "fig11_odometry", "--out", "{out}", "--quiet"), "bugjax._src.cli.sweep", 30.0, 20.0),
    "reproduce": Command(("reproduce", "--out", "{out}", "--quiet"), "bugjax._src.cli.reproduce", 40.0, 25.0),
    "demo": Command(("demo", "--out", "{out}"), "bugjax._src.cli.demo", None, None),
    "scale": Command(("sweep", "scale", "--out", "{out}", "--quiet"), "bugjax._src.cli.sweep", 480.0, None),
}
PHASE_LINE = re.compile(r"^(?P<name>.+?): (?P<total>[\d.]+) s (in the engine|before the sweeps): (?P<phases>.*)$")
REPORT_LINE = re.compile(r"^wrote .*report\.md in (?P<s>[\d.]+) s$")


def phases(stderr: str) -> dict[str, float]:
    """The phase seconds the command printed, summed over its sweeps and unions, and its report."""
    out: dict[str, float] = {}
    for line in stderr.splitlines():
        line = line.strip()
        m = PHASE_LINE.match(line)
        if m:
            for part in m["phases"].split(", "):
                name, _, value = part.rpartition(" ")[0].rpartition(" ")
                out[name] = out.get(name, 0.0) + float(value)
        m = REPORT_LINE.match(line)
        if m:
            out["report"] = out.get("report", 0.0) + float(m["s"])
    return out


def _process(argv: list[str], env: dict, cwd: Path, timeout: float) -> tuple[float, str]:
    t0 = time.perf_counter()
    done = subprocess.run(argv, env=env, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise BugjaxError(f"{' '.join(argv[2:])} failed (exit {done.returncode}): {last}")
    return wall, done.stderr


def measure(name: str, work: Path, runs=("cold", "warm"), timeout: float = 3600.0) -> dict:
    """Wall time and phases of command ``name`` (:data:`COMMANDS`), cold then warm, in ``work``."""
    command = lookup(COMMANDS, name, "command")
    env = {**os.environ, "BUGJAX_CACHE_DIR": str(work / f"cache-{name}")}
    env.pop("JAX_COMPILATION_CACHE_DIR", None)
    python = [sys.executable, "-P"]  # -P: the running bugjax, never a checkout on the path
    t_import, _ = _process([*python, "-c", f"import {command.module}"], env, work, timeout)
    row = {"command": name, "argv": " ".join(command.argv), "import_s": round(t_import, 2),
           "target_cold_s": command.cold_s, "target_warm_s": command.warm_s}
    for run in runs:
        out = work / f"{name}-{run}"
        argv = [*python, "-m", "bugjax", *(a.format(out=out) for a in command.argv)]
        wall, stderr = _process(argv, env, work, timeout)
        parts = phases(stderr)
        row[run] = {"wall_s": round(wall, 2), "phases": {k: round(v, 2) for k, v in parts.items()},
                    "outside_s": round(wall - t_import - sum(parts.values()), 2)}
    return row


def run(names: list[str], work: Path | None = None, show=print) -> list[dict]:
    """:func:`measure` each command (in ``work``, default a temporary folder), a table row each."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="bugjax-targets-") as tmp:
        folder = Path(work) if work is not None else Path(tmp)
        folder.mkdir(parents=True, exist_ok=True)
        show(f"{'command':<10} {'run':<5} {'wall s':>7} {'target':>7} {'import':>6} {'arenas':>6} {'program':>7} "
             f"{'sizing':>6} {'compile':>7} {'chunks':>6} {'write':>5} {'report':>6} {'other':>6}")
        for name in names:
            row = measure(name, folder)
            rows.append(row)
            for run_ in ("cold", "warm"):
                r = row[run_]
                p = r["phases"]
                target = row[f"target_{run_}_s"]
                chunks = p.get("chunks", 0.0) + p.get("trajectories", 0.0)
                other = r["outside_s"] + p.get("setup", 0.0)
                show(f"{name:<10} {run_:<5} {r['wall_s']:>7.1f} {'-' if target is None else f'{target:.0f}':>7} "
                     f"{row['import_s']:>6.1f} {p.get('arenas', 0.0):>6.1f} {p.get('program', 0.0):>7.1f} "
                     f"{p.get('sizing', 0.0):>6.1f} {p.get('compile', 0.0):>7.1f} {chunks:>6.1f} "
                     f"{p.get('write', 0.0):>5.1f} {p.get('report', 0.0):>6.1f} {other:>6.1f}", flush=True)
    return rows
