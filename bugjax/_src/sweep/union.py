"""Several sweeps as one compiled MJX program over the union of their episodes (``bugjax reproduce``).

Sweeps whose programs differ only in their arenas share one (:func:`groups`: the same robot,
algorithm registry, time limit and ticks, backend mjx, and arena models of the same static sizes:
wall and pillar slots, walls stepped, turned boxes). Its arenas are the union of theirs, each
``(ArenaRef, spec)`` once, and every episode's arena index is mapped to its row there; all else an
episode varies in (algorithm id, noise, seed, ``[control]``) is already a per-episode argument. The
program dispatches to every algorithm any of the sweeps runs.

The episodes of each sweep's chunks not yet on disk are laid end to end, sweep after sweep, and
run in batches of ``batch`` (``"auto"``: the most the device holds, ``bugjax._src.sweep.sizing``).
Each sweep keeps its own folder: its chunk is written the way ``bugjax sweep`` writes it (rows,
file, manifest, hashes; ``chunk_columns``) once its last episode is back. An episode
depends on its recorded seeds only, never on the batch it ran in, so each table is the one the
sweep alone writes. A sweep's chunk files record the union's run id, compile time, their share of
the run time and ``union`` (the sweeps, the batch). The program records the ticks of the sweeps'
``[trajectories]`` episodes in the batch that runs them (K positions, K the most any batch holds,
:func:`records_per_batch`); those whose chunks are already on disk run after the union's own
episodes, in its last batches, for their records alone. Each sweep's trajectory table is written
once all of its episodes ran.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
import uuid
from pathlib import Path

import jax
import numpy as np
from tqdm import tqdm

from bugjax._src import __version__
from bugjax._src.sweep import arenas as arena_io
from bugjax._src.sweep import mjx_program, shard, sizing, storage
from bugjax._src.sweep import plan as P
from bugjax._src.sweep.backend import joined, trajectory_table
from bugjax._src.sweep.config import SweepConfig
from bugjax._src.sweep.manifest import manifest
from bugjax._src.sweep.result import Clock, SweepRun, chunk_columns, write_trajectories

FIELDS = ("backend", "robot", "robot model", "user algorithms", "time limit", "ticks", "arena model sizes")


def _key(config: SweepConfig, programs: mjx_program.Programs) -> tuple:
    """:data:`FIELDS`' values of ``config``, the arena model sizes from its prepared arenas."""
    c = config.canonical()
    head = (config.backend, c["robot"], c["robot_model_sha256"], json.dumps(c.get("user_algorithms")),
            json.dumps(c["time_limit"]), config.ticks)
    return head + ((model_sizes(programs.arenas(config)),) if config.backend == "mjx" else (None,))


def model_sizes(arenas) -> tuple:
    """The static sizes of a prepared arena batch (``rollout.mjx.Arenas``): the model's static
    fields, the slot shapes of one arena, and whether arenas have their own tick limits."""
    m = arenas.model
    static = tuple((f.name, getattr(m, f.name)) for f in dataclasses.fields(m) if f.metadata.get("static"))
    slots = tuple(np.shape(getattr(m, f))[1:] for f in ("wall_pos", "pillar_pos"))
    return static + (slots, arenas.limit is not None)


def groups(configs: list[SweepConfig], programs: mjx_program.Programs | None = None) -> tuple[list[list[int]], list[str]]:
    """Indices of ``configs`` that can share a program, in first-seen order, and one line for each
    config that runs alone although others were given, saying why. ``programs`` keeps the
    arenas prepared here for the runs."""
    if len(configs) == 1:
        return [[0]], []
    programs = mjx_program.Programs() if programs is None else programs
    keys = [_key(c, programs) for c in configs]
    found: dict = {}
    for i, k in enumerate(keys):
        found.setdefault(k if k[0] == "mjx" else ("alone", i), []).append(i)
    notes = []
    for members in found.values():
        if len(members) > 1:
            continue
        i = members[0]
        if configs[i].backend != "mjx":
            notes.append(f"{configs[i].name}: runs on its own (backend {configs[i].backend}: MuJoCo C workers run "
                         "each sweep apart)")
            continue
        other = next(j for j in range(len(configs)) if j != i)
        field = next(f for f, a, b in zip(FIELDS, keys[i], keys[other]) if a != b)
        notes.append(f"{configs[i].name}: runs on its own (its program differs from {configs[other].name}'s in its "
                     f"{field})")
    return list(found.values()), notes


