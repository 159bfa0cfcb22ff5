"""Chunk size from device memory: the largest batch of the compiled MJX program that fits.

``chunk_size = "auto"`` (``--chunk-size auto``) sizes a sweep's batch when it starts, from what
XLA says the compiled program needs, :func:`program_bytes` (``Compiled.memory_analysis()``:
temporaries + arguments + outputs, less the outputs that alias arguments), against what one
device may hold, :func:`limit` (the allocator's ``bytes_limit`` on a GPU, the physical memory
on a CPU, or ``$BUGJAX_MEMORY_LIMIT`` bytes, to share a device or to test).

The first probe is the program at the candidate batch: every episode left, at most
``limits.MAX_BATCH``, a multiple of the devices. When it fits within ``SAFETY`` of the limit it
is the program that runs, so sizing costs no compile of its own. Otherwise a second probe, at
the batch the first one's bytes per episode allow (an upper bound, as they hold the fixed part
too), separates the fixed part from the per-episode part, and the largest batch that line allows
is compiled and checked (falling back to the second probe should memory grow faster than the
line). Each probe is the program as it runs, with the records of the ``[trajectories]`` episodes
its chunks would hold (``mjx_program.records_per_chunk``; K episodes x ticks x ``limits.RECORD_BYTES``,
a few tens of MB for the study's figures). Chunk size is left out of the config hash: the choice
changes the layout, never a result.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

from bugjax._src import limits
from bugjax._src.errors import BugjaxError
from bugjax._src.limits import format_bytes

# The most episodes one launch of a program runs: on an H100/H200 throughput stops growing at
# about 65,536 episodes (experiments/results/bench_h200), and a launch's chunks are written only
# when it ends, so a 600,000-episode sweep runs in launches of about 120,000, not one.
LAUNCH_MOST = 1 << 17
SAFETY = 0.75  # share of the device's limit a chunk's program may take (room for the next chunk's inputs)
ENV = "BUGJAX_MEMORY_LIMIT"  # bytes one device may use, instead of what the device reports


def program_bytes(compiled) -> int:
    """Device bytes a compiled program needs while it runs (per device when it is sharded)."""
    m = compiled.memory_analysis()
    return int(m.temp_size_in_bytes + m.argument_size_in_bytes + m.output_size_in_bytes - m.alias_size_in_bytes)


def limit(device) -> tuple[int, str]:
    """``(bytes, where from)``: what ``device`` may allocate (``$BUGJAX_MEMORY_LIMIT`` first)."""
    raw = os.environ.get(ENV, "").strip()
    if raw:
        if not raw.isdigit() or int(raw) < 1:
            raise BugjaxError(f"${ENV} must be a positive number of bytes, got {raw!r}; unset it to use the "
                              "device's own limit")
        return int(raw), f"${ENV}"
    memory = limits.machine_memory(device)
    if memory is None:
        raise BugjaxError(f"chunk_size auto: the {device.platform} device reports no memory limit; set ${ENV} "
                          "(bytes) or give an explicit --chunk-size")
    stats = device.memory_stats() if hasattr(device, "memory_stats") else None
    return memory, "bytes_limit" if stats and stats.get("bytes_limit") else "physical memory"


@dataclass(frozen=True)
class Sizing:
    """What :func:`choose` measured and picked. ``probes``: ``(batch, bytes)`` per compile;
    ``per_episode``/``fixed``: the line through two probes (one probe: its bytes per episode,
    an upper bound, and no fixed part)."""

    chunk_size: int
    limit: int
    source: str
    safety: float
    probes: tuple[tuple[int, int], ...]
    per_episode: float
    fixed: float | None

    def record(self) -> dict:
        """The manifest's ``chunk_sizing`` entry."""
        return {"chunk_size": self.chunk_size, "limit_bytes": self.limit, "limit_source": self.source,
                "safety": self.safety, "probes": [list(p) for p in self.probes],
                "bytes_per_episode": round(self.per_episode, 1),
                "fixed_bytes": None if self.fixed is None else round(self.fixed)}

    def line(self, name: str, what: str = "chunk size") -> str:
        """One stderr line saying the choice (of ``what``) and the measurement."""
        chosen = dict(self.probes)[self.chunk_size]
        fixed = "" if self.fixed is None else f" + {format_bytes(max(self.fixed, 0.0))} fixed"
        probes = ", ".join(f"{b}: {format_bytes(m)}" for b, m in self.probes)
        return (f"{name}: {what} auto -> {self.chunk_size} episodes, {format_bytes(chosen)} of "
                f"{self.safety:.0%} of {format_bytes(self.limit)} ({self.source}); "
                f"{format_bytes(self.per_episode)} per episode{fixed}; compiled at {probes}")


def _floor(x: float, step: int) -> int:
    return max(step, int(x) // step * step)


def choose(measure, episodes: int, devices: list, safety: float = SAFETY, most: int = limits.MAX_BATCH) -> Sizing:
    """The largest batch for ``episodes`` on ``devices`` whose program fits within ``safety`` of
    the first device's limit; ``measure(batch)`` compiles the program for ``batch`` episodes and
    returns :func:`program_bytes`. At most ``most`` episodes a batch, in batches of one size: the
    first probe is ``episodes`` split evenly into the fewest batches of at most ``most``."""
    total, source = limit(devices[0])
    budget = safety * total
    d = len(devices)
    most = min(most, limits.MAX_BATCH)
    even = -(-episodes // -(-episodes // most))  # the fewest batches of at most ``most``, equal
    top = min(-(-even // d) * d, most // d * d if most >= d else d)
    probes = [(top, measure(top))]
    done = lambda b, per, fixed: Sizing(b, total, source, safety, tuple(probes), per, fixed)  # noqa: E731
    if probes[0][1] <= budget:
        return done(top, probes[0][1] / top, None)
    guess = min(_floor(budget / probes[0][1] * top, d), max(d, top - d))
    probes.append((guess, measure(guess)))
    (b1, m1), (b2, m2) = probes
    per = (m1 - m2) / (b1 - b2) if b1 != b2 else m1 / b1
    fixed = m2 - per * b2
    best = _floor((budget - fixed) / per, d) if per > 0 else guess
    best = min(best, max(d, top - d))
    if best != guess:
        probes.append((best, measure(best)))
        if probes[-1][1] <= budget:
            return done(best, per, fixed)
    if m2 <= budget:
        return done(guess, per, fixed)
    smallest = min(probes)
    raise BugjaxError(f"chunk_size auto: even {smallest[0]} episodes need {format_bytes(smallest[1])} per device, "
                      f"more than {safety:.0%} of the {format_bytes(total)} of {devices[0].platform} memory "
                      f"({source}); free device memory or give a smaller explicit --chunk-size")


def check(compiled, batch: int, devices: list, option: str = "--chunk-size") -> None:
    """Refuse an explicit batch whose compiled program needs more than the device's limit."""
    need = program_bytes(compiled)
    total, source = limit(devices[0])
    if need > total:
        most = _floor(SAFETY * total / need * batch, len(devices))
        raise BugjaxError(f"{option} {batch}: the compiled program needs {format_bytes(need)} per device, more than "
                          f"the {format_bytes(total)} of {devices[0].platform} memory ({source}); use at most about "
                          f"{most} or {option} auto")
