"""LaCAM*: anytime lazy constraints addition search (Okumura, AAAI 2023 and IJCAI 2023).

LaCAM searches the space of configurations (one cell per robot; on the rotation model one
``cell * 4 + heading`` state per robot). A high-level node holds a configuration; its
successors are generated lazily, one per visit, by PIBT (:mod:`mapf_gym.planners.lacam_pibt`,
:mod:`mapf_gym.planners.lacam_pibt_rotation`) under a *constraint* ("robot ``i`` moves to
cell ``v``", "robot ``j`` moves to ``u``", ...) taken from the node's low-level search tree,
which grows breadth-first over the robots in the node's priority order and their five
possible cells (four actions on the rotation model: forward, turn left or right, wait).
The high level is a depth-first search (a stack) with a table of explored configurations,
so PIBT's greedy step is followed while it leads somewhere and other steps
are tried when it cycles. Every configuration is eventually generated from every node, which
makes LaCAM complete: it finds a plan when one exists and proves infeasibility otherwise
(``OPEN`` exhausted).

LaCAM* keeps searching after the first plan: the explored configurations form a graph whose
edges cost the number of robots not resting at their goal (the "sum of loss", which equals
the sum of costs when robots never leave their goal). Each time an explored configuration is
reached again the graph gets the new edge and the costs-so-far are repaired by Dijkstra from
there (which may lower the goal's cost); nodes whose cost plus the heuristic (sum of
distances) cannot beat the best plan are discarded. With a small probability a revisit
continues from the start configuration instead (a restart, which diversifies the
refinement). When ``OPEN`` is empty the best plan is optimal for the sum of loss. Each
improving plan (lower sum of costs) is yielded by
:meth:`~mapf_gym.planners.base.Planner.iter_solutions`.

Standard and rotation models with ``k = 0`` (PIBT plans one joint unit-time step with
vertex and swap conflicts; a k-robust conflict spans several steps, which one-step
configurations do not see). On the rotation model a robot is at its goal in any heading.
Memory: each explored configuration stores two ``[num_robots]`` arrays, so the search stops
(status ``failed`` if no plan yet) after ``max_nodes`` configurations (default: 2e7 robot
entries in all, about 160 MB). Same seed, same plans. PIBT is compiled with numba: 45-53x
faster per configuration step than the same code as Python (``benchmarks/lacam_numba.py``).
"""

from __future__ import annotations

import heapq
import itertools
from collections import deque
from collections.abc import Iterator
from typing import Any

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.maps.instance import Instance
from mapf_gym.planners import lacam_pibt_rotation as rotation_pibt
from mapf_gym.planners.base import Planner, PlanResult, Timer
from mapf_gym.planners.constraints import GridPath
from mapf_gym.planners.lacam_pibt import next_config
from mapf_gym.planners.models import MAPFModel, RotationModel, StandardModel
from mapf_gym.planners.registry import register
from mapf_gym.planners.rotation_schedule import schedule_rotation
from mapf_gym.planners.search import GridSolver

_EMPTY = np.zeros(0, np.int32)
#: Most robot x cell distance entries (int32) LaCAM* allocates: 2 GB.
MAX_DISTANCE_ENTRIES = 500_000_000


class _Node:
    """A high-level node: a configuration (bytes of int32 states), priorities and graph links."""

    __slots__ = ("key", "prio", "parent", "links", "g", "h", "tree")

    def __init__(self, key: bytes, prio: np.ndarray, parent: _Node | None, g: int, h: int):
        self.key = key
        self.prio = prio  # float32 [n]: PIBT priorities (higher plans first)
        self.parent = parent
        self.links: dict[_Node, int] = {}  # neighbour -> edge cost (sum of loss of the step)
        self.g = g
        self.h = h
        self.tree: deque[tuple[np.ndarray, np.ndarray]] = deque([(_EMPTY, _EMPTY)])

    def config(self) -> np.ndarray:
        """States per robot (int32 ``[n]``, read-only view): cells, or ``cell * 4 + h``."""
        return np.frombuffer(self.key, np.int32)


