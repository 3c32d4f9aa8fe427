"""The planner protocol: :class:`Planner` (what every planner implements) and :class:`PlanResult`.

A planner is called as ``planner.solve(instance, model="standard", k=0, time_limit=60.0,
seed=0)`` and returns a :class:`PlanResult`. Anytime planners also offer
``iter_solutions(...)``, which yields a :class:`PlanResult` for each improving plan (with
``elapsed``, seconds since the start); non-anytime planners yield their one solution.

To write a planner, subclass :class:`Planner`, set ``name`` (and ``anytime``), and implement
:meth:`Planner.run` (one result) or, for an anytime planner, :meth:`Planner.run_iter` (yield
each improvement; the last yielded/returned is the result). Register it with
:func:`mapf_gym.planners.register` to make it available by name::

    @register("my-planner")
    class MyPlanner(Planner):
        def run(self, instance, model, timer, seed):
            ...
            return self.result("solved", timer, model, seed, paths=paths, instance=instance)

:meth:`Planner.prepare` is the shared prologue: it builds the model's single-agent solver (on
grid models with the planner's :attr:`Planner.low_level`: space-time A*, SIPP or ``"auto"``)
and returns the early result (``infeasible`` / ``timeout``) when some goal cannot be reached.
"""

from __future__ import annotations

import math
import time
from abc import ABC
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

from mapf_gym.errors import ConfigError
from mapf_gym.maps.instance import Instance
from mapf_gym.plan.types import Plan
from mapf_gym.planners.grid_sipp import check_low_level
from mapf_gym.planners.models import MAPFModel, resolve_model
from mapf_gym.planners.search import GridSolver, SingleAgentSolver
from mapf_gym.seeding import check_seed

#: ``solved``: a plan was found. ``timeout``: the time limit ran out first. ``infeasible``:
#: proven that no plan exists (e.g. a goal unreachable from its start). ``failed``: an
#: incomplete planner (e.g. PP with one priority order) gave up without a plan and without a
#: proof (more time or another seed may succeed).
STATUSES = ("solved", "timeout", "infeasible", "failed")


@dataclass
class PlanResult:
    """The outcome of one planner run (or one anytime improvement).

    Attributes:
        plan: the plan, or ``None`` when not solved.
        status: one of :data:`STATUSES`.
        runtime: wall-clock seconds of the run (up to this result for anytime improvements).
        soc: sum of costs (timesteps, or seconds for continuous plans); ``None`` if no plan.
        makespan: largest per-robot cost; ``None`` if no plan.
        stats: search statistics (``expanded``, ``low_level_calls``, ``high_level_nodes``...).
        planner: planner name.
        model: model name.
        k: robustness the plan satisfies.
        seed: the seed used.
        elapsed: seconds since the start when this plan was found (anytime improvements).
    """

    plan: Plan | None
    status: str
    runtime: float
    soc: float | None = None
    makespan: float | None = None
    stats: dict[str, Any] = field(default_factory=dict)
    planner: str = ""
    model: str = ""
    k: float = 0
    seed: int = 0
    elapsed: float | None = None

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise ConfigError(f"unknown status {self.status!r}; expected one of {STATUSES}")
        if self.plan is not None and self.soc is None:
            self.soc, self.makespan = self.plan.soc, self.plan.makespan

    @property
    def solved(self) -> bool:
        """Whether a plan was found."""
        return self.plan is not None and self.status == "solved"

    def to_dict(self) -> dict[str, Any]:
        """Flat JSON-ready dict: the fields (without the plan) plus every statistic."""
        out: dict[str, Any] = {
            "status": self.status,
            "soc": self.soc,
            "makespan": self.makespan,
            "runtime": self.runtime,
            "planner": self.planner,
            "model": self.model,
            "k": self.k,
            "seed": self.seed,
            "elapsed": self.elapsed,
        }
        for key, value in self.stats.items():
            out[key if key not in out else f"stat_{key}"] = value
        return out


class Timer:
    """Wall clock of one run: ``deadline`` is a ``time.perf_counter()`` time (seconds)."""

    def __init__(self, time_limit: float):
        self.start = time.perf_counter()
        self.time_limit = float(time_limit)
        self.deadline = self.start + self.time_limit

    def elapsed(self) -> float:
        """Seconds since the start."""
        return time.perf_counter() - self.start

    def remaining(self) -> float:
        """Seconds left (may be negative)."""
        return self.deadline - time.perf_counter()

    def expired(self) -> bool:
        """Whether the time limit has passed."""
        return time.perf_counter() >= self.deadline


