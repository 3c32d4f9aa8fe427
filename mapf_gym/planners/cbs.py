"""CBS: optimal sum of costs on the standard and rotation models (``k``-robust too).

The planner registered as ``"cbs"`` runs the search of :mod:`~mapf_gym.planners.cbs_core`:
Conflict-Based Search with MDD-based conflict prioritisation (cardinal, semi-cardinal,
non-cardinal), bypass, a conflict-avoidance table in the shared low level, and one of the
admissible heuristics below (option ``heuristic``):

* ``"wdg"`` (default): weighted dependency graph (Li et al. 2019). Each pair of conflicting
  robots is weighted by the extra cost of its optimal two-robot solution under the node's
  constraints, found by a small CBS (memoised per pair and constraint sets; a pair search that
  exceeds ``pair_node_limit`` nodes uses its lower bound instead, still admissible). The
  least-weight vertex cover is the heuristic. Strongest, and the one CBSH2 recommends. For
  ``k <= 1`` only cardinal or dependent pairs (joint MDDs; for ``k = 1`` the joint search
  also rejects entering a cell the other robot held one step before) are solved; for
  ``k > 1`` every conflicting pair is (a k-robust conflict spans more than one joint move).
* ``"dg"``: dependency graph (joint MDDs, ``k <= 1``), cheaper per node, weaker;
* ``"cg"``: cardinal conflict graph only; ``"none"``: plain ICBS ordering.

Symmetry reasoning of CBSH2-RTC (Li et al. 2021), options ``target``, ``corridor`` and
``rectangle`` (all on by default, any model and ``k``; :mod:`~mapf_gym.planners.cbs_reasoning`,
:mod:`~mapf_gym.planners.cbs_rectangle`): a robot parked at its goal and another passing it
branch on "finish later" / "finish by then, and nobody is there from then on"; two robots
meeting head-on in a corridor on "one of you reaches its exit no earlier than ..." (or, when
one's goal is inside, on its arrival time and the other's way around); two robots crossing on
Manhattan paths from their starts on two barriers of their rectangle (start-based rectangles,
not the generalised MDD-based ones). Among conflicts of equal cardinality, target conflicts
are split first. CBS itself makes no random choice: ``seed`` is recorded but not used.

Statuses: ``solved`` (optimal), ``timeout`` (``stats["lower_bound"]`` holds the best proven
lower bound on the optimal sum of costs), ``infeasible`` (some goal unreachable, or the
constraint tree exhausted).
"""

from __future__ import annotations

from typing import Any

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.maps.instance import Instance
from mapf_gym.planners.base import Planner, PlanResult, Timer
from mapf_gym.planners.cbs_core import CBSSearch, LowLevel, Node
from mapf_gym.planners.constraints import GridPath
from mapf_gym.planners.grid_sipp import check_low_level
from mapf_gym.planners.models import GridModel, MAPFModel
from mapf_gym.planners.registry import register
from mapf_gym.planners.search import FOUND, INFEASIBLE, GridSolver

HEURISTICS = ("none", "cg", "dg", "wdg")
#: The symmetry-reasoning options of :class:`CBS` (each a bool keyword, default on).
REASONING = ("target", "corridor", "rectangle")


def reasoning_options(*on: str) -> dict[str, bool]:
    """CBS keywords that switch on exactly the reasoning kinds ``on`` (the others off).

    >>> reasoning_options("target")
    {'target': True, 'corridor': False, 'rectangle': False}
    """
    unknown = set(on) - set(REASONING)
    if unknown:
        raise ConfigError(f"unknown CBS reasoning {sorted(unknown)}; expected some of {REASONING}")
    return {name: name in on for name in REASONING}


class _PairWeights:
    """WDG edge weights: the extra cost of each conflicting pair, solved by a two-robot CBS."""

    def __init__(self, low: LowLevel, node_limit: int, deadline: float | None, reasoning: dict):
        self.low = LowLevel(low.solver, low.k, use_cat=False, memo=low.memo)
        self.reasoning = reasoning
        self.node_limit = node_limit
        self.deadline = deadline
        self.cache: dict[tuple[Any, ...], int] = {}
        self.searches = 0
        self.agents: list[int] = []
        self.symmetry = {"target": 0, "corridor": 0, "rectangle": 0}  # splits in pair searches

    def __call__(self, node: Node, a: int, b: int) -> int:
        ga, gb = self.agents[a], self.agents[b]
        key = (ga, gb, node.cons[a], node.cons[b])
        w = self.cache.get(key)
        if w is None:
            self.searches += 1
            sub = CBSSearch(self.low, [ga, gb], heuristic="dg", bypass=True, **self.reasoning)
            sub.root([node.paths[a], node.paths[b]], [node.cons[a], node.cons[b]])
            goal, status = sub.run(self.deadline, self.node_limit)
            for name, count in sub.symmetry.items():
                self.symmetry[name] += count
            base = node.paths[a].arrival + node.paths[b].arrival
            if goal is not None:
                w = goal.g - base
            elif status == "timeout":  # budget hit: the pair's proven bound is admissible
                w = max(sub.lower_bound() - base, 0)
            else:  # no two-robot solution: the node is a dead end; 0 stays admissible
                w = 0
            self.cache[key] = w
        return w


