"""The corridor agents: two random walkers on the coarse grid that trace the arena's corridors.

Two agents start in the coarse cells (``spec.cell_size``) holding the start and the target, with
uniform random headings. Each tick each agent goes straight, turns left or turns right
(``p_straight``, ``p_left``, ``p_right``) and moves one cell, until more than
``corridor_fraction`` of the cells are corridor. ``spec.walk`` picks how the agents live:

- "cells", the study's: the agents are flags in the cells, each cell holding the heading of the
  agent that entered it last. Each tick the flagged cells are visited in row-major order; the
  agent there turns, leaves the cell (which becomes corridor) and flags the next cell with its
  heading. An agent that steps into the other's cell takes it over, so the two merge and one
  walks on. The fraction is checked after each tick; after ``max_agent_ticks`` ticks the walk
  is kept as it is.
- "agents": two independent agents mark the start cells and every cell they enter, the
  fraction is checked before every move, and a walk still short after ``max_agent_ticks``
  ticks is drawn again.

``spec.edge`` is what an agent does at the grid's edge: "wrap" (the study's) re-enters on the
opposite side; "turn" turns left or right (equal odds), or back in a corner.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

from envgen.spec import ArenaSpec

# Headings as (d_row, d_col) on the coarse grid (row = y); index + 1 is a left (CCW) turn.
HEADINGS = ((0, 1), (1, 0), (0, -1), (-1, 0))


def start_cells(spec: ArenaSpec) -> tuple[tuple[int, int], tuple[int, int]]:
    """(row, col) of the coarse cells holding the start and the target."""
    def cell(point):
        col = int(np.floor((point[0] + spec.size / 2) / spec.cell_size))
        row = int(np.floor((point[1] + spec.size / 2) / spec.cell_size))
        return min(row, spec.cells - 1), min(col, spec.cells - 1)
    return cell(spec.start), cell(spec.target)


def connected(corridors: np.ndarray, a, b) -> bool:
    """Whether coarse cells a and b lie in one 4-connected corridor component (no wrapping)."""
    labels, _ = ndimage.label(corridors)  # 4-connected by default
    return labels[a] != 0 and labels[a] == labels[b]


def walk_corridors(spec: ArenaSpec, rng: np.random.Generator) -> np.ndarray | None:
    """Coarse (cells, cells) bool corridor mask; None when an "agents" walk must be redrawn."""
    if spec.walk == "cells":
        return _walk_cells(spec, rng)
    return _walk_agents(spec, rng)


def _turn(spec: ArenaSpec, heading: int, rng: np.random.Generator) -> int:
    u = rng.random()
    return (heading + (0 if u < spec.p_straight else (1 if u < spec.p_straight + spec.p_left else -1))) % 4


def _step(spec: ArenaSpec, r: int, c: int, h: int, rng: np.random.Generator) -> tuple[int, int, int]:
    """(row, col, heading) after one move from (r, c) along heading h, under the edge rule."""
    n = spec.cells
    if spec.edge == "wrap":
        return (r + HEADINGS[h][0]) % n, (c + HEADINGS[h][1]) % n, h
    inside = lambda h: 0 <= r + HEADINGS[h][0] < n and 0 <= c + HEADINGS[h][1] < n  # noqa: E731
    if not inside(h):
        side = 1 if rng.random() < 0.5 else -1
        for option in ((h + side) % 4, (h - side) % 4, (h + 2) % 4):
            if inside(option):
                h = option
                break
    return r + HEADINGS[h][0], c + HEADINGS[h][1], h


def _walk_cells(spec: ArenaSpec, rng: np.random.Generator) -> np.ndarray:
    n = spec.cells
    corridors = np.zeros((n, n), dtype=bool)
    agent = np.zeros((n, n), dtype=bool)
    heading = np.zeros((n, n), dtype=int)
    for cell, h in zip(start_cells(spec), rng.integers(0, 4, size=2)):
        agent[cell], heading[cell] = True, int(h)
    goal = spec.corridor_fraction * n * n
    for _ in range(spec.max_agent_ticks):
        for r, c in zip(*(a.tolist() for a in np.nonzero(agent))):
            h = _turn(spec, int(heading[r, c]), rng)
            r2, c2, h = _step(spec, r, c, h, rng)
            agent[r, c], corridors[r, c] = False, True
            agent[r2, c2], heading[r2, c2] = True, h
        if corridors.sum() > goal:
            break
    return corridors


def _walk_agents(spec: ArenaSpec, rng: np.random.Generator) -> np.ndarray | None:
    n = spec.cells
    corridors = np.zeros((n, n), dtype=bool)
    agents = [list(cell) for cell in start_cells(spec)]
    headings = [int(h) for h in rng.integers(0, 4, size=2)]
    for r, c in agents:
        corridors[r, c] = True
    goal = spec.corridor_fraction * n * n
    for _ in range(spec.max_agent_ticks):
        for i, (r, c) in enumerate(agents):
            if corridors.sum() > goal:
                return corridors
            r, c, headings[i] = _step(spec, r, c, _turn(spec, headings[i], rng), rng)
            agents[i] = [r, c]
            corridors[r, c] = True
    return corridors if corridors.sum() > goal else None