class Planner(ABC):  # noqa: B024 - hooks have defaults; subclasses override one
    """Base class of every planner (built-in or user-written).

    Class attributes:
        name: registry name (set by :func:`~mapf_gym.planners.register` if empty).
        anytime: whether :meth:`iter_solutions` yields successive improvements.
    """

    name: ClassVar[str] = ""
    anytime: ClassVar[bool] = False
    #: Grid low level (:data:`~mapf_gym.planners.grid_sipp.LOW_LEVELS`) that :meth:`prepare`
    #: sets on grid solvers; planners taking a ``low_level`` option set it per instance.
    low_level: str = "auto"

    # ---------------------------------------------------------------- public
    def solve(
        self,
        instance: Instance,
        *,
        model: str | MAPFModel = "standard",
        k: float = 0,
        time_limit: float = 60.0,
        seed: int = 0,
        callback: Callable[[PlanResult], None] | None = None,
    ) -> PlanResult:
        """Plan for ``instance``.

        Args:
            instance: the instance.
            model: a model name (``"standard"``, ``"rotation"``, ``"kinodynamic"``) or a
                :class:`MAPFModel` object.
            k: robustness, used when ``model`` is a name.
            time_limit: wall-clock seconds (> 0).
            seed: seed of every random choice (same seed, same plan).
            callback: called with each improving result of an anytime planner (e.g. to
                print progress); ignored by other planners.

        Returns:
            The final :class:`PlanResult` (for anytime planners: the best plan found).
        """
        model_obj, timer = self._setup(model, k, time_limit, seed)
        if type(self).run_iter is Planner.run_iter:
            return self.run(instance, model_obj, timer, int(seed))
        last = None
        gen = self.run_iter(instance, model_obj, timer, int(seed))
        while True:
            try:
                last = next(gen)
            except StopIteration as stop:
                final = stop.value if stop.value is not None else last
                break
            if callback is not None and last.solved:
                callback(last)
        if final is None:
            raise RuntimeError(f"planner {self.name!r} returned no result")
        return final

    def iter_solutions(
        self,
        instance: Instance,
        *,
        model: str | MAPFModel = "standard",
        k: float = 0,
        time_limit: float = 60.0,
        seed: int = 0,
    ) -> Iterator[PlanResult]:
        """Yield each improving solution (non-anytime planners: their one solution, if any).

        Every yielded result has a plan, ``status == "solved"`` and ``elapsed`` set.
        """
        if type(self).run_iter is Planner.run_iter:
            result = self.solve(instance, model=model, k=k, time_limit=time_limit, seed=seed)
            if result.solved:
                result.elapsed = result.runtime
                yield result
            return
        model_obj, timer = self._setup(model, k, time_limit, seed)
        for result in self.run_iter(instance, model_obj, timer, int(seed)):
            if result.solved:
                yield result

    # ------------------------------------------------------------- to implement
    def prepare(
        self, instance: Instance, model: MAPFModel, timer: Timer, seed: int
    ) -> tuple[SingleAgentSolver, PlanResult | None]:
        """The model's single-agent solver, and the early result when some goal is unreachable.

        The shared prologue of every planner: the early result has status ``infeasible`` (the
        robot in ``stats["unreachable_robot"]``), or ``timeout`` when the time limit expired
        before every robot was checked; ``None`` means every goal is reachable alone.
        """
        solver = model.solver(instance)
        if isinstance(solver, GridSolver):
            solver.low_level = check_low_level(self.low_level)
        elif self.low_level != "auto":
            raise ConfigError(
                f"low_level {self.low_level!r} needs a grid model, not {model.name!r}"
            )
        for i in range(instance.num_robots):
            if i % 16 == 0 and timer.expired():
                return solver, self.result("timeout", timer, model, seed, stats=solver.stats())
            if not math.isfinite(solver.shortest_cost(i)):
                stats = {**solver.stats(), "unreachable_robot": i}
                return solver, self.result("infeasible", timer, model, seed, stats=stats)
        return solver, None

    def run(self, instance: Instance, model: MAPFModel, timer: Timer, seed: int) -> PlanResult:
        """Compute one result (implement this, or :meth:`run_iter` for anytime planners)."""
        raise NotImplementedError(f"{type(self).__name__} implements neither run nor run_iter")

    def run_iter(
        self, instance: Instance, model: MAPFModel, timer: Timer, seed: int
    ) -> Iterator[PlanResult]:
        """Yield each improving result; the generator's return value is the final result."""
        raise NotImplementedError
        yield  # pragma: no cover

    def warm_up(self) -> None:
        """Load this planner's own compiled kernels (called before its clock starts)."""
        return None

    # ----------------------------------------------------------------- helpers
    def _setup(
        self, model: str | MAPFModel, k: float, time_limit: float, seed: int
    ) -> tuple[MAPFModel, Timer]:
        try:  # at most 1e9 s: a longer limit overflows the searches' expansion budgets
            finite = math.isfinite(time_limit) and 0 < time_limit <= 1e9
        except TypeError:
            finite = False
        if not finite:
            raise ConfigError(
                f"time_limit must be a finite number of seconds > 0 and <= 1e9, got {time_limit!r}"
            )
        check_seed(seed, generator=False)
        model_obj = resolve_model(model, k)
        model_obj.warm_up()  # one-time kernel loading is not charged to the time limit
        self.warm_up()
        return model_obj, Timer(time_limit)

    def result(
        self,
        status: str,
        timer: Timer,
        model: MAPFModel,
        seed: int,
        *,
        paths: Sequence[Any] | None = None,
        instance: Instance | None = None,
        stats: dict[str, Any] | None = None,
        elapsed: float | None = None,
    ) -> PlanResult:
        """Build a :class:`PlanResult`, converting the solver's ``paths`` into a plan."""
        runtime = timer.elapsed()
        plan = None
        if paths is not None:
            if instance is None:
                raise ValueError("instance is needed to convert paths into a plan")
            meta = {"planner": self.name, "seed": seed, "k": model.k, "runtime": runtime}
            plan = model.to_plan(paths, instance, meta)
        return PlanResult(
            plan, status, runtime, stats=dict(stats or {}), planner=self.name,
            model=model.name, k=model.k, seed=seed, elapsed=elapsed,
        )  # fmt: skip