class _Search:
    """One LaCAM* run: the configuration graph, OPEN, and the best goal node."""

    def __init__(
        self, solver: GridSolver, n: int, rng: np.random.Generator, max_nodes: int,
        restart: float = 0.0,
    ):  # fmt: skip
        self.n = n
        self.restart = restart
        self.rng = rng
        self.max_nodes = max_nodes
        self.nbr = np.ascontiguousarray(solver.nbr, dtype=np.int32)
        self.shift = 2 if solver.headings == 4 else 0  # state >> shift = cell
        self.goals = np.array([solver.goal_cell(i) for i in range(n)], np.int32)
        self.dist = np.stack([solver.distances.get(int(g)) for g in self.goals]).astype(np.int32)
        cells = len(self.nbr)
        self.deg = (self.nbr >= 0).sum(axis=1).astype(np.int32)
        self.occ_now = np.full(cells, -1, np.int32)
        self.occ_nxt = np.full(cells, -1, np.int32)
        self.q_to = np.empty(n, np.int32)
        self.rows = np.arange(n)
        starts = np.array([solver.start_state(i) for i in range(n)], np.int32)
        d0 = self.dist[self.rows, starts].astype(np.float32)
        root = _Node(starts.tobytes(), d0 / (d0.max(initial=0) + 1), None, 0, self.h(starts))
        self.root = root
        self.explored: dict[bytes, _Node] = {root.key: root}
        self.open: list[_Node] = [root]
        self.goal: _Node | None = None
        self.generated = 0
        self.node_limit_hit = False
        self.seeded: int | None = None  # sum of costs of a scheduled seed plan, if any
        self._tick = itertools.count()

    def h(self, q: np.ndarray) -> int:
        """Sum of the robots' distances to their goals."""
        return int(self.dist[self.rows, q].sum())

    def loss(self, qa: np.ndarray, qb: np.ndarray) -> int:
        """Robots not resting at their goal cell during the step ``qa -> qb``."""
        goals = self.goals
        return int(np.count_nonzero(((qa >> self.shift) != goals) | ((qb >> self.shift) != goals)))

    def moves(self, state: int) -> list[int]:
        """The states a robot may take in one step from ``state`` (the wait last)."""
        if self.shift:
            return rotation_pibt.successors(state, self.nbr)
        return [int(v) for v in self.nbr[state] if v >= 0] + [state]

    def next_config(self, q: np.ndarray, order: np.ndarray, who: np.ndarray,
                    where: np.ndarray, seed: int) -> bool:  # fmt: skip
        """PIBT's joint step from ``q`` into ``self.q_to`` under the constraint."""
        if self.shift:
            return rotation_pibt.next_config(
                q, self.q_to, order, who, where, self.nbr, self.dist, self.occ_now,
                self.occ_nxt, seed,
            )  # fmt: skip
        return next_config(q, self.q_to, order, who, where, self.nbr, self.deg, self.goals,
                           self.dist, self.occ_now, self.occ_nxt, seed)  # fmt: skip

    def step(self) -> bool:
        """One LaCAM* iteration; False when the search is over (OPEN empty or memory full)."""
        if not self.open or self.node_limit_hit:
            return False
        node = self.open[-1]
        # h = 0 exactly at goal configurations (any heading on the rotation model)
        if node.h == 0 and (self.goal is None or node.g < self.goal.g):
            self.goal = node
        if self.goal is not None and node.g + node.h >= self.goal.g:
            self.open.pop()
            return True
        if not node.tree:
            self.open.pop()
            return True
        who, where = node.tree.popleft()
        q = node.config()
        order = np.argsort(-node.prio, kind="stable").astype(np.int32)
        if len(who) < self.n:
            i = int(order[len(who)])
            states = self.moves(int(q[i]))
            for j in self.rng.permutation(len(states)):
                node.tree.append((np.append(who, i).astype(np.int32),
                                  np.append(where, states[j]).astype(np.int32)))  # fmt: skip
        seed = int(self.rng.integers(1, 2**63))
        self.generated += 1
        if not self.next_config(q, order, who, where, seed):
            return True
        self._adopt(node, q, self.q_to)
        return True

    def _adopt(self, node: _Node, q: np.ndarray, q_new: np.ndarray) -> None:
        """Link the configuration ``q_new`` reached from ``node`` (new or known)."""
        key = q_new.tobytes()
        cost = self.loss(q, q_new)
        known = self.explored.get(key)
        if known is not None:
            node.links[known] = cost
            known.links[node] = cost
            self._rewire(node)
            restart = self.restart > 0 and self.rng.random() < self.restart
            self.open.append(self.root if restart else known)
            return
        if len(self.explored) >= self.max_nodes:
            self.node_limit_hit = True
            return
        at_goal = (q_new >> self.shift) == self.goals
        prio = np.where(at_goal, node.prio - np.floor(node.prio), node.prio + 1).astype(np.float32)
        new = _Node(key, prio, node, node.g + cost, self.h(q_new))
        node.links[new] = cost
        new.links[node] = cost
        self.explored[key] = new
        self.open.append(new)

    def _rewire(self, start: _Node) -> None:
        """Dijkstra from ``start``: lower costs-so-far (and parents) through the new edge."""
        heap = [(start.g, next(self._tick), start)]
        while heap:
            g, _, a = heapq.heappop(heap)
            if g > a.g:
                continue
            for b, cost in a.links.items():
                if a.g + cost < b.g:
                    b.g = a.g + cost
                    b.parent = a
                    heapq.heappush(heap, (b.g, next(self._tick), b))
                    if self.goal is not None and b.g + b.h < self.goal.g:
                        self.open.append(b)

    def seed(self, states: np.ndarray) -> None:
        """Add a known plan's configurations (``[T + 1, n]`` states, a valid step each)."""
        node = self.root
        for q_new in states[1:]:
            q_new = np.ascontiguousarray(q_new, np.int32)
            self._adopt(node, node.config(), q_new)
            known = self.explored.get(q_new.tobytes())
            if known is None:  # the node limit: keep what was added
                return
            node = known

    def paths(self) -> list[GridPath]:
        """The goal node's plan: each robot's states until it last reaches its goal cell."""
        configs = []
        node = self.goal
        while node is not None:
            configs.append(node.config())
            node = node.parent
        table = np.stack(configs[::-1]).astype(np.int64)  # [T + 1, n] states
        cells = table >> self.shift
        away = cells != self.goals[None, :]
        last = np.where(away.any(axis=0), len(table) - 1 - np.argmax(away[::-1], axis=0), -1)
        out = []
        for i in range(self.n):
            end = int(last[i]) + 2
            out.append(GridPath(table[:end, i].copy(), cells[:end, i].copy()))
        return out