@dataclasses.dataclass
class Member:
    """One sweep of a union: its folder's state, its episodes left and its partly done chunks."""

    config: SweepConfig
    out: Path
    head: dict
    status: str
    rows: np.ndarray  # (A,) the union arena row of each of the config's arenas
    plan: P.Plan = None
    pending: np.ndarray = None  # episodes of the chunks not on disk, in order
    ranges: list = None
    result: SweepRun = None
    traj_rows: np.ndarray = None
    traj_pending: bool = False
    completes: bool = True  # every chunk is on disk once the pending ones ran (not cut by max_chunks)
    tables: list = dataclasses.field(default_factory=list)  # trajectory tables of the episodes recorded
    buffers: dict = dataclasses.field(default_factory=dict)  # chunk -> [episodes back, wall_s, columns]


@dataclasses.dataclass
class UnionRun:
    """What :func:`run` did: each sweep's ``SweepRun`` and the union's totals (seconds);
    ``episodes``: the rows it ran (trajectory episodes run again for their records among them);
    ``phases`` as ``SweepRun``'s, for the union as a whole."""

    runs: list
    episodes: int = 0
    batch: int = 0
    batches: int = 0
    compile_s: float = 0.0
    wall_s: float = 0.0
    device: str = ""
    sizing: object = None
    phases: dict = dataclasses.field(default_factory=dict)


def _layout(m: Member, max_chunks: int | None = None) -> None:
    """The member's chunks, what of them is done, and its pending episodes (chunk size known):
    those of the first ``max_chunks`` chunks not on disk (all when None)."""
    c, code = m.config, m.head["code_version"]
    m.ranges = P.chunk_ranges(c.n_episodes, c.chunk_size)
    resume = m.status == "resume"
    done = [i for i, r in enumerate(m.ranges) if resume and storage.chunk_done(m.out, i, c.hash, len(r), code)]
    left = [r for i, r in enumerate(m.ranges) if i not in set(done)]
    todo = left[:max_chunks]
    m.completes = len(todo) == len(left)
    m.pending = np.concatenate([np.arange(r.start, r.stop) for r in todo]) if todo else np.zeros(0, np.int64)
    m.result = SweepRun(m.out, c.n_episodes, [], done, chunk_size=c.chunk_size)


def _traced(m: Member) -> None:
    """The member's trajectory episodes and whether its table is still to write (any chunk size)."""
    m.traj_rows = P.trajectory_rows(m.config, m.plan)
    m.traj_pending = len(m.traj_rows) > 0 and not (
        m.status == "resume" and storage.trajectories_done(m.out, m.config.trajectory_hash))


def records_per_batch(traced: np.ndarray, batch: int) -> int:
    """K of the union's program: the most rows flagged in ``traced`` that any batch of ``batch`` holds."""
    return int(np.add.reduceat(traced.astype(np.int64), np.arange(0, len(traced), batch)).max()) if len(traced) else 0


def _args(members: list[Member], who: np.ndarray, episodes: np.ndarray, size: int):
    """The program's host arguments for union rows (member ``who``, episode), padded to ``size``."""

    parts = []
    for k in dict.fromkeys(who.tolist()):
        m = members[k]
        parts.append(mjx_program.program_args(m.config, m.plan.take(episodes[who == k]), m.rows))
    joined = jax.tree.map(lambda *x: np.concatenate(x), *parts)
    return jax.tree.map(lambda x: shard.pad(x, size), joined)


def _rows(members: list[Member]):
    """``(who, episodes, kept, traced)`` of the rows the program runs: every pending episode
    (kept), then the pending trajectory episodes whose chunks are on disk (run for their records
    alone); ``traced``: the rows whose ticks are recorded."""
    again = [np.setdiff1d(m.traj_rows, m.pending) if m.traj_pending and m.completes else m.pending[:0]
             for m in members]
    who = np.concatenate([np.full(len(m.pending), k) for k, m in enumerate(members)]
                         + [np.full(len(r), k) for k, r in enumerate(again)]).astype(np.int64)
    episodes = np.concatenate([m.pending for m in members] + again).astype(np.int64)
    kept = np.arange(len(episodes)) < sum(len(m.pending) for m in members)
    traced = np.zeros(len(episodes), bool)
    for k, m in enumerate(members):
        if m.traj_pending:  # recorded where they run; kept only when the member completes
            traced |= (who == k) & np.isin(episodes, m.traj_rows)
    return who, episodes, kept, traced


def _records(members: list[Member], traced: np.ndarray, batch: int) -> int:
    """K of the program: the most recorded rows a batch holds, here or in the members' fresh layout
    (every episode in order), so a resumed or interrupted run takes the fresh run's program."""
    fresh = np.concatenate([np.isin(np.arange(m.config.n_episodes), m.traj_rows) if m.traj_pending
                            else np.zeros(m.config.n_episodes, bool) for m in members])
    return max(records_per_batch(traced, batch), records_per_batch(fresh, batch))


