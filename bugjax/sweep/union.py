"""Several sweeps as one compiled MJX program over the union of their episodes (``bugjax reproduce``).

Sweeps whose programs differ only in their arenas share one (:func:`groups`: the same robot,
algorithm registry, time limit and ticks, backend mjx, and arena models of the same static sizes:
wall and pillar slots, walls stepped, turned boxes). Its arenas are the union of theirs, each
``(ArenaRef, spec)`` once, and every episode's arena index is mapped to its row there; all else an
episode varies in (algorithm id, noise, seed, ``[control]``) is already a per-episode argument. The
program dispatches to every algorithm any of the sweeps runs.

The episodes of each sweep's chunks not yet on disk are laid end to end, sweep after sweep, and
run in batches of ``batch`` (``"auto"``: the most the device holds, ``bugjax.sweep.sizing``).
Each sweep keeps its own folder: its chunk is written the way ``bugjax sweep`` writes it (rows,
file, manifest, hashes; ``engine.chunk_columns``) once its last episode is back. An episode
depends on its recorded seeds only, never on the batch it ran in, so each table is the one the
sweep alone writes. A sweep's chunk files record the union's run id, compile time, their share of
the run time and ``union`` (the sweeps, the batch); the sweeps' recorded trajectories run as one
more program over all of them, compiled in a thread behind the batches (``engine.compile_ahead``;
the union's ``compile_s`` counts it, overlapping ``wall_s``).
"""

from __future__ import annotations

import dataclasses
import json
import sys
import time
import uuid
from pathlib import Path

import numpy as np

from bugjax import __version__
from bugjax.sweep import engine, shard, sizing, storage
from bugjax.sweep import plan as P
from bugjax.sweep.config import SweepConfig

FIELDS = ("backend", "robot", "robot model", "user algorithms", "time limit", "ticks", "arena model sizes")


def _key(config: SweepConfig, programs: engine.Programs) -> tuple:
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


def groups(configs: list[SweepConfig], programs: engine.Programs | None = None) -> tuple[list[list[int]], list[str]]:
    """Indices of ``configs`` that can share a program, in first-seen order, and one line for each
    config that runs alone although others were given, saying why. ``programs`` keeps the
    arenas prepared here for the runs."""
    if len(configs) == 1:
        return [[0]], []
    programs = engine.Programs() if programs is None else programs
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
    result: engine.SweepRun = None
    traj_rows: np.ndarray = None
    traj_pending: bool = False
    buffers: dict = dataclasses.field(default_factory=dict)  # chunk -> [episodes back, wall_s, columns]


@dataclasses.dataclass
class UnionRun:
    """What :func:`run` did: each sweep's ``SweepRun`` and the union's totals (seconds);
    ``phases`` as ``engine.SweepRun``'s, for the union as a whole."""

    runs: list
    episodes: int = 0
    batch: int = 0
    batches: int = 0
    compile_s: float = 0.0
    wall_s: float = 0.0
    device: str = ""
    sizing: object = None
    phases: dict = dataclasses.field(default_factory=dict)


def _layout(m: Member) -> None:
    """The member's chunks, what of them is done, and its pending episodes (chunk size known)."""
    c, code = m.config, m.head["code_version"]
    m.ranges = P.chunk_ranges(c.n_episodes, c.chunk_size)
    resume = m.status == "resume"
    done = [i for i, r in enumerate(m.ranges) if resume and storage.chunk_done(m.out, i, c.hash, len(r), code)]
    todo = [r for i, r in enumerate(m.ranges) if i not in set(done)]
    m.pending = np.concatenate([np.arange(r.start, r.stop) for r in todo]) if todo else np.zeros(0, np.int64)
    m.plan = P.flatten(c)
    m.traj_rows = P.trajectory_rows(c, m.plan)
    m.traj_pending = len(m.traj_rows) > 0 and not (resume and storage.trajectories_done(m.out, c.trajectory_hash))
    m.result = engine.SweepRun(m.out, c.n_episodes, [], done, chunk_size=c.chunk_size)


