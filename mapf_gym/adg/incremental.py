"""ADG features of a plan kept up to date while robots' paths change (for planner objectives).

An anytime planner that minimises predicted execution time changes a few robots' paths per
iteration and needs the ADG features of the whole plan after each change. Building the ADG
again (:func:`~mapf_gym.adg.build_adg` plus :meth:`~mapf_gym.adg.ADG.features`) costs about
60 ms for 200 robots on warehouse-10-20-10-2-1; :class:`IncrementalFeatures` converts only the
changed robots' paths into actions and counts the features that studies regress on from the
cached action arrays of all robots:

* per robot (cached): ``soc``, ``actions``, ``moves``, ``rotations``, ``waits``,
  ``type1_edges``;
* over all robots (one compiled kernel over the cached actions, departures bucketed by
  location): ``type2_edges_dense`` (the pairs of the full rule), ``conflict_pairs`` and
  ``critical_path_mean`` (each robot's heaviest chain of nominal action durations through
  the dependencies: the AET if every action took its nominal time), with
  ``nominal_time_mean`` and ``dependency_delay_mean``;
* ``robots`` and ``makespan``.

``features(names)`` computes only what it is asked for: without ``type2_edges_dense`` and
``conflict_pairs`` (an objective on ``critical_path_mean``, as the predictor's tracker of a
critical-path model asks) it skips the pair scan, and computes the chains again only from the
earliest planned time at which some robot's actions differ from those of the last evaluated
plan (the finishes of the earlier actions cannot depend on a later action, and are reused);
each rank is resolved depth first, one visit per action.

The values equal those of ``build_adg(plan, instance).features()`` for the same plan (the
tests compare them, also over the repairs of an LNS run). The sparse ``type2_edges`` and
the other critical-path features (``critical_path``, ``critical_path_actions``) need the
built graph and are not tracked.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping

import numpy as np

from mapf_gym.adg.actions import num_locations, plan_actions
from mapf_gym.adg.build import time_ranks
from mapf_gym.adg.features import FEATURES, nominal_durations
from mapf_gym.errors import ADGCycleError, ConfigError
from mapf_gym.maps.instance import Instance
from mapf_gym.plan.types import Plan, RobotPath
from mapf_gym.robot import RobotModel

#: Features of ``ADG.features()`` that need the built graph (not tracked).
UNTRACKED = ("type2_edges", "dependent_robots", "shared_locations", "critical_path",
             "critical_path_actions")  # fmt: skip
#: The features :meth:`IncrementalFeatures.features` returns (keys of ``ADG.features()``).
TRACKED_FEATURES = tuple(f for f in FEATURES if f not in UNTRACKED)
# per-robot sums, in the order of IncrementalFeatures._sums' columns
_SUMS = ("soc", "actions", "moves", "rotations", "waits", "nominal")
_CYCLE = "the plan's dependencies have a cycle (critical path unbounded)"


class IncrementalFeatures:
    """The :data:`TRACKED_FEATURES` of a plan whose robots' paths are set one group at a time.

    Args:
        instance: the instance the plan solves.
        split_moves: split moves at edge midpoints, as :func:`~mapf_gym.adg.build_adg` does
            by default.
        robot_model: physical parameters of the nominal action durations (default
            ``RobotModel()``, as ``ADG.features()``).

    >>> from mapf_gym.maps import GridMap, Instance
    >>> from mapf_gym.plan import Plan
    >>> inst = Instance(GridMap.from_ascii("..."), [(0, 0), (1, 0)], [(1, 0), (2, 0)], [1, 1])
    >>> plan = Plan.from_cell_paths([[(0, 0), (1, 0)], [(1, 0), (2, 0)]])
    >>> tracked = IncrementalFeatures(inst)
    >>> tracked.set_paths(dict(enumerate(plan.paths)))
    >>> tracked.features()["type2_edges_dense"], tracked.features()["conflict_pairs"]
    (1, 1)
    """

    def __init__(
        self, instance: Instance, split_moves: bool = True, robot_model: RobotModel | None = None
    ):
        self.instance = instance
        self.split_moves = bool(split_moves)
        self.robot_model = robot_model or RobotModel()
        n = instance.num_robots
        # per robot: start and end locations, planned times, nominal durations of its actions
        self._loc: list[tuple[np.ndarray, ...] | None] = [None] * n
        self._sums = np.zeros((n, len(_SUMS)), dtype=np.float64)
        self._missing = set(range(n))
        # per robot: (path, arrays, sums) of its current and of its previous path, so that
        # setting the previous path again (a planner undoing a rejected change) is free
        self._now: dict[int, tuple] = {}
        self._before: dict[int, tuple] = {}
        # the last evaluated plan: each robot's arrays, every action's chain finish (s),
        # robot offsets; the next evaluation computes the chains only from the first time
        # any robot's actions differ from these
        self._eval: tuple[list, np.ndarray, np.ndarray] | None = None
        #: chain evaluations without the pair scan, the actions in them, and how many of
        #: those actions' finishes were reused from the previous evaluation
        self.stats = {"chain_evaluations": 0, "actions": 0, "reused_actions": 0}

    def set_paths(self, paths: Mapping[int, RobotPath]) -> None:
        """Set (or replace) the paths of some robots, given as ``{robot: RobotPath}``.

        Raises:
            ConfigError: for a robot index outside the instance.
            InvalidPlanError: a path does not start at its robot's start, jumps, or goes back
                in time (as :func:`~mapf_gym.adg.actions.plan_actions`).
        """
        robots = sorted(paths)
        if not robots:
            return
        n = self.instance.num_robots
        if robots[0] < 0 or robots[-1] >= n:
            raise ConfigError(f"robot index out of range 0..{n - 1}: {robots}")
        known = [r for r in robots if r in self._before and self._before[r][0] is paths[r]]
        for r in known:
            self._store(r, *self._before[r])
        new = [r for r in robots if r not in known]
        if not new:
            return
        for r, arrays, sums in self._convert(paths, new):
            self._store(r, paths[r], arrays, sums)

    def _convert(self, paths: Mapping[int, RobotPath], robots: list[int]) -> list[tuple]:
        """``(robot, arrays, sums)`` of the given robots' paths (compiled conversion).

        Input the compiled conversion does not take (a path off the map, jumping, going back
        in time, not at its start) goes to :func:`~mapf_gym.adg.actions.plan_actions`,
        which raises the error naming it.
        """
        from mapf_gym.adg.incremental_kernels import path_actions

        inst, model = self.instance, self.robot_model
        ps = [paths[r] for r in robots]
        lengths = np.array([len(p.times) for p in ps], dtype=np.int64)
        firsts = np.zeros(len(ps), dtype=np.int64)
        np.cumsum(lengths[:-1], out=firsts[1:])
        cells = np.concatenate([p.cells for p in ps]).astype(np.int64, copy=False)
        heads = np.full(len(cells), -1, dtype=np.int64)
        for k, (r, p) in enumerate(zip(robots, ps, strict=True)):
            part = slice(firsts[k], firsts[k] + lengths[k])
            heads[part.start] = inst.start_heading(r)
            if p.headings is not None:
                heads[part] = p.headings
        times = np.concatenate([p.times for p in ps]).astype(np.float64, copy=False)
        grid = inst.grid
        ok, off, *acts, costs, moves, turns, waits = path_actions(
            np.ascontiguousarray(cells[:, 0]), np.ascontiguousarray(cells[:, 1]), times,
            heads, firsts, lengths, inst.starts[robots].astype(np.int64), grid.width,
            grid.height, float(grid.cell_size), self.split_moves,
            model.quarter_turns_time(1), model.max_speed,
        )  # fmt: skip
        if not ok:
            return self._convert_checked(paths, robots)
        out = []
        for k, r in enumerate(robots):
            part = slice(int(off[k]), int(off[k + 1]))
            arrays = tuple(x[part] for x in acts)
            sums = (costs[k], len(arrays[0]), moves[k], turns[k], waits[k], arrays[3].sum())
            out.append((r, arrays, sums))
        return out

    def _convert_checked(self, paths: Mapping[int, RobotPath], robots: list[int]) -> list:
        """As :meth:`_convert`, by :func:`~mapf_gym.adg.actions.plan_actions` (its checks)."""
        inst = self.instance
        hd = None if inst.start_headings is None else inst.start_headings[robots]
        sub = Instance(inst.grid, inst.starts[robots], inst.goals[robots], hd, inst.name)
        acts = plan_actions(Plan(tuple(paths[r] for r in robots)), sub, self.split_moves, robots)
        turns = np.abs(acts.quarter_turns)
        dur = nominal_durations(acts, self.robot_model)
        out = []
        for k, r in enumerate(robots):
            part = slice(int(acts.offsets[k]), int(acts.offsets[k + 1]))
            arrays = (acts.start_loc[part], acts.end_loc[part], acts.planned_time[part],
                      dur[part])  # fmt: skip
            sums = (acts.costs[k], len(arrays[0]), acts.moves[k], turns[part].sum(),
                    acts.wait_time[k], dur[part].sum())  # fmt: skip
            out.append((r, arrays, sums))
        return out

    def _store(self, r: int, path: RobotPath, arrays: tuple, sums: tuple) -> None:
        """Make ``path`` robot ``r``'s current path; its current one becomes the previous."""
        if r in self._now:
            self._before[r] = self._now[r]
        self._now[r] = (path, arrays, sums)
        self._loc[r] = arrays
        self._sums[r] = sums
        self._missing.discard(r)

    def features(self, names: Collection[str] | None = None) -> dict[str, float | int]:
        """The tracked features of the current plan (see :data:`TRACKED_FEATURES`).

        Args:
            names: the features wanted (default: all tracked). Without
                ``type2_edges_dense`` and ``conflict_pairs`` the pair scan is skipped and
                the critical paths are computed again only from the earliest planned time
                at which some robot's actions differ from the last evaluated plan's.

        Raises:
            ConfigError: some robot's path was never set, or a name is not tracked.
        """
        if self._missing:
            raise ConfigError(f"no path set for robots {sorted(self._missing)[:5]}")
        names = TRACKED_FEATURES if names is None else tuple(names)
        bad = [k for k in names if k not in TRACKED_FEATURES]
        if bad:
            raise ConfigError(f"features {bad} are not tracked; choose from {TRACKED_FEATURES}")
        n = self.instance.num_robots
        sums = dict(zip(_SUMS, self._sums.sum(axis=0).tolist(), strict=True))
        counts = self._sums[:, 1].astype(np.int64)
        if {"type2_edges_dense", "conflict_pairs"} & set(names):
            dense, pairs, chain = self._pair_features(counts)
        else:
            dense, pairs, chain = 0, 0, self._chain_mean(counts)
        nominal = sums["nominal"] / n if n else 0.0
        out = {
            "soc": sums["soc"],
            "makespan": float(self._sums[:, 0].max(initial=0.0)),
            "robots": n,
            "actions": int(sums["actions"]),
            "moves": int(sums["moves"]),
            "rotations": int(sums["rotations"]),
            "waits": sums["waits"],
            "type1_edges": int(sums["actions"]) - int(np.count_nonzero(counts)),
            "type2_edges_dense": dense,
            "conflict_pairs": pairs,
            "critical_path_mean": chain,
            "nominal_time_mean": nominal,
            "dependency_delay_mean": chain - nominal,
        }
        return {k: out[k] for k in names}

    def _arrays(self, counts: np.ndarray) -> tuple[np.ndarray, ...]:
        """All actions' (start, end, planned time, duration, robot) arrays, robot-major."""
        start, end, times, dur = (np.concatenate(p) for p in zip(*self._loc, strict=True))
        robot = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
        return start, end, times, dur, robot

    def _pair_features(self, counts: np.ndarray) -> tuple[int, int, float]:
        """Dense type-2 pairs between robots, conflict pairs and critical_path_mean (s)."""
        from mapf_gym.adg._kernels import dense_features

        n = len(counts)
        if int(counts.sum()) == 0:
            return 0, 0, 0.0
        start, end, times, dur, robot = self._arrays(counts)
        rank, num_ranks = time_ranks(times)
        dense, pairs, finish, ok = dense_features(
            n, self._num_locs(), num_ranks, robot, start, end, rank, dur
        )
        if not ok:
            raise ADGCycleError(_CYCLE)
        return int(dense), int(pairs), self._finish_mean(finish, counts)

    def _chain_mean(self, counts: np.ndarray) -> float:
        """critical_path_mean (s), the chains computed from the first changed time on."""
        from mapf_gym.adg.incremental_kernels import chain_finish

        if int(counts.sum()) == 0:
            return 0.0
        start, end, times, dur, robot = self._arrays(counts)
        rank, num_ranks = time_ranks(times)
        first, finish = self._reused_finish(times, robot, counts, rank, num_ranks)
        self.stats["chain_evaluations"] += 1
        self.stats["actions"] += len(times)
        if first < num_ranks:
            args = (robot, start, end, rank, dur, first, finish)
            if not chain_finish(self._num_locs(), num_ranks, *args):
                raise ADGCycleError(_CYCLE)
        return self._finish_mean(finish, counts)

    def _reused_finish(self, times, robot, counts, rank, num_ranks) -> tuple[int, np.ndarray]:
        """The first rank to compute and the finishes (s) reused from the last evaluation."""
        from mapf_gym.adg.incremental_kernels import first_change, reuse_prefix

        finish = np.zeros(len(times))
        if self._eval is None:
            return 0, finish
        before, old_finish, old_off = self._eval
        t0 = min((first_change(*before[r][:3], *self._loc[r][:3]) for r in range(len(counts))
                  if before[r] is not self._loc[r]), default=np.inf)  # fmt: skip
        off = np.zeros(len(counts) + 1, dtype=np.int64)
        np.cumsum(counts, out=off[1:])
        first, kept = reuse_prefix(times, rank, robot, off, old_finish, old_off, t0, finish)
        self.stats["reused_actions"] += int(kept)
        return min(int(first), num_ranks), finish

    def _finish_mean(self, finish: np.ndarray, counts: np.ndarray) -> float:
        """Mean over robots of their last action's finish (s); remembers this evaluation."""
        off = np.zeros(len(counts) + 1, dtype=np.int64)
        np.cumsum(counts, out=off[1:])
        self._eval = (list(self._loc), finish, off)
        robot_finish = np.where(counts > 0, finish[np.maximum(off[1:] - 1, 0)], 0.0)
        return float(robot_finish.mean())

    def _num_locs(self) -> int:
        grid = self.instance.grid
        return num_locations(grid.width, grid.height)


def warm_up() -> None:
    """Load the compiled kernel of :class:`IncrementalFeatures` (before a planner's clock).

    The first call in a process reads numba's cache (about a second).
    """
    from mapf_gym.adg._kernels import dense_features
    from mapf_gym.adg.incremental_kernels import warm_up_chain

    one = np.zeros(1, dtype=np.int64)
    dense_features(1, 1, 1, one, one, one, one, np.zeros(1))
    warm_up_chain()