def default_batch(configs: list[SweepConfig], devices=None):
    """The batch when none is given: ``"auto"`` on an accelerator; on a CPU the sweeps' largest
    chunk size (throughput stops growing with the batch long before memory runs out)."""
    sizes = [c.chunk_size for c in configs if not c.auto_chunk]
    return max(sizes) if sizes and shard.local_devices(devices)[0].platform == "cpu" else "auto"


def run(configs: list[SweepConfig], outs: list, devices: int | None = None, force: bool = False,
        progress: bool = True, batch=None, programs: mjx_program.Programs | None = None,
        max_chunks: int | None = None, option: str = "--batch", on_launch=None) -> UnionRun:
    """Run (or resume) ``configs`` (one group of :func:`groups`) into ``outs`` as one program; see
    the module docstring. ``batch``: episodes per compiled batch, ``"auto"`` or None
    (:func:`default_batch`); ``max_chunks``: each sweep stops after that many new chunks;
    ``option``: what a batch too big for the device is called in the error (the user's knob);
    ``on_launch``: called once, with no arguments, as the first launch starts (the device runs it,
    the host waits), for work to overlap it."""

    programs = mjx_program.Programs() if programs is None else programs
    total = UnionRun([])
    clock = Clock(total.phases)
    pairs = list(dict.fromkeys((r, c.spec) for c in configs for r in c.arenas))
    where = {p: i for i, p in enumerate(pairs)}
    members = []
    for c, out in zip(configs, outs):  # every folder checked before anything runs or is written
        head = manifest(c)
        status = storage.check(Path(out), head, force=force)
        if c.auto_chunk and status == "resume":
            c = c.resolved(storage.read_manifest(Path(out))["chunk_size"])
            head = manifest(c)
        members.append(Member(c, Path(out), head, status, np.array([where[(r, c.spec)] for r in c.arenas]),
                              P.flatten(c)))
    batch = default_batch([m.config for m in members], devices) if batch is None else batch  # resumed: their chunks
    clock.lap("setup")
    for c in configs:
        arena_io.arenas(c, progress=progress)
    clock.lap("arenas")
    for m in members:
        _traced(m)
        if m.config.auto_chunk:  # a fresh sweep runs every episode, whatever its chunk size
            m.pending = np.arange(m.config.n_episodes)
        else:
            _layout(m, max_chunks)
    who, episodes, kept, traced = _rows(members)
    devs = shard.local_devices(devices)
    base = members[0].config
    algorithms = _algorithms(members)
    nlos = any(m.config.nlos for m in members)
    total.device = shard.describe(devs)
    spent = {"program": 0.0, "compile": 0.0}  # of the probes: told apart from the sizing itself
    if len(episodes) and batch == "auto":
        def measure(b: int) -> int:
            t0 = time.perf_counter()
            backend = programs.get(base, devs, _records(members, traced, b), size=b, arenas=pairs, check_memory=False,
                                   algorithms=algorithms, nlos=nlos)
            spent["program"] += time.perf_counter() - t0
            before = backend.compile_s
            n = min(b, len(episodes))
            compiled = backend.compile(backend.place(backend.indexed(_args(members, who[:n], episodes[:n], b))))
            spent["compile"] += backend.compile_s - before
            return sizing.program_bytes(compiled)

        total.sizing = sizing.choose(measure, len(episodes), devs, most=sizing.LAUNCH_MOST)
        total.batch = total.sizing.chunk_size
        alone = len(configs) == 1
        what = "chunk size" if alone and members[0].config.auto_chunk else "batch"
        print(total.sizing.line(configs[0].name if alone else "union of " + ", ".join(c.name for c in configs), what),
              file=sys.stderr)
        clock.lap("sizing")
        for name, seconds in spent.items():  # the probe that runs is the program and its compile
            total.phases["sizing"] -= seconds
            total.phases[name] = total.phases.get(name, 0.0) + seconds
    elif len(episodes):  # the program of the whole sweeps, whatever is left of them: resumes compile nothing new
        total.batch = shard.padded(min(int(batch), sum(m.config.n_episodes for m in members)), len(devs))
    for m in members:
        if m.config.auto_chunk:
            m.config = m.config.resolved(min(max(total.batch, 1), m.config.n_episodes))
            record = {"union": [c.name for c in configs], "batch": total.batch}
            m.head = {**manifest(m.config), "chunk_sizing": {
                **(total.sizing.record() if total.sizing else {}), **record}}
            _layout(m, max_chunks)
        m.result.device = total.device
        m.result.sizing = total.sizing
    if max_chunks is not None and any(c.auto_chunk for c in configs):
        who, episodes, kept, traced = _rows(members)  # the chunks just laid out: the first max_chunks
    total.episodes = len(episodes)
    if not len(episodes):
        total.runs = [m.result for m in members]
        return total
    # compiled (and checked against the device) before any folder is written
    backend = programs.get(base, devs, _records(members, traced, total.batch), size=total.batch, arenas=pairs,
                           check_memory=batch != "auto", algorithms=algorithms, nlos=nlos)
    clock.lap("program")
    start = backend.compile_s - spent["compile"]
    first = _args(members, who[:total.batch], episodes[:total.batch], total.batch)
    sizing.check(backend.compile(backend.place(backend.indexed(first))), backend.size, devs, option)
    backend.checked = True
    clock.lap("compile")
    for m in members:
        if m.status != "resume":
            storage.create(m.out, m.head, replace=m.status == "replace")
    run_id = uuid.uuid4().hex[:8]
    writing = 0.0  # seconds of chunk writes, apart from the chunks' run
    names = "+".join(c.name for c in configs)
    bar = tqdm(total=len(episodes), unit="ep", desc=names, disable=not progress, dynamic_ncols=True)
    try:
        for lo in range(0, len(episodes), total.batch):
            part = slice(lo, lo + total.batch)
            w, e, keep, rec = who[part], episodes[part], kept[part], np.flatnonzero(traced[part])
            args = _args(members, w, e, total.batch)
            before = backend.compile_s
            if on_launch is not None and lo == 0:  # nothing left to import here: the launch only waits
                on_launch()
            t0 = time.perf_counter()
            final, records = backend.execute(backend.indexed(args, rec), len(e), len(rec))
            wall = time.perf_counter() - t0 - (backend.compile_s - before)
            columns = backend.columns(final, args[0][:len(e)])
            total.batches += 1
            total.wall_s += wall
            compile_s = backend.compile_s - start
            info = {"run_id": run_id, "device": total.device, "compile_s": f"{compile_s:.3f}",
                    "batch": str(total.batch),
                    **({"union": json.dumps({"sweeps": [c.name for c in configs], "batch": total.batch})}
                       if len(configs) > 1 else {})}
            t0 = time.perf_counter()
            for k in dict.fromkeys(w[keep].tolist()):
                mine = keep & (w == k)
                _collect(members[k], e[mine], {n: v[mine] for n, v in columns.items()}, wall * np.mean(mine), info)
            writing += time.perf_counter() - t0
            for k in dict.fromkeys(w[rec].tolist()):
                mine = w[rec] == k
                members[k].tables.append(trajectory_table(
                    members[k].config, e[rec][mine], _take(records, mine)))
            bar.update(len(e))
        clock.lap("chunks")
        total.phases["chunks"] -= writing
        total.phases["write"] = writing
        total.compile_s = backend.compile_s - start
        for m in members:
            if m.traj_pending and m.completes:  # every episode of the member is on disk now
                write_trajectories(m.out, m.config, m.head["code_version"], joined(m.tables))
        if any(m.traj_pending and m.completes for m in members):
            clock.lap("trajectories")
    finally:
        bar.close()
    for m in members:
        m.result.compile_s = total.compile_s
    total.runs = [m.result for m in members]
    return total