@register("lacam")
class LaCAM(Planner):
    """Anytime LaCAM* with PIBT on the standard and rotation models (see the module docstring).

    Args:
        refine: keep improving after the first plan (LaCAM*); ``False`` returns the first.
        max_nodes: most configurations kept (``None``: ``2e7 // num_robots``, at least 1000).
        restart: probability, when a known configuration is reached again, of continuing
            from the start configuration instead (the explored graph is kept, so the search
            stays complete). On random-64-64-10 with 100 robots and warehouse-10-20-10-2-1
            with 200, 10 s: sum of loss 4451 -> 4413 and 22245 -> 21475 with 0.001 (none
            without restarts).
        schedule: on the rotation model, start from the standard-model LaCAM's first plan
            with turns inserted in its own passing orders (fast at scale, where PIBT with
            turns alone jams); ``False``: the rotation-model search alone.
    """

    anytime = True

    def __init__(
        self, refine: bool = True, max_nodes: int | None = None, restart: float = 1e-3,
        schedule: bool = True,
    ):  # fmt: skip
        if max_nodes is not None and max_nodes < 1:
            raise ConfigError(f"max_nodes must be >= 1, got {max_nodes}")
        if not 0 <= restart < 1:
            raise ConfigError(f"restart must be a probability in [0, 1), got {restart}")
        self.refine = bool(refine)
        self.max_nodes = max_nodes
        self.restart = float(restart)
        self.schedule = bool(schedule)

    def warm_up(self) -> None:
        """Run the PIBT kernel once on a two-cell map (loads it from numba's cache)."""
        nbr = np.array([[-1, 1, -1, -1], [-1, -1, -1, 0]], np.int32)
        q = np.frombuffer(np.zeros(1, np.int32).tobytes(), np.int32)  # read-only, as in a run
        one = np.ones(2, np.int32)
        dist = np.array([[1, 0]], np.int32)
        free = np.full(2, -1, np.int32)
        next_config(q, q.copy(), q.copy(), _EMPTY, _EMPTY, nbr, one, one[:1].copy(), dist, free,
                    free.copy(), 1)  # fmt: skip
        rotation_pibt.next_config(q, q.copy(), q.copy(), _EMPTY, _EMPTY, nbr,
                                  np.zeros((1, 8), np.int32), free, free.copy(), 1)  # fmt: skip

    def run_iter(
        self, instance: Instance, model: MAPFModel, timer: Timer, seed: int
    ) -> Iterator[PlanResult]:
        """Yield the first plan and every plan with a lower sum of costs."""
        if not isinstance(model, (StandardModel, RotationModel)) or model.k != 0:
            raise ConfigError(
                f"lacam plans for the standard and rotation models with k = 0, not {model!r}"
            )
        n = instance.num_robots
        cells = instance.grid.width * instance.grid.height
        cells *= 4 if isinstance(model, RotationModel) else 1
        if n * cells > MAX_DISTANCE_ENTRIES:
            raise ConfigError(
                f"lacam keeps one distance table per robot: {n} robots x {cells} states needs "
                f"{4 * n * cells / 1e9:.1f} GB, over {4 * MAX_DISTANCE_ENTRIES / 1e9:.0f} GB"
            )
        solver, early = self.prepare(instance, model, timer, seed)
        if early is not None:
            return early
        limit = self.max_nodes or max(1000, 20_000_000 // max(n, 1))
        rng = np.random.default_rng(seed)
        search = _Search(solver, n, rng, limit, self.restart)
        if search.shift and self.schedule:
            self._seed_rotation(search, instance, timer, rng.spawn(1)[0], limit)
        best: PlanResult | None = None
        best_loss = None
        while not timer.expired():
            if not search.step():
                break
            goal = search.goal
            if goal is None or goal.g == best_loss:
                continue
            best_loss = goal.g
            result = self._result(search, instance, model, timer, seed)
            if best is None or result.soc < best.soc:
                best = result
                yield best
            if not self.refine:
                break
        return self._final(search, best, instance, model, timer, seed)

    def _seed_rotation(self, search: _Search, instance: Instance, timer: Timer,
                       rng: np.random.Generator, limit: int) -> None:  # fmt: skip
        """Seed a rotation-model search with the standard model's first plan, scheduled.

        The standard-model LaCAM finds its first plan (until the time limit); its cells are
        turned into rotation actions in its own passing orders
        (:func:`~mapf_gym.planners.rotation_schedule.schedule_rotation`) and the resulting
        configurations join the search's graph, so the rotation search starts with a plan
        and refines it (LaCAM*).
        """
        std = _Search(StandardModel().solver(instance), search.n, rng, limit)
        while std.goal is None and not timer.expired() and std.step():
            pass
        if std.goal is None:
            return
        heads = search.root.config() & 3  # the start states' headings
        states = schedule_rotation([p.cells for p in std.paths()], heads, search.nbr)
        table = np.stack([np.pad(s, (0, max(map(len, states)) - len(s)), mode="edge")
                          for s in states], axis=1)  # fmt: skip
        search.seed(table)
        search.seeded = int(sum(len(s) - 1 for s in states))

    def _stats(self, search: _Search, solver_stats: dict[str, Any]) -> dict[str, Any]:
        return {
            **solver_stats, "high_level_nodes": len(search.explored),
            "generated_nodes": search.generated, "lower_bound": search.root.h,
            "loss": None if search.goal is None else search.goal.g,
            "node_limit_hit": search.node_limit_hit, "scheduled_soc": search.seeded,
            "optimal": not search.open and not search.node_limit_hit,
        }  # fmt: skip

    def _result(self, search: _Search, instance: Instance, model: MAPFModel, timer: Timer,
                seed: int) -> PlanResult:  # fmt: skip
        stats = self._stats(search, {"low_level_calls": search.generated})
        return self.result("solved", timer, model, seed, paths=search.paths(),
                           instance=instance, stats=stats, elapsed=timer.elapsed())  # fmt: skip

    def _final(self, search: _Search, best: PlanResult | None, instance: Instance,
               model: MAPFModel, timer: Timer, seed: int) -> PlanResult:  # fmt: skip
        stats = self._stats(search, {"low_level_calls": search.generated})
        if best is not None:
            best.stats = stats | {"loss": best.stats["loss"]}
            best.runtime = timer.elapsed()
            return best
        if not search.open and not search.node_limit_hit:
            return self.result("infeasible", timer, model, seed, stats=stats)
        status = "timeout" if timer.expired() else "failed"
        return self.result(status, timer, model, seed, stats=stats)
