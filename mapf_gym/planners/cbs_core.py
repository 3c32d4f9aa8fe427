"""The CBS high-level search over a subset of robots (used by :mod:`~mapf_gym.planners.cbs`).

Conflict-Based Search (Sharon et al. 2015) with the ICBS improvements (Boyarski et al. 2015)
and an admissible heuristic (Felner et al. 2018; Li et al. 2019):

* **constraints** are negative: a cell forbidden over a time range ``[t0, t1]`` (``k``-robust
  vertex conflicts use ranges of ``k + 1`` timesteps, Chen et al. 2021; ``t0 = t1`` for
  ``k = 0``) or a move forbidden at a timestep; the shared low level
  (:class:`~mapf_gym.planners.search.GridSolver`) replans one robot under them, breaking ties
  by fewest conflicts with the other robots (a conflict-avoidance table);
* **conflict prioritisation**: conflicts are classified with MDDs (cardinal > semi-cardinal >
  non-cardinal, then earliest);
* **symmetry reasoning** (options ``target``, ``corridor``, ``rectangle``): such conflicts are
  split with the stronger constraint pairs of :mod:`~mapf_gym.planners.cbs_reasoning` and
  :mod:`~mapf_gym.planners.cbs_rectangle`. A branch may constrain every robot (a target
  split keeps all others off the parked robot's goal); each robot whose path breaks its new
  constraints is replanned in that child. Among conflicts of equal cardinality, target
  conflicts are chosen first (as CBSH2-RTC does);
* **bypass**: when a child of a non-cardinal split keeps the cost and has fewer conflicts, its
  path replaces the parent's and no children are added;
* **heuristic**: a vertex cover of the cardinal conflict graph (CG), of the dependency graph
  (DG, joint MDDs) or of the weighted dependency graph (WDG, pairs solved by a two-robot CBS),
  computed lazily when a node is first selected (then the node is re-queued). It is
  incremental, as in CBSH2: an edge weight depends only on its two robots' paths and
  constraints, so a child keeps its parent's edges between robots it did not replan and
  computes only the edges of the replanned robot.

Robots are local indices ``0..m-1`` of ``agents`` (global robot ids for the solver).
"""

from __future__ import annotations

import bisect
import heapq
import itertools
import time
from collections.abc import Callable, Sequence

import numpy as np

from mapf_gym.planners.cbs_heuristics import weighted_vertex_cover
from mapf_gym.planners.cbs_lowlevel import LowLevel
from mapf_gym.planners.cbs_node import Node, conflict_order, obeys, split
from mapf_gym.planners.cbs_reasoning import Branch, Branches, Constraint, target_split
from mapf_gym.planners.cbs_rectangle import rectangle_split
from mapf_gym.planners.conflict_index import ConflictIndex
from mapf_gym.planners.conflicts import Conflict, find_conflicts
from mapf_gym.planners.constraints import GridPath
from mapf_gym.planners.mdd import MDD, is_cardinal_edge, is_cardinal_vertex
from mapf_gym.planners.mdd_joint import dependent
from mapf_gym.planners.search import FOUND, INFEASIBLE

__all__ = ["CBSSearch", "LowLevel", "Node", "split"]

#: Conflict types.
NON_CARDINAL, SEMI_CARDINAL, CARDINAL = 0, 1, 2


class _OutOfTime(Exception):
    """Raised inside a node's classification/heuristic when the deadline has passed."""


