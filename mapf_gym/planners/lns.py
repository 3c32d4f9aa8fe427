"""MAPF-LNS: anytime large neighbourhood search (Li et al. 2021), registered as ``"lns"``.

The initial plan comes from prioritized planning (PP, random order; the robots that find no
path, e.g. walled in by robots parked at their goals, move to the front of the order and PP
reruns). Each iteration then

1. picks a destroy heuristic (``random``, ``agent``-based or ``intersection``; see
   :mod:`~mapf_gym.planners.lns_neighbourhoods`) by adaptive roulette (ALNS weights with a
   reaction factor and a decay),
2. removes the paths of a neighbourhood of ``neighbourhood_size`` robots,
3. replans them with PP in a random order against every other robot's reserved path (the
   shared low level); each search gets the cost bound ``old cost - new costs so far -
   shortest distances of the robots still to replan``, so a repair that cannot beat the old
   paths stops inside the search instead of finishing it (about twice the iterations per
   second on warehouse-10-20-10-2-1 with 400 robots), and
4. keeps the new paths when the sum of costs did not increase (ties are kept, which lets the
   search drift); otherwise (a search found no path within its bound, or failed) restores
   the old paths.

Every strict improvement is yielded by :meth:`~mapf_gym.planners.base.Planner.iter_solutions`
with its ``elapsed`` time; :meth:`~mapf_gym.planners.base.Planner.solve` returns the best plan
at the time limit (or earlier, at the lower bound: the sum of shortest distances, or after
``max_iterations``). It runs on every model: standard (as in the paper), rotation, their
``k``-robust variants (PP reserves paths k-robustly) and the kinodynamic model (k-robust
too: continuous-time SIPP repairs, costs in seconds; the agent-based heuristic then takes
the robots sharing cells with the delayed robot's path, see
:mod:`~mapf_gym.planners.lns_state`). ``objective`` replaces the sum of costs by any cost of
whole plans (:mod:`~mapf_gym.planners.objective`). Same seed, same sequence of plans (for a
given iteration count: the time limit only truncates it).
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from typing import Any

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.maps.instance import Instance
from mapf_gym.numbers import is_finite_number
from mapf_gym.planners.base import Planner, PlanResult, Timer
from mapf_gym.planners.lns_neighbourhoods import HEURISTICS, AdaptiveWeights
from mapf_gym.planners.lns_state import LNSState, improved
from mapf_gym.planners.models import MAPFModel
from mapf_gym.planners.objective import Objective, objective_tracker, resolve_objective
from mapf_gym.planners.registry import register
from mapf_gym.planners.search import FOUND, SingleAgentSolver


@register("lns")
class LNS(Planner):
    """Anytime MAPF-LNS (see the module docstring).

    Args:
        neighbourhood_size: robots replanned per iteration (default 8, as in the paper).
        heuristics: destroy heuristics to use, a subset of ``("random", "agent",
            "intersection")``.
        adaptive: ALNS roulette over ``heuristics``; ``False`` draws them uniformly.
        reaction: ALNS reaction factor in (0, 1].
        decay: ALNS weight decay per non-improving iteration, in [0, 1).
        max_iterations: stop after this many destroy-and-repair iterations (``None``: run
            until the time limit or the lower bound).
        expansion_limit: node budget of each single-robot search of the initial plan; a
            search over budget counts as a failure (``None``: unlimited).
        repair_expansion_limit: node budget of each single-robot search of a repair (over
            budget: the iteration is rejected; ``None``: unlimited). The few repairs that
            need more are mostly rejected anyway; on warehouse-10-20-10-2-1 with 400 robots
            30 000 gives 30% more iterations per second and a lower SoC at 10, 30 and 60 s
            than 200 000, while 10 000 stalls (SoC 35042 at 60 s against 34670). Raise it
            for maps much larger than 30 000 cells.
        objective: what the search minimises: ``"soc"`` (default) or a cost of whole plans
            (a callable ``(plan, instance) -> float`` or an object with ``predict(plan,
            instance)``; see :mod:`~mapf_gym.planners.objective`). With a plan cost the
            repairs are not bounded by the old cost and every repaired plan is evaluated;
            it is kept when its cost did not increase, and there is no lower-bound stop.
            An objective with ``tracker(instance)`` (``TrackedCost``) is evaluated
            incrementally, from the changed robots' paths only.
        soc_slack: with a plan-cost objective, bound each repair by the neighbourhood's old
            sum of costs plus this much per replanned robot (timesteps, or seconds on the
            kinodynamic model), as the sum-of-costs search is bounded by the old cost;
            ``None`` (default): unbounded repairs.
        lexicographic: with a plan-cost objective, minimise the sum of costs first and the
            objective among plans of equal sum of costs: repairs are bounded by the old sum
            of costs (as ``soc_slack=0``), a repair that lowers it is kept without evaluating
            the objective (the tracker is told its paths when the objective is next needed),
            and a repair of equal sum of costs is evaluated and kept when the objective did
            not increase. Needs an objective other than ``"soc"`` and ``soc_slack`` ``None``
            or 0.
        lex_stall: with ``lexicographic``, switch to the objective alone once the sum of
            costs has stalled: after this many sweeps in a row without a lower sum of costs
            (one sweep: ``ceil(robots / neighbourhood_size)`` iterations). From then on the
            repairs stay bounded by the old sum of costs (as ``soc_slack=0``) and a repair is
            kept when the objective did not increase; ``stats["switched_at"]`` is the
            iteration of the switch. ``None`` (default): lexicographic to the end.
    """

    anytime = True

    def __init__(
        self,
        neighbourhood_size: int = 8,
        heuristics: Sequence[str] = HEURISTICS,
        adaptive: bool = True,
        reaction: float = 0.01,
        decay: float = 0.01,
        max_iterations: int | None = None,
        expansion_limit: int | None = 200_000,
        repair_expansion_limit: int | None = 30_000,
        objective: Objective = "soc",
        soc_slack: float | None = None,
        lexicographic: bool = False,
        lex_stall: float | None = None,
    ):
        if neighbourhood_size < 2:
            raise ConfigError(f"neighbourhood_size must be >= 2, got {neighbourhood_size}")
        bad = [h for h in heuristics if h not in HEURISTICS]
        if bad or not heuristics:
            raise ConfigError(f"unknown LNS heuristics {bad}; choose from {HEURISTICS}")
        if max_iterations is not None and max_iterations < 0:
            raise ConfigError(f"max_iterations must be >= 0, got {max_iterations}")
        for key, limit in (("", expansion_limit), ("repair_", repair_expansion_limit)):
            if limit is not None and limit < 1:
                raise ConfigError(f"{key}expansion_limit must be >= 1, got {limit}")
        AdaptiveWeights(1, reaction, decay)  # validates the factors
        self.neighbourhood_size = int(neighbourhood_size)
        self.heuristics = tuple(heuristics)
        self.adaptive = bool(adaptive)
        self.reaction = float(reaction)
        self.decay = float(decay)
        self.max_iterations = max_iterations
        self.expansion_limit = expansion_limit
        self.repair_expansion_limit = repair_expansion_limit
        if soc_slack is not None and not soc_slack >= 0:
            raise ConfigError(f"soc_slack must be >= 0 or None, got {soc_slack}")
        if lexicographic and (objective == "soc" or soc_slack not in (None, 0)):
            raise ConfigError(
                "lexicographic needs an objective other than 'soc' and soc_slack None or 0, "
                f"got objective={objective!r}, soc_slack={soc_slack!r}"
            )
        if lex_stall is not None and not (
            lexicographic and is_finite_number(lex_stall) and lex_stall > 0
        ):
            raise ConfigError(
                f"lex_stall needs lexicographic=True and a finite number > 0, got {lex_stall!r}"
            )
        self.lexicographic = bool(lexicographic)
        self.lex_stall = None if lex_stall is None else float(lex_stall)
        self.objective = objective
        self.soc_slack = None if soc_slack is None else float(soc_slack)
        self._cost = resolve_objective(objective)

    def warm_up(self) -> None:
        """Load the objective's compiled kernels, when it has a ``warm_up()``, off the clock."""
        warm = getattr(self.objective, "warm_up", None)
        if callable(warm):
            warm()

    # ------------------------------------------------------------------ run
    def run_iter(
        self, instance: Instance, model: MAPFModel, timer: Timer, seed: int
    ) -> Iterator[PlanResult]:
        """Yield the initial plan and every improvement; return the best at the end."""
        n = instance.num_robots
        rng = np.random.default_rng(seed)
        solver, early = self.prepare(instance, model, timer, seed)
        if early is not None:
            return early
        tracker = None if self._cost is None else objective_tracker(self.objective, instance)
        state = LNSState(self, instance, model, solver, timer, seed, self._cost, tracker)
        paths, tries = self._initial(solver, n, timer, rng)
        state.counts["initial_tries"] = tries
        if paths is None:
            final = "timeout" if timer.expired() else "failed"
            return self.result(final, timer, model, seed, stats=state.stats())
        state.start(paths)
        yield state.result()
        weights = AdaptiveWeights(len(self.heuristics), self.reaction, self.decay)
        while not timer.expired() and not state.at_lower_bound():
            if self.max_iterations is not None and state.iterations >= self.max_iterations:
                break
            state.check_stall()
            pick = weights.choose(rng) if self.adaptive else int(rng.integers(len(weights.weights)))
            before = state.value
            size = state.iterate(self.heuristics[pick], rng)
            gain = before - state.value if improved(before, state.value) else 0.0
            weights.update(pick, gain, max(size, 1))
            if gain > 0 or state.tie_improved:
                yield state.result()
        state.weights = weights.weights.tolist()
        return state.result()

    def _initial(
        self, solver: SingleAgentSolver, n: int, timer: Timer, rng: np.random.Generator
    ) -> tuple[list[Any] | None, int]:
        """PP from a random order; robots that find no path move to the front and PP reruns.

        A failed robot is skipped (the rest are still planned, so one run finds every robot
        that fails in this order). Each single-robot search gets ``expansion_limit``
        expansions, so a robot walled in by parked robots fails fast instead of proving it
        over the whole space-time graph; the budget doubles on each rerun, so robots that only
        need a longer search (large rotation or kinodynamic state spaces) get it after a few
        reruns (warehouse-10-20-10-2-1, 200 robots, rotation, shared machine:
        7 tries and 12.4 s to the first plan with a fixed budget, 3 tries and 7.8 s).
        """
        order = rng.permutation(n).tolist()
        tries = 0
        while not timer.expired():
            tries += 1
            table = solver.new_table()
            paths: list[Any] = [None] * n
            failed = []
            limit = None if self.expansion_limit is None else self.expansion_limit << (tries - 1)
            for agent in order:
                out = solver.plan(agent, table, deadline=timer.deadline, max_expansions=limit)
                if out.status != FOUND:
                    if timer.expired():
                        return None, tries
                    failed.append(agent)
                    continue
                paths[agent] = out.path
                table.reserve(out.path)
            if not failed:
                return paths, tries
            skipped = set(failed)
            order = failed + [a for a in order if a not in skipped]
        return None, tries