@register("cbs")
class CBS(Planner):
    """Optimal CBS (see the module docstring).

    Args:
        heuristic: ``"wdg"`` (default), ``"dg"``, ``"cg"`` or ``"none"``.
        bypass: adopt a child's path when it keeps the cost and has fewer conflicts.
        prioritize: split on cardinal conflicts first (MDDs); ``False`` takes the earliest
            (only with ``heuristic="none"``, since the heuristics classify conflicts anyway).
        cat: conflict-avoidance table in the low level (tie-breaking by fewest conflicts).
        pair_node_limit: node budget of each WDG pair search.
        target: target reasoning (split target conflicts on the parked robot's arrival).
        corridor: corridor reasoning (split head-on conflicts in corridors on exit times).
        rectangle: rectangle reasoning (split crossing Manhattan paths on two barriers).
        low_level: grid low level: ``"auto"`` (default: the faster per call), ``"astar"``
            (space-time A*) or ``"sipp"`` (safe intervals); same optimal costs.
    """

    anytime = False

    def __init__(
        self,
        heuristic: str = "wdg",
        bypass: bool = True,
        prioritize: bool = True,
        cat: bool = True,
        pair_node_limit: int = 64,
        target: bool = True,
        corridor: bool = True,
        rectangle: bool = True,
        low_level: str = "auto",
    ):
        self.low_level = check_low_level(low_level)
        if heuristic not in HEURISTICS:
            raise ConfigError(f"unknown CBS heuristic {heuristic!r}; expected one of {HEURISTICS}")
        if pair_node_limit < 1:
            raise ConfigError(f"pair_node_limit must be >= 1, got {pair_node_limit}")
        self.heuristic = heuristic
        self.bypass = bool(bypass)
        self.prioritize = bool(prioritize)
        self.cat = bool(cat)
        self.pair_node_limit = int(pair_node_limit)
        self.reasoning = {
            "target": bool(target), "corridor": bool(corridor), "rectangle": bool(rectangle)
        }  # fmt: skip

    def warm_up(self) -> None:
        """Run a tiny CBS so its kernels (MDDs, joint MDDs, constraints) load before the clock.

        The kernels take the same array types on both grid models, so one run loads them all.
        """
        grid = GridMap.from_ascii("....\n.@..\n....")
        inst = Instance(grid, [[0, 0], [3, 0]], [[3, 0], [0, 0]])
        low = LowLevel(GridSolver(inst, low_level=self.low_level), 0)
        pairs = _PairWeights(low, 8, None, self.reasoning)
        search = CBSSearch(low, range(2), "wdg", pair_weight=pairs, **self.reasoning)
        pairs.agents = search.agents
        search.root([low.plan(i, (), None)[0] for i in range(2)])
        search.run(None, node_limit=50)

    def run(self, instance: Instance, model: MAPFModel, timer: Timer, seed: int) -> PlanResult:
        """Search for an optimal plan until the time limit."""
        if model.name == "kinodynamic":
            from mapf_gym.planners.cbs_kino import solve_kinodynamic  # the model loads lazily

            return solve_kinodynamic(self, instance, model, timer, seed)
        if not isinstance(model, GridModel):
            raise ConfigError(
                f"cbs supports the standard, rotation and kinodynamic models, not {model.name!r}"
            )
        n = instance.num_robots
        solver, early = self.prepare(instance, model, timer, seed)
        if early is not None:
            return early
        low = LowLevel(solver, model.k, use_cat=self.cat)
        pairs = _PairWeights(low, self.pair_node_limit, timer.deadline, self.reasoning)
        search = CBSSearch(
            low, range(n), self.heuristic, self.bypass, self.prioritize,
            pair_weight=pairs if self.heuristic == "wdg" else None, **self.reasoning,
        )  # fmt: skip
        pairs.agents = search.agents
        roots, status = self._root_paths(low, n, timer)
        if roots is None:
            final = "infeasible" if status == INFEASIBLE else "timeout"
            return self.result(final, timer, model, seed, stats=self._stats(search, pairs, -1))
        search.root(roots)
        root_soc = search.open[0][3].g
        goal, status = search.run(timer.deadline)
        stats = self._stats(search, pairs, root_soc)
        if goal is not None:
            stats["lower_bound"] = goal.g
            return self.result("solved", timer, model, seed, paths=goal.paths,
                               instance=instance, stats=stats)  # fmt: skip
        final = "infeasible" if status == INFEASIBLE else "timeout"
        return self.result(final, timer, model, seed, stats=stats)

    @staticmethod
    def _root_paths(low: LowLevel, n: int, timer: Timer) -> tuple[list[GridPath] | None, str]:
        """Each robot's optimal path, avoiding the earlier ones softly (tie-breaking only)."""
        paths: list[GridPath] = []
        for i in range(n):
            low.sync_soft(range(i), paths, i)
            path, status = low.plan(i, (), timer.deadline)
            if path is None:
                return None, status
            paths.append(path)
        return paths, FOUND

    @staticmethod
    def _stats(search: CBSSearch, pairs: _PairWeights, root_soc: int) -> dict[str, Any]:
        return {
            **search.low.solver.stats(),
            "high_level_nodes": search.expanded,
            "generated_nodes": search.generated,
            "bypasses": search.bypasses,
            "lower_bound": search.lower_bound(),
            "root_soc": root_soc,
            "mdds_built": search.low.mdds_built + pairs.low.mdds_built,
            "mdd_memo_hits": search.low.memo.hits,
            "pair_searches": pairs.searches,
            **{f"{name}_splits": count for name, count in search.symmetry.items()},
            **{f"pair_{name}_splits": count for name, count in pairs.symmetry.items()},
        }