class CBSSearch:
    """One CBS run on robots ``agents`` (global ids) from given root paths.

    Args:
        low: the low level.
        agents: global robot ids; the search indexes them locally.
        heuristic: ``"none"``, ``"cg"``, ``"dg"`` or ``"wdg"``.
        bypass: adopt cost-keeping children with fewer conflicts.
        prioritize: choose cardinal conflicts first (MDDs); otherwise the earliest conflict.
        pair_weight: for ``"wdg"``: ``(node, a, b) -> w_ab`` (a two-robot CBS).
        target: split target conflicts with the target split (length constraints).
        corridor: split conflicts inside corridors with the corridor split.
        rectangle: split rectangle conflicts with barrier constraints.
    """

    def __init__(
        self,
        low: LowLevel,
        agents: Sequence[int],
        heuristic: str = "cg",
        bypass: bool = True,
        prioritize: bool = True,
        pair_weight: Callable[[Node, int, int], int] | None = None,
        target: bool = False,
        corridor: bool = False,
        rectangle: bool = False,
    ):
        self.low = low
        self.target = target
        self.corridor = corridor
        self.rectangle = rectangle
        self.symmetry = {"target": 0, "corridor": 0, "rectangle": 0}
        self.agents = [int(a) for a in agents]
        self.heuristic = heuristic
        self.bypass = bypass
        self.prioritize = prioritize or heuristic != "none"
        self.pair_weight = pair_weight
        goals = np.array([low.solver.goal_cell(a) for a in self.agents], dtype=np.int64)
        self.index = ConflictIndex(len(self.agents), low.k, goals)
        self.open: list[tuple[int, int, int, Node]] = []
        self.ids = itertools.count()
        self.generated = 0
        self.expanded = 0
        self.bypasses = 0
        self._dep: dict[tuple, bool] = {}
        self._covers: dict[tuple, int] = {}  # vertex-cover memo per component
        self.deadline: float | None = None

    # ---------------------------------------------------------------- nodes
    def root(self, paths: Sequence[GridPath], cons: Sequence[tuple] | None = None) -> Node:
        """The root node from per-robot paths (optimal under ``cons``, default none)."""
        cons = [tuple(c) for c in cons] if cons is not None else [()] * len(self.agents)
        paths = list(paths)
        conflicts = find_conflicts([p.cells for p in paths], self.low.k)
        g = int(sum(p.arrival for p in paths))
        node = Node(paths, cons, g, g, conflicts)
        self.push(node)
        return node

    def push(self, node: Node) -> None:
        """Queue a node by ``(f, conflicts, age)``."""
        self.generated += 1
        heapq.heappush(self.open, (node.f, len(node.conflicts), next(self.ids), node))

    def lower_bound(self) -> int:
        """Least ``f`` in the open list (a lower bound on the optimal sum of costs)."""
        return self.open[0][0] if self.open else -1

    def child(self, node: Node, branch: Branch, deadline: float | None) -> tuple[Node | None, str]:
        """Apply one branch of a split: ``(child or None, status)``.

        The branch's robot gets ``branch.cons``, every other robot ``branch.others`` and the
        robots of ``branch.extra`` theirs; each robot whose current path breaks its new
        constraints is replanned (the branch's robot always, unless its new constraints are
        only length or "from then on" ones that it obeys).
        """
        added: dict[int, tuple[Constraint, ...]] = {branch.agent: branch.cons}
        if branch.others:
            for j in range(len(node.cons)):
                if j != branch.agent:
                    added[j] = branch.others
        for j, more in branch.extra:
            added[j] = added.get(j, ()) + more
        cons = list(node.cons)
        for j, more in added.items():
            cons[j] = node.cons[j] + more
        replan = sorted(j for j, more in added.items() if not obeys(node.paths[j], more))
        paths = list(node.paths)
        for j in replan:
            self.low.sync_soft(self.agents, paths, self.agents[j])
            path, status = self.low.plan(self.agents[j], cons[j], deadline)
            if path is None:
                return None, status
            paths[j] = path
        g = node.g + sum(paths[j].arrival - node.paths[j].arrival for j in replan)
        gone = set(replan)
        conflicts = [c for c in node.conflicts if c.a not in gone and c.b not in gone]
        done: set[int] = set()
        for j in replan:  # the rest stays sorted: insert the new ones, each pair once
            for c in self._conflicts_of(paths, j):
                if (c.b if c.a == j else c.a) not in done:
                    bisect.insort(conflicts, c, key=conflict_order)
            done.add(j)
        kid = Node(paths, cons, g, max(node.f, g), conflicts, node.depth + 1)
        kid.changed = tuple(replan)
        kid.mdds = {j: m for j, m in node.mdds.items() if j not in gone}
        kid.types = {c: t for c, t in node.types.items() if c.a not in gone and c.b not in gone}
        kid.edges = {e: w for e, w in node.edges.items() if e[0] not in gone and e[1] not in gone}
        return kid, FOUND

    def _conflicts_of(self, paths: list[GridPath], agent: int) -> list[Conflict]:
        """Every conflict of robot ``agent``'s path with the others (one compiled scan)."""
        self.index.sync(paths)
        return self.index.conflicts_of(agent)

    # --------------------------------------------------------- classification
    def mdd(self, node: Node, agent: int) -> MDD | None:
        """The node's MDD of local robot ``agent`` (cached in the node)."""
        if agent not in node.mdds:
            if self.deadline is not None and time.perf_counter() >= self.deadline:
                raise _OutOfTime
            p = node.paths[agent]
            node.mdds[agent] = self.low.mdd(self.agents[agent], node.cons[agent], p.arrival)
        return node.mdds[agent]

    def classify(self, node: Node, c: Conflict) -> int:
        """Cardinality of a conflict (:data:`CARDINAL`, ...), cached in the node."""
        t = node.types.get(c)
        if t is None:
            ma, mb = self.mdd(node, c.a), self.mdd(node, c.b)
            if self._target_branches(node, c) is not None:
                # the parked robot's branch always costs it; the other's forbids the goal for good
                ca = True
                cb = mb is not None and is_cardinal_vertex(mb, c.cell, range(c.t_b, mb.cost + 1))
            elif c.kind == "edge":
                ca = ma is not None and is_cardinal_edge(ma, c.cell, c.cell2, c.t_a)
                cb = mb is not None and is_cardinal_edge(mb, c.cell2, c.cell, c.t_b)
            else:
                t0 = min(c.t_a, c.t_b)
                span = range(t0, t0 + self.low.k + 1)
                ca = ma is not None and is_cardinal_vertex(ma, c.cell, span)
                cb = mb is not None and is_cardinal_vertex(mb, c.cell, span)
            t = int(ca) + int(cb)
            node.types[c] = t
        return t

    def choose(self, node: Node) -> Conflict:
        """The conflict to split on: highest cardinality, then target conflicts, then earliest.

        Among conflicts of equal cardinality a target conflict goes first, as in CBSH2-RTC:
        its split settles the parked robot's goal for every robot at once.
        """
        if not self.prioritize:
            return node.conflicts[0]
        return max(
            node.conflicts,
            key=lambda c: (self.classify(node, c), c.kind == "target", -c.time),
        )

    def compute_h(self, node: Node) -> int:
        """The node's admissible heuristic (timesteps of extra sum of costs).

        Edge weights already in ``node.edges`` (inherited from the parent for robots it did
        not replan) are reused; the others are computed and stored there.
        """
        if self.heuristic == "none" or not node.conflicts:
            return 0
        known = node.edges
        pairs: dict[tuple[int, int], int] = {}
        for c in node.conflicts:
            key = (c.a, c.b) if c.a < c.b else (c.b, c.a)
            if key not in known:
                pairs[key] = max(pairs.get(key, 0), self.classify(node, c))
        for (a, b), best in pairs.items():
            known[(a, b)] = self._edge_weight(node, a, b, best)
        return weighted_vertex_cover(known, deadline=self.deadline, memo=self._covers)

    def _edge_weight(self, node: Node, a: int, b: int, best: int) -> int:
        """Heuristic weight of the pair ``a < b`` whose most cardinal conflict is ``best``.

        WDG solves the pair when it is cardinal or dependent (``k <= 1``: the joint MDD says
        whether an independent pair exists, so the others weigh 0), and every conflicting
        pair for ``k > 1``, where no joint-MDD test exists.
        """
        w = 1 if best == CARDINAL else 0
        if self.heuristic in ("dg", "wdg") and self.low.k <= 1 and not w:
            w = int(self._dependent(node, a, b))
        wdg = self.heuristic == "wdg" and self.pair_weight is not None
        if wdg and (w or self.low.k > 1):
            if self.deadline is not None and time.perf_counter() >= self.deadline:
                raise _OutOfTime
            w = max(w, self.pair_weight(node, a, b))
        return w

    def _dependent(self, node: Node, a: int, b: int) -> bool:
        ma, mb = self.mdd(node, a), self.mdd(node, b)
        if ma is None or mb is None:
            return False
        # an MDD is fixed by its robot, constraints and cost
        key = (a, b, node.cons[a], node.cons[b], ma.cost, mb.cost)
        if key not in self._dep:
            self._dep[key] = dependent(ma, mb, self.low.succ, self.low.cell_of, self.low.k)
        return self._dep[key]

    # ------------------------------------------------------------------ loop
    def run(self, deadline: float | None, node_limit: int | None = None) -> tuple[Node | None, str]:
        """Best-first search until a conflict-free node is selected.

        Returns:
            ``(goal node, "found")``, ``(None, "infeasible")`` (tree exhausted) or
            ``(None, "timeout")`` (deadline or ``node_limit`` expansions reached).
        """
        self.deadline = deadline
        while self.open:
            if deadline is not None and time.perf_counter() >= deadline:
                return None, "timeout"
            if node_limit is not None and self.expanded >= node_limit:
                return None, "timeout"
            f, _, _, node = heapq.heappop(self.open)
            if not node.conflicts:
                heapq.heappush(self.open, (f, 0, next(self.ids), node))
                return node, FOUND
            try:
                if not node.h_done:
                    node.h = self.compute_h(node)
                    node.h_done = True
                    if node.g + node.h > node.f:
                        node.f = node.g + node.h
                        self.push(node)
                        continue
                status = self.expand(node, deadline)
            except _OutOfTime:
                status = "timeout"
            if status not in (FOUND, INFEASIBLE):
                heapq.heappush(self.open, (node.f, len(node.conflicts), next(self.ids), node))
                return None, status
        return None, INFEASIBLE

    def _target_branches(self, node: Node, c: Conflict) -> Branches | None:
        if not self.target:
            return None
        return target_split(c, node.paths[c.a].arrival, self.low.k)

    def branches(self, node: Node, c: Conflict) -> Branches:
        """The split of conflict ``c``: target, rectangle, corridor, grown rectangle, else plain."""
        found = self._target_branches(node, c)
        if found is not None:
            self.symmetry["target"] += 1
            return found
        found = self._rectangle_branches(node, c, grown=False)
        if found is not None:
            return found
        if self.corridor and c.kind != "target":
            cells = (node.paths[c.a].cells, node.paths[c.b].cells)
            solver = self.low.solver
            ids = (self.agents[c.a], self.agents[c.b])
            starts = (solver.start_state(ids[0]), solver.start_state(ids[1]))
            found = self.low.corridors.split(c, cells, starts)
            if found is None:
                goals = (solver.goal_cell(ids[0]), solver.goal_cell(ids[1]))
                found = self.low.corridors.target_split(c, cells, starts, goals)
            if found is not None:
                self.symmetry["corridor"] += 1
                return found
        found = self._rectangle_branches(node, c, grown=True)
        if found is not None:
            return found
        return [Branch(agent, (con,)) for agent, con in split(c, self.low.k)]

    def _rectangle_branches(self, node: Node, c: Conflict, grown: bool) -> Branches | None:
        """The start-based (or grown) rectangle split of ``c`` if on and applicable."""
        if not self.rectangle:
            return None
        grid = self.low.solver.instance.grid
        cells = (node.paths[c.a].cells, node.paths[c.b].cells)
        found = rectangle_split(c, cells, grid.width, grid.height, self.low.k, grown)
        if found is not None:
            self.symmetry["rectangle"] += 1
        return found

    def expand(self, node: Node, deadline: float | None) -> str:
        """Split the node on its chosen conflict (or bypass); returns a low-level status."""
        self.expanded += 1
        conflict = self.choose(node)
        kind = node.types.get(conflict, NON_CARDINAL)
        kids = []
        for branch in self.branches(node, conflict):
            kid, status = self.child(node, branch, deadline)
            if kid is None:
                if status != INFEASIBLE:
                    return status
                continue
            if (
                self.bypass
                and kind != CARDINAL
                and kid.g == node.g
                and len(kid.conflicts) < len(node.conflicts)
            ):
                self._adopt(node, kid)
                return FOUND
            kids.append(kid)
        for kid in kids:
            self.push(kid)
        return FOUND

    def _adopt(self, node: Node, kid: Node) -> None:
        """Bypass: take the child's paths (each as costly, so optimal under the node's too)."""
        self.bypasses += 1
        node.paths = kid.paths
        node.conflicts = kid.conflicts
        node.types = kid.types
        node.edges = kid.edges
        kept = {j: node.mdds[j] for j in kid.changed if node.mdds.get(j) is not None}
        node.mdds = {**kid.mdds, **kept}
        node.h_done = False
        node.f = max(node.f, node.g)
        self.push(node)