def _args(members: list[Member], who: np.ndarray, episodes: np.ndarray, size: int):
    """The program's host arguments for union rows (member ``who``, episode), padded to ``size``."""
    import jax

    parts = []
    for k in dict.fromkeys(who.tolist()):
        m = members[k]
        parts.append(engine.program_args(m.config, m.plan.take(episodes[who == k]), m.rows))
    joined = jax.tree.map(lambda *x: np.concatenate(x), *parts)
    return jax.tree.map(lambda x: shard.pad(x, size), joined)


def run(configs: list[SweepConfig], outs: list, devices: int | None = None, force: bool = False,
        progress: bool = True, batch="auto", programs: engine.Programs | None = None) -> UnionRun:
    """Run (or resume) ``configs`` (one group of :func:`groups`) into ``outs`` as one program; see
    the module docstring. ``batch``: episodes per compiled batch, or ``"auto"``."""
    from tqdm import tqdm

    from bugjax.sweep import arenas as arena_io

    programs = engine.Programs() if programs is None else programs
    total = UnionRun([])
    clock = engine.Clock(total.phases)
    pairs = list(dict.fromkeys((r, c.spec) for c in configs for r in c.arenas))
    where = {p: i for i, p in enumerate(pairs)}
    members = []
    for c, out in zip(configs, outs):  # every folder checked before anything runs or is written
        head = engine.manifest(c)
        status = storage.check(Path(out), head, force=force)
        if c.auto_chunk and status == "resume":
            c = c.resolved(storage.read_manifest(Path(out))["chunk_size"])
            head = engine.manifest(c)
        members.append(Member(c, Path(out), head, status, np.array([where[(r, c.spec)] for r in c.arenas]),
                              P.flatten(c)))
    clock.lap("setup")
    for c in configs:
        arena_io.arenas(c, progress=progress)
    clock.lap("arenas")
    for m in members:
        if m.config.auto_chunk:  # a fresh sweep runs every episode, whatever its chunk size
            m.pending = np.arange(m.config.n_episodes)
        else:
            _layout(m)
    who = np.concatenate([np.full(len(m.pending), k) for k, m in enumerate(members)])
    episodes = np.concatenate([m.pending for m in members]).astype(np.int64)
    devs = shard.local_devices(devices)
    base = members[0].config
    algorithms = _algorithms(members)
    total.episodes, total.device = len(episodes), shard.describe(devs)
    sizing_s = 0.0
    if len(episodes) and batch == "auto":
        def measure(b: int) -> int:
            nonlocal sizing_s
            backend = programs.get(base, devs, size=b, arenas=pairs, check_memory=False, algorithms=algorithms)
            before = backend.compile_s
            n = min(b, len(episodes))
            compiled = backend.compile(shard.put(_args(members, who[:n], episodes[:n], b), backend.sharding))
            sizing_s += backend.compile_s - before
            return sizing.program_bytes(compiled)

        total.sizing = sizing.choose(measure, len(episodes), devs)
        total.batch = total.sizing.chunk_size
        print(total.sizing.line("union of " + ", ".join(c.name for c in configs)), file=sys.stderr)
        clock.lap("sizing")
    elif len(episodes):
        total.batch = shard.padded(min(int(batch), len(episodes)), len(devs))
    for m in members:
        if m.config.auto_chunk:
            m.config = m.config.resolved(min(max(total.batch, 1), m.config.n_episodes))
            record = {"union": [c.name for c in configs], "batch": total.batch}
            m.head = {**engine.manifest(m.config), "chunk_sizing": {
                **(total.sizing.record() if total.sizing else {}), **record}}
            _layout(m)
        m.result.device = total.device
        m.result.sizing = total.sizing
    if not len(episodes) and not any(m.traj_pending for m in members):
        total.runs = [m.result for m in members]
        return total
    backend = None
    if len(episodes):  # compiled (and checked against the device) before any folder is written
        backend = programs.get(base, devs, size=total.batch, arenas=pairs, check_memory=batch != "auto",
                               algorithms=algorithms)
        clock.lap("program")
        start = backend.compile_s - sizing_s
        first = _args(members, who[:total.batch], episodes[:total.batch], total.batch)
        sizing.check(backend.compile(shard.put(first, backend.sharding)), backend.size, devs, "--batch")
        backend.checked = True
        clock.lap("compile")
    traj = _Trajectories(members, programs, base, devs, pairs)
    if backend is not None:
        traj.compile_ahead()  # behind the batches; with none to run it compiles as it runs
    for m in members:
        if m.status != "resume":
            storage.create(m.out, m.head, replace=m.status == "replace")
    run_id = uuid.uuid4().hex[:8]
    names = "+".join(c.name for c in configs)
    bar = tqdm(total=len(episodes), unit="ep", desc=names, disable=not progress, dynamic_ncols=True)
    try:
        for lo in range(0, len(episodes), total.batch or 1):
            w, e = who[lo:lo + total.batch], episodes[lo:lo + total.batch]
            args = _args(members, w, e, total.batch)
            before = backend.compile_s
            t0 = time.perf_counter()
            final, _ = backend.execute(args, len(e))
            wall = time.perf_counter() - t0 - (backend.compile_s - before)
            columns = backend.columns(final, args[0][:len(e)])
            total.batches += 1
            total.wall_s += wall
            compile_s = backend.compile_s - start
            info = {"run_id": run_id, "device": total.device, "compile_s": f"{compile_s:.3f}",
                    "union": json.dumps({"sweeps": [c.name for c in configs], "batch": total.batch})}
            for k in dict.fromkeys(w.tolist()):
                _collect(members[k], e[w == k], {n: v[w == k] for n, v in columns.items()}, wall * np.mean(w == k),
                         info)
            bar.update(len(e))
        if backend is not None:
            clock.lap("chunks")
        total.compile_s = (backend.compile_s - start) if backend else 0.0
        total.compile_s += traj.run()
        if traj.backend is not None:
            clock.lap("trajectories")
    finally:
        bar.close()
    for m in members:
        m.result.compile_s = total.compile_s
    total.runs = [m.result for m in members]
    return total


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
            storage.write_chunk(m.out, int(i), engine.chunk_columns(c, m.head, m.plan, int(i), rows, back[2]), {
                "config_hash": c.hash, "code_version": m.head["code_version"], "wall_s": f"{back[1]:.3f}",
                "package_version": __version__, **info})
            del m.buffers[int(i)]
            m.result.ran_chunks.append(int(i))
            m.result.ran_episodes += len(r)
            m.result.wall_s += back[1]


