"""MAPF models: what a robot can do per step, how paths conflict, and how plans look.

A :class:`MAPFModel` is the one thing a high-level planner (PP, PBS, CBS, LNS, or a user's)
needs to know about the robots. It provides:

* :meth:`MAPFModel.solver` - the single-agent low level for an instance (a
  :class:`~mapf_gym.planners.search.SingleAgentSolver` with ``new_table()``, ``plan()``,
  ``shortest_cost()``);
* :meth:`MAPFModel.find_conflicts` / :meth:`MAPFModel.conflicting_agents` - conflicts between
  the solver's paths;
* :meth:`MAPFModel.to_plan` - conversion of the solver's paths into a :class:`Plan` with the
  right headings/times and model name.

Grid models (:class:`StandardModel`, :class:`RotationModel`) use the shared numba space-time
A* of :mod:`mapf_gym.planners.search` with :class:`~mapf_gym.planners.constraints.GridPath`
paths. Other models (the kinodynamic one) subclass :class:`MAPFModel` and register a factory
with :func:`register_model`; :func:`get_model` builds any model by name.
"""

from __future__ import annotations

import itertools
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.maps.grid import GridMap
from mapf_gym.maps.instance import Instance
from mapf_gym.plan.types import Plan, RobotPath
from mapf_gym.planners.conflict_index import ConflictIndex
from mapf_gym.planners.conflicts import Conflict, conflict_pairs, find_conflicts
from mapf_gym.planners.registry import Registry
from mapf_gym.planners.search import GridSolver, SingleAgentSolver
from mapf_gym.planners.stop import check_deadline
from mapf_gym.robot import RobotModel


