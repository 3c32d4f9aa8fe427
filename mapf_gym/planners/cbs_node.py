"""CBS constraint-tree nodes and the plain split (used by :mod:`~mapf_gym.planners.cbs_core`).

A :class:`Node` holds one path and one constraint tuple per robot (local indices), its cost,
its conflicts sorted by :func:`conflict_order`, and what the search caches on it (MDDs,
conflict types, heuristic edge weights). :func:`split` gives the plain two branches of a
conflict; :func:`obeys` tells whether a path already obeys new constraints (then a branch
need not replan it).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mapf_gym.planners.cbs_reasoning import EDGE, FINISH_BY, VERTEX, VERTEX_FROM, Constraint
from mapf_gym.planners.conflicts import Conflict
from mapf_gym.planners.constraints import GridPath
from mapf_gym.planners.mdd import MDD


@dataclass(eq=False)
class Node:
    """A CBS constraint-tree node (robots are local indices)."""

    paths: list[GridPath]
    cons: list[tuple[Constraint, ...]]
    g: int
    f: int
    conflicts: list[Conflict]
    depth: int = 0
    h: int = 0
    h_done: bool = False
    mdds: dict[int, MDD | None] = field(default_factory=dict)
    types: dict[Conflict, int] = field(default_factory=dict)
    edges: dict[tuple[int, int], int] = field(default_factory=dict)  # heuristic edge weights
    changed: tuple[int, ...] = ()  # robots replanned from the parent


def conflict_order(c: Conflict) -> tuple:
    """Sort key of a node's conflicts: earliest first, then robots, kind and place."""
    return (c.time, c.a, c.b, c.kind, c.cell, c.cell2, c.t_a)


def split(conflict: Conflict, k: int) -> list[tuple[int, Constraint]]:
    """The two ``(robot, constraint)`` branches that resolve ``conflict``.

    Vertex and target conflicts forbid the cell to each robot over ``[t, t + k]`` with ``t``
    the earlier of the two times (both times lie in it, so each branch removes the conflict
    and every solution obeys one of them); edge conflicts forbid each robot its move.
    """
    c = conflict
    if c.kind == "edge":
        return [(c.a, (EDGE, c.cell, c.cell2, c.t_a)), (c.b, (EDGE, c.cell2, c.cell, c.t_b))]
    t0 = min(c.t_a, c.t_b)
    return [(c.a, (VERTEX, c.cell, t0, t0 + k)), (c.b, (VERTEX, c.cell, t0, t0 + k))]


def obeys(path: GridPath, cons: tuple[Constraint, ...]) -> bool:
    """Whether ``path`` surely obeys ``cons`` (checked for length and "from then on" kinds only).

    Any other kind counts as broken: the caller then replans, which is always correct.
    """
    for kind, a, b, _ in cons:
        if kind == FINISH_BY:
            if path.arrival > a:
                return False
        elif kind == VERTEX_FROM:
            cells = path.cells
            if int(cells[-1]) == a or bool(np.any(cells[b:] == a)):
                return False
        else:
            return False
    return True
