"""Priority-based search (PBS; Ma, Harabor, Stuckey, Li, Koenig, AAAI 2019).

PBS searches the space of partial priority orders depth-first. The root plans every robot on
its own (shortest paths). At a node, take the earliest conflict between robots ``a`` and
``b``; the two children add ``a`` before ``b`` or ``b`` before ``a`` to the node's priority
relation and replan the newly lower robot and, in topological order, every robot below it
whose path now conflicts with a higher-priority robot. Each replanned robot gets an optimal
path avoiding all its higher-priority robots (the shared low level, so k-robust and rotation
models come for free). A child whose replanning fails is pruned; children are explored
cheaper first. The first conflict-free node is the plan.

PBS is incomplete: an exhausted search tree gives status ``failed`` (no proof of
infeasibility); an unreachable goal gives ``infeasible``; the time limit gives ``timeout``.
The clock is checked at every node and inside each low-level search (deadline), so the time
limit is honoured closely. It runs on any :class:`~mapf_gym.planners.models.MAPFModel`.

PBS makes no random choice (the seed is only recorded): the same instance gives the same plan.
Measured on 2 shared cores (``benchmarks/planners.py``, 60 s, standard model, k = 0): 750
agents of random-64-64-10-random-1 (40 s) and 400 of warehouse-10-20-10-2-1-random-1 (37 s).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mapf_gym.errors import ConfigError, PlannerTimeoutError
from mapf_gym.maps.instance import Instance
from mapf_gym.planners.base import Planner, PlanResult, Timer
from mapf_gym.planners.constraints import ReservationSet
from mapf_gym.planners.grid_sipp import check_low_level
from mapf_gym.planners.models import MAPFModel
from mapf_gym.planners.registry import register
from mapf_gym.planners.search import FOUND, TIMEOUT, SingleAgentSolver

#: How a node's conflict to branch on is chosen.
CONFLICT_CHOICES = ("latest", "earliest")


def bits(mask: int) -> list[int]:
    """Indices of the set bits of ``mask``, ascending.

    >>> bits(0b10110)
    [1, 2, 4]
    """
    out = []
    while mask:
        low = mask & -mask
        out.append(low.bit_length() - 1)
        mask ^= low
    return out


def mask_array(mask: int, n: int) -> np.ndarray:
    """Bitset ``mask`` over ``n`` robots as a bool array.

    >>> mask_array(0b101, 4).tolist()
    [True, False, True, False]
    """
    raw = np.frombuffer(mask.to_bytes((n + 7) // 8 or 1, "little"), np.uint8)
    return np.unpackbits(raw, bitorder="little")[:n].astype(np.bool_)


@dataclass
class _Node:
    """A PBS node: paths, the priority relation and the current conflicts.

    Priorities and conflicts are Python-int bitsets over robots: ``above[i]`` holds every robot
    with higher priority than ``i`` (transitively), ``below[i]`` every lower one, and
    ``cmask[i]`` every robot whose path conflicts with ``i``'s; ``ctime`` maps a pair
    ``(a, b)``, ``a < b``, to its earliest conflict time.
    """

    paths: list[Any]
    above: list[int]
    below: list[int]
    cmask: list[int]
    ctime: dict[tuple[int, int], float] = field(default_factory=dict)
    cost: float = 0.0
    depth: int = 0

    def child(self, hi: int, lo: int) -> _Node:
        """Copy with ``hi`` ranked above ``lo`` (and the transitive consequences)."""
        above, below = list(self.above), list(self.below)
        new_above = above[hi] | (1 << hi)
        for x in bits(below[lo] | (1 << lo)):
            above[x] |= new_above
        new_below = below[lo] | (1 << lo)
        for y in bits(above[hi] | (1 << hi)):
            below[y] |= new_below
        return _Node(list(self.paths), above, below, list(self.cmask), dict(self.ctime),
                     self.cost, self.depth + 1)  # fmt: skip


class _Search:
    """State shared by the nodes of one PBS run (solver, tables, conflict index, clock)."""

    def __init__(self, instance: Instance, model: MAPFModel, solver: SingleAgentSolver,
                 timer: Timer, use_cat: bool):  # fmt: skip
        self.instance = instance
        self.solver = solver
        self.timer = timer
        self.index = model.conflict_index(instance)
        table = solver.new_table()
        self.reserved = ReservationSet(table)
        self.cat = (
            ReservationSet(table, soft=True) if use_cat and hasattr(table, "soft_reserve") else None
        )
        self.timed_out = False

    def set_path(self, node: _Node, agent: int, path: Any) -> None:
        """Replace one path and refresh that robot's conflicts.

        Raises:
            PlannerTimeoutError: the time limit passed during the conflict scan.
        """
        old = node.paths[agent]
        node.cost += path.cost - (old.cost if old is not None else 0.0)
        node.paths[agent] = path
        self.index.update(agent, path)
        cmask, ctime = node.cmask, node.ctime
        clear = ~(1 << agent)
        for j in bits(cmask[agent]):
            cmask[j] &= clear
            del ctime[(agent, j) if agent < j else (j, agent)]
        robots, times = self.index.conflicting(agent, deadline=self.timer.deadline)
        mask = 0
        for j, t in zip(robots.tolist(), times.tolist()):
            cmask[j] |= 1 << agent
            mask |= 1 << j
            ctime[(agent, j) if agent < j else (j, agent)] = t
        cmask[agent] = mask

    def replan(self, node: _Node, agent: int) -> bool:
        """Plan ``agent`` against all robots above it; False if no path (or timeout)."""
        paths = node.paths
        ids = np.fromiter(map(id, paths), np.int64, len(paths))
        self.reserved.sync_masked(paths, mask_array(node.above[agent], len(paths)), ids)
        if self.cat is not None:
            others = np.ones(len(paths), np.bool_)
            others[agent] = False
            self.cat.sync_masked(paths, others, ids)
        out = self.solver.plan(agent, self.reserved.table, deadline=self.timer.deadline)
        if out.status != FOUND:
            self.timed_out = out.status == TIMEOUT
            return False
        try:
            self.set_path(node, agent, out.path)
        except PlannerTimeoutError:
            self.timed_out = True
            return False
        return True

    def update_plan(self, node: _Node, agent: int) -> bool:
        """Replan ``agent`` and every robot below it that conflicts with a robot above it.

        Robots are visited in topological order: an ancestor has strictly fewer ancestors.
        """
        above = node.above
        members = bits(node.below[agent])
        members.sort(key=lambda m: (above[m].bit_count(), m))
        if not self.replan(node, agent):
            return False
        for j in members:
            if node.cmask[j] & above[j] and not self.replan(node, j):
                return False
        return True


@register("pbs")
class PriorityBasedSearch(Planner):
    """Priority-based search (depth-first over priority orders); see the module docstring.

    Args:
        cat: break ties in the low level towards paths with fewer conflicts with the current
            paths of all other robots (a conflict-avoidance table; fewer PBS nodes).
        low_level: grid low level: ``"auto"`` (default: the faster per call), ``"astar"``
            (space-time A*) or ``"sipp"`` (safe intervals); same optimal costs.
    """

    anytime = False

    def __init__(self, cat: bool = True, conflict: str = "latest", low_level: str = "auto"):
        self.low_level = check_low_level(low_level)
        if conflict not in CONFLICT_CHOICES:
            raise ConfigError(f"conflict must be one of {CONFLICT_CHOICES}, got {conflict!r}")
        self.cat = bool(cat)
        self.conflict = conflict

    def run(self, instance: Instance, model: MAPFModel, timer: Timer, seed: int) -> PlanResult:
        """Search for a conflict-free plan until the time limit."""
        n = instance.num_robots
        solver, early = self.prepare(instance, model, timer, seed)
        if early is not None:
            return early
        search = _Search(instance, model, solver, timer, self.cat)
        counters = {"high_level_nodes": 0, "generated_nodes": 1, "max_depth": 0}

        def stats() -> dict[str, Any]:
            return {**solver.stats(), **counters}

        root = _Node([None] * n, [0] * n, [0] * n, [0] * n)
        empty = solver.new_table()
        for i in range(n):
            out = solver.plan(i, empty, deadline=timer.deadline)
            if out.status != FOUND:
                return self.result("timeout", timer, model, seed, stats=stats())
            root.paths[i] = out.path
            root.cost += out.path.cost
        if timer.expired():
            return self.result("timeout", timer, model, seed, stats=stats())
        search.index.sync(root.paths)
        pairs = zip(*(x.tolist() for x in model.conflict_pairs(root.paths)))
        for a, b, t in sorted(pairs, key=lambda r: (r[2], r[0], r[1])):
            root.cmask[a] |= 1 << b
            root.cmask[b] |= 1 << a
            root.ctime[(a, b)] = t
        stack = [root]
        while stack:
            if timer.expired():
                return self.result("timeout", timer, model, seed, stats=stats())
            node = stack.pop()
            counters["high_level_nodes"] += 1
            counters["max_depth"] = max(counters["max_depth"], node.depth)
            if not node.ctime:
                return self.result("solved", timer, model, seed, paths=node.paths,
                                   instance=instance, stats=stats())  # fmt: skip
            ctime = node.ctime
            if self.conflict == "earliest":
                a, b = min(ctime, key=ctime.__getitem__)
            else:  # the most recently found conflict: those of the last replanned robot
                a, b = next(reversed(ctime))
            children = []
            for hi, lo in ((a, b), (b, a)):
                if node.below[lo] >> hi & 1:  # lo already above hi: would be a cycle
                    continue
                child = node.child(hi, lo)
                search.index.sync(child.paths)
                counters["generated_nodes"] += 1
                if search.update_plan(child, lo):
                    children.append(child)
                elif search.timed_out:
                    return self.result("timeout", timer, model, seed, stats=stats())
            children.sort(key=lambda c: c.cost, reverse=True)
            stack.extend(children)
        return self.result("failed", timer, model, seed, stats=stats())