class MAPFModel(ABC):
    """A MAPF model (abstract). Subclasses set :attr:`name` and implement the methods below.

    Attributes:
        name: the plan model name (``"standard"``, ``"rotation"``, ``"kinodynamic"``).
        k: robustness (timesteps for grid models, seconds for continuous ones).
    """

    name: str = ""
    k: float = 0

    @abstractmethod
    def solver(self, instance: Instance) -> SingleAgentSolver:
        """The single-agent low level of this model for ``instance``."""

    @abstractmethod
    def find_conflicts(self, paths: Sequence[Any], first_only: bool = False) -> list[Any]:
        """Conflicts between the solver's paths (robot ``i`` = ``paths[i]``), earliest first."""

    @abstractmethod
    def to_robot_path(self, path: Any, instance: Instance, agent: int) -> RobotPath:
        """Convert one solver path into a :class:`RobotPath`."""

    def conflict_index(self, instance: Instance) -> Any:
        """An index of current paths answering "whom does robot i conflict with".

        The object offers ``update(agent, path)``, ``sync(paths)`` (update every row whose
        path object changed) and
        ``conflicting(agent, candidates=None, deadline=None) -> (robots, times)`` (int
        arrays: conflicting robots and each pair's earliest conflict time; raises
        :class:`~mapf_gym.errors.PlannerTimeoutError` once ``time.perf_counter()`` passes
        ``deadline``). The default
        checks pairs with :meth:`find_conflicts` (whose conflicts must have ``a``, ``b`` and
        ``time``); grid models return a vectorised :class:`ConflictIndex`.
        """
        return PairwiseConflictIndex(self, instance.num_robots)

    def warm_up(self) -> None:
        """Load compiled kernels once per process (called before a planner's clock starts)."""
        return None

    def conflict_pairs(self, paths: Sequence[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Conflicting pairs ``(a, b, time)`` (arrays, ``a < b``, earliest time per pair)."""
        best: dict[tuple[int, int], float] = {}
        for c in self.find_conflicts(paths):
            pair = (min(c.a, c.b), max(c.a, c.b))
            best[pair] = min(best.get(pair, c.time), c.time)
        pairs = sorted(best)
        return (np.array([p[0] for p in pairs], dtype=np.int64),
                np.array([p[1] for p in pairs], dtype=np.int64),
                np.array([best[p] for p in pairs]))  # fmt: skip

    def conflicting_agents(
        self, paths: Sequence[Any], agent: int, candidates: Sequence[int] | None = None
    ) -> np.ndarray:
        """Robots (among ``candidates``, default all) whose paths conflict with ``agent``'s.

        The default calls :meth:`find_conflicts` pairwise; models override it with an index.
        """
        others = range(len(paths)) if candidates is None else candidates
        hits = [
            j for j in others
            if j != agent and self.find_conflicts([paths[agent], paths[j]], first_only=True)
        ]  # fmt: skip
        return np.asarray(hits, dtype=np.int64)

    def to_plan(
        self, paths: Sequence[Any], instance: Instance, metadata: dict | None = None
    ) -> Plan:
        """The :class:`Plan` made of the solver's paths (robot ``i`` = ``paths[i]``)."""
        robot_paths = tuple(self.to_robot_path(p, instance, i) for i, p in enumerate(paths))
        return Plan(robot_paths, model=self.name, metadata=dict(metadata or {}))

    def __repr__(self) -> str:
        return f"{type(self).__name__}(k={self.k})"


class PairwiseConflictIndex:
    """Generic conflict index over any model's paths (pairwise :meth:`find_conflicts`)."""

    def __init__(self, model: MAPFModel, num_agents: int):
        self.model = model
        self.paths: list[Any] = [None] * num_agents

    def update(self, agent: int, path: Any) -> None:
        """Store robot ``agent``'s path."""
        self.paths[agent] = path

    def sync(self, paths: Sequence[Any]) -> None:
        """Store every path."""
        self.paths = list(paths)

    def conflicting(
        self, agent: int, candidates: Sequence[int] | None = None, deadline: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Robots whose paths conflict with ``agent``'s and each earliest conflict time.

        Raises:
            PlannerTimeoutError: ``time.perf_counter()`` passed ``deadline`` (s) meanwhile.
        """
        others = range(len(self.paths)) if candidates is None else candidates
        robots, times = [], []
        for j in sorted(int(j) for j in others):
            check_deadline(deadline)
            if j == agent or self.paths[j] is None:
                continue
            found = self.model.find_conflicts([self.paths[agent], self.paths[j]], True)
            if found:
                robots.append(j)
                times.append(found[0].time)
        return np.asarray(robots, dtype=np.int64), np.asarray(times)


class GridModel(MAPFModel):
    """Common base of the unit-time grid models (shared low level, cell conflicts).

    Args:
        k: k-robustness in timesteps (integer >= 0): no two robots in one cell within ``k``
            timesteps of each other. Swaps are always forbidden.
    """

    headings = 1

    def __init__(self, k: int = 0):
        if int(k) != k or k < 0:
            raise ConfigError(f"k must be an integer >= 0 for the {self.name} model, got {k}")
        self.k = int(k)

    def solver(self, instance: Instance) -> GridSolver:
        """A :class:`GridSolver` (numba space-time A*) for ``instance``."""
        return GridSolver(instance, k=self.k, headings=self.headings)

    def warm_up(self) -> None:
        """Run every numba kernel once on a tiny instance (loads them from numba's cache).

        No process-wide "already warm" flag: numba keeps loaded kernels itself, so a repeat
        call only replans the 3-cell instance (well under a millisecond).
        """
        grid = GridMap.from_ascii("...")
        inst = Instance(grid, [[0, 0], [2, 0]], [[2, 0], [0, 0]])
        for headings, low_level in itertools.product((1, 4), ("astar", "sipp")):
            solver = GridSolver(inst, k=0, headings=headings, low_level=low_level)
            table = solver.new_table()
            path = solver.plan(0, table).path
            table.reserve(path)
            table.soft_reserve(path)
            solver.plan(1, table)
            index = ConflictIndex(2, 0, np.array([2, 0]))
            index.update(0, path)
            index.conflicting(0)
            find_conflicts([path.cells, path.cells[::-1].copy()])

    def find_conflicts(self, paths: Sequence[Any], first_only: bool = False) -> list[Conflict]:
        """Vertex / k-robust / target / edge conflicts between :class:`GridPath` objects."""
        return find_conflicts([p.cells for p in paths], self.k, first_only=first_only)

    def conflict_pairs(self, paths: Sequence[Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Conflicting pairs ``(a, b, time)`` of :class:`GridPath` objects (vectorised)."""
        return conflict_pairs([p.cells for p in paths], self.k)

    def conflict_index(self, instance: Instance) -> ConflictIndex:
        """A :class:`ConflictIndex` over the instance's robots for per-robot queries."""
        w = instance.grid.width
        goals = instance.goals[:, 1] * w + instance.goals[:, 0]
        return ConflictIndex(instance.num_robots, self.k, goals)

    def conflicting_agents(
        self, paths: Sequence[Any], agent: int, candidates: Sequence[int] | None = None
    ) -> np.ndarray:
        """Robots whose paths conflict with ``paths[agent]`` (vectorised over robots)."""
        goals = np.array([p.cells[-1] for p in paths], dtype=np.int64)
        index = ConflictIndex(len(paths), self.k, goals)
        index.sync(paths)
        cand = None if candidates is None else np.asarray(candidates, np.int64)
        return index.conflicting(agent, cand)[0]

    def to_robot_path(self, path: Any, instance: Instance, agent: int) -> RobotPath:
        """Cells (and headings for rotation) at times ``0..arrival``."""
        w = instance.grid.width
        cells = np.asarray(path.cells, dtype=np.int64)
        xy = np.stack([cells % w, cells // w], axis=1)
        headings = None
        if self.headings == 4:
            headings = np.asarray(path.states, dtype=np.int64) % 4
        return RobotPath(xy, np.arange(len(cells), dtype=np.float64), headings)


class StandardModel(GridModel):
    """Standard MAPF: wait or move to a 4-neighbour, one timestep each; vertex + swap conflicts.

    >>> StandardModel(k=1)
    StandardModel(k=1)
    """

    name = "standard"
    headings = 1


class RotationModel(GridModel):
    """Rotation MAPF: state (cell, heading); forward, turn left/right or wait, one timestep each.

    Robots start facing ``instance.start_heading(i)`` (north when the instance does not fix
    headings) and may finish with any heading; conflicts are on cells as in the standard model.
    """

    name = "rotation"
    headings = 4


#: The model registry (same scheme as the planner registry): ``factory(k=..., robot=...)``.
MODELS = Registry("MAPF model", lazy={"kinodynamic": "mapf_gym.planners.kinodynamic"})
MODELS.register("standard", lambda k=0, robot=None: StandardModel(k))
MODELS.register("rotation", lambda k=0, robot=None: RotationModel(k))


def register_model(name: str, factory: Callable[..., MAPFModel] | None = None) -> Any:
    """Make :func:`get_model` build ``name`` with ``factory(k=..., robot=...)``.

    Without ``factory``, returns a decorator (as :func:`~mapf_gym.planners.register` does).
    """
    return MODELS.register(name, factory)


def available_models() -> list[str]:
    """Names :func:`get_model` accepts, sorted."""
    return MODELS.names()


def get_model(name: str, k: float = 0, robot: RobotModel | None = None) -> MAPFModel:
    """Build a model by name.

    Args:
        name: ``"standard"``, ``"rotation"``, ``"kinodynamic"`` or a registered name.
        k: robustness (timesteps for grid models).
        robot: a :class:`~mapf_gym.robot.RobotModel` (kinodynamic only; default robot if None).

    Raises:
        ConfigError: for an unknown name or a model whose module is not available.

    >>> get_model("rotation", k=2)
    RotationModel(k=2)
    """
    return MODELS.factory(name)(k=k, robot=robot)


def resolve_model(model: str | MAPFModel, k: float = 0) -> MAPFModel:
    """A model object from a name (with ``k``) or the model object itself (``k`` ignored)."""
    if isinstance(model, MAPFModel):
        return model
    if isinstance(model, str):
        return get_model(model, k=k)
    raise ConfigError(f"model must be a name or a MAPFModel, got {type(model).__name__}")