def _take(records, mask: np.ndarray):
    """The records (host numpy leaves, leading axis the recorded episodes) where ``mask`` is set."""

    return jax.tree.map(lambda x: x[mask], records)


def _algorithms(members: list[Member]) -> tuple[str, ...]:
    """Every algorithm any member runs: the union program dispatches to all of them."""
    return tuple(dict.fromkeys(a for m in members for a in m.config.algorithms))


def _collect(m: Member, episodes: np.ndarray, columns: dict, wall: float, info: dict) -> None:
    """File ``episodes``' metric columns into their chunks; write each chunk that is complete."""
    c = m.config
    for i in np.unique(episodes // c.chunk_size):
        r = m.ranges[i]
        mine = (episodes >= r.start) & (episodes < r.stop)
        back = m.buffers.setdefault(int(i), [0, 0.0, {n: np.empty(len(r), v.dtype) for n, v in columns.items()}])
        for n, v in columns.items():
            back[2][n][episodes[mine] - r.start] = v[mine]
        back[0] += int(mine.sum())
        back[1] += wall * mine.sum() / len(episodes)
        if back[0] == len(r):
            rows = np.arange(r.start, r.stop)
            storage.write_chunk(m.out, int(i), chunk_columns(c, m.head, m.plan, int(i), rows, back[2]), {
                "config_hash": c.hash, "code_version": m.head["code_version"], "wall_s": f"{back[1]:.3f}",
                "package_version": __version__, **info})
            del m.buffers[int(i)]
            m.result.ran_chunks.append(int(i))
            m.result.ran_episodes += len(r)
            m.result.wall_s += back[1]