class _Trajectories:
    """The recorded trajectories of every member that has them pending, as one program over all of
    them: each member's chunks are all on disk once the union's episodes ran (or already were)."""

    def __init__(self, members: list[Member], programs, base: SweepConfig, devs, pairs):
        self.members = members
        self.ready = [k for k, m in enumerate(members) if m.traj_pending]
        self.backend = self.ahead = None
        if self.ready:
            self.who = np.concatenate([np.full(len(members[k].traj_rows), k) for k in self.ready])
            self.episodes = np.concatenate([members[k].traj_rows for k in self.ready])
            self.backend = programs.get(base, devs, trajectories=True, size=len(self.episodes), arenas=pairs,
                                        algorithms=_algorithms(members))
            self.before = self.backend.compile_s

    def args(self):
        return _args(self.members, self.who, self.episodes, self.backend.size)

    def compile_ahead(self) -> None:
        """Start the program's compile in a thread, to run behind the union's batches."""
        if self.backend is not None:
            self.ahead = engine.compile_ahead(self.backend, self.args())

    def run(self) -> float:
        """Run the program and write each member's table; returns the seconds it compiled."""
        if self.backend is None:
            return 0.0
        import jax

        if self.ahead is not None:
            self.ahead.result()
        _, records = self.backend.execute(self.args(), len(self.episodes))
        for k in self.ready:
            m = self.members[k]
            mine = self.who == k
            table = engine._trajectory_table(m.config, self.episodes[mine], jax.tree.map(lambda x: x[mine], records))
            engine.write_trajectories(m.out, m.config, m.head["code_version"], table)
        return self.backend.compile_s - self.before
