"""Execution bookkeeping over switchable passing orders: claims, flips, cycle checks.

:class:`PassingTracker` is an :class:`~mapf_gym.adg.ADGTracker` over a
:class:`~mapf_gym.adg.passing.PassingOrders` graph. Open pairs are claimed by the first
robot ready (inside the compiled delivery, see :mod:`mapf_gym.adg.tracker_kernels`); fixed
pairs may be flipped while neither robot has been released into the shared location.
Every flip is checked incrementally (one bounded search, never a rebuild) so that the
dependencies never get a cycle; a flip that would close one is refused.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from mapf_gym.adg.arrays import PairState
from mapf_gym.adg.prediction import WindowPrediction
from mapf_gym.adg.tracker import ADGTracker
from mapf_gym.errors import ExecutionError


def _kernels():
    """The compiled kernels, imported on first use (importing the package needs no numba)."""
    from mapf_gym.adg import passing_kernels

    return passing_kernels


def _group_kernels():
    """The compiled group cycle checks, imported on first use."""
    from mapf_gym.adg import group_kernels

    return group_kernels


class PassingGraph(Protocol):
    """What a :class:`PassingTracker` reads (:class:`~mapf_gym.adg.passing.PassingOrders`)."""

    offsets: np.ndarray
    robot: np.ndarray
    out_ptr: np.ndarray
    type2_dst: np.ndarray
    in_ptr: np.ndarray
    in_src: np.ndarray
    planned_time: np.ndarray
    pair_arrive: np.ndarray
    pair_depart: np.ndarray
    pair_edge: np.ndarray
    edge_src: np.ndarray
    in_pos: np.ndarray


#: Most actions one flip's cycle check scans; beyond it the flip is refused.
FLIP_BUDGET = 200_000


class PassingTracker(WindowPrediction, ADGTracker):
    """Releases over switchable passing orders (see the module docstring).

    Args:
        orders: the graph, with its initial pair states.

    Attributes:
        orders: the graph.
        horizon: actions per robot the predictions look ahead (a receding horizon; the
            predictions are :class:`~mapf_gym.adg.prediction.WindowPrediction`'s).
    """

    def __init__(self, orders: PassingGraph):
        self.orders = orders
        n = len(orders.offsets) - 1
        self._label = np.array(orders.offsets[1:], dtype=np.int64)
        self._scanned = self._label.copy()
        self._stack = np.empty(n + 1 + len(orders.type2_dst), dtype=np.int64)
        self._flip_changed = np.zeros(n, dtype=bool)
        super().__init__(orders)
        self._init_prediction(n)

    def reset(self) -> None:
        """Forget every completion, claim and flip."""
        super().reset()
        self._flip_changed[:] = False
        self._refresh_bound()

    def copy(self) -> PassingTracker:
        """An independent copy of the current state."""
        new = super().copy()
        new._flip_changed = self._flip_changed.copy()
        return new

    def _refresh_bound(self) -> None:
        """Latest planned source time of a dependency on that goes back in planned time."""
        o = self.orders
        back = self._pair_state != int(PairState.FORWARD)
        times = o.planned_time[o.pair_depart[back, 1]]
        self._max_back = float(times.max()) if len(times) else -np.inf

    @property
    def pair_state(self) -> np.ndarray:
        """Current :class:`~mapf_gym.adg.arrays.PairState` of each pair, int8 ``[P]``."""
        view = self._pair_state.view()
        view.setflags(write=False)
        return view

    def edge_flags(self) -> np.ndarray:
        """A copy of the dependency flags (bool ``[E]``), e.g. to try flips on."""
        return self._edge_on.copy()

    def settled(self, pair: int) -> bool:
        """Whether the pair's order is decided by execution (open pairs: not yet claimed)."""
        state = int(self._pair_state[pair])
        if state == PairState.OPEN:
            return False
        a_first = int(self.orders.pair_arrive[pair, state])
        return a_first < self._front[self._robot_of[a_first]] or bool(self._delivered[a_first])

    def can_flip(self, pair: int) -> bool:
        """Whether flipping ``pair`` now is legal: fixed, unsettled and cycle-free."""
        return self._flippable(pair) and not self.closes_cycle(pair, self._edge_on)

    def closes_cycle(
        self, pair: int, edge_on: np.ndarray, max_back: float = -np.inf, budget: int = FLIP_BUDGET
    ) -> bool:
        """Whether flipping fixed ``pair`` under the flags ``edge_on`` would close a cycle.

        Args:
            pair: the pair, in its current state (``FORWARD`` or ``REVERSED``).
            edge_on: dependency flags (the tracker's, or a caller's trial copy).
            max_back: latest planned source time of the dependencies going back in planned
                time that ``edge_on`` has on beyond the tracker's own (trial flips).
            budget: most actions the search scans; beyond it a cycle is assumed.
        """
        o = self.orders
        first = int(self._pair_state[pair])
        a_first, d_second = o.pair_arrive[pair, first], o.pair_depart[pair, 1 - first]
        bound = max(float(o.planned_time[d_second]), self._max_back, max_back)
        return bool(
            _kernels().reaches(
                a_first,
                d_second,
                o.pair_edge[pair, first],
                bound,
                int(budget),
                self._robot_of,
                self._ends,
                o.planned_time,
                self._out_ptr,
                self._succ,
                edge_on,
                self._label,
                self._scanned,
                self._stack,
            )  # fmt: skip
        )

    def flip(self, pair: int) -> bool:
        """Reverse the order of ``pair`` if :meth:`can_flip`; returns whether it did.

        Robots whose releases grew are returned by the next :meth:`take_changed`.
        """
        if not self.can_flip(pair):
            return False
        changed = np.zeros(self._n, dtype=bool)
        from mapf_gym.adg.tracker_kernels import flip_kernel

        done = bool(flip_kernel(pair, self._kernel_state, changed))
        self._flip_changed |= changed
        if done:
            t = float(self.orders.planned_time[self.orders.pair_depart[pair, 1]])
            if self._pair_state[pair] != PairState.FORWARD:
                self._max_back = max(self._max_back, t)
        return done

    def group_closes_cycle(
        self,
        pairs: np.ndarray,
        edge_on: np.ndarray,
        max_back: float = -np.inf,
        budget: int = FLIP_BUDGET,
    ) -> bool:
        """Whether flipping the fixed ``pairs`` together under ``edge_on`` would close a cycle.

        A cycle after the flips uses at least one new dependency ``d_second -> a_first``, so
        it suffices that no first robot's arrival reaches its second's departure with all
        of them flipped (one incremental search per pair).

        Args:
            pairs: int ``[k]`` pairs, each in its current fixed state.
            edge_on: dependency flags before the flips (flipped during the check, then restored).
            max_back: as for :meth:`closes_cycle`.
            budget: as for :meth:`closes_cycle` (per pair).
        """
        o = self.orders
        pairs = np.ascontiguousarray(pairs, dtype=np.int64)
        bound = max(float(max_back), self._max_back)
        found = _group_kernels().group_reaches(
            pairs, self._pair_state, edge_on, bound, int(budget), o.pair_arrive, o.pair_depart,
            o.pair_edge, o.planned_time, self._robot_of, self._ends, self._out_ptr, self._succ,
            self._label, self._scanned, self._stack,
        )  # fmt: skip
        return bool(found)

    def flip_group(self, pairs: np.ndarray) -> bool:
        """Reverse the order of all ``pairs`` at once if that is legal; returns whether it did.

        Legal when every pair is fixed and unsettled and all of them share their first and
        their second robot (so the flips only ever lower the second robot's waits while
        they are applied), and together they close no cycle (:meth:`group_closes_cycle`).
        Pairs between two robots that cross a stretch of locations often flip only together.
        """
        pairs = np.unique(np.asarray(pairs, dtype=np.int64))
        if len(pairs) == 0 or not all(self._flippable(int(p)) for p in pairs):
            return False
        o = self.orders
        first = self._pair_state[pairs].astype(np.int64)
        sides = o.robot[o.pair_arrive[pairs, first]], o.robot[o.pair_arrive[pairs, 1 - first]]
        if len(np.unique(sides[0])) > 1 or len(np.unique(sides[1])) > 1:
            return False
        if self.group_closes_cycle(pairs, self._edge_on):
            return False
        from mapf_gym.adg.tracker_kernels import flip_kernel

        changed = np.zeros(self._n, dtype=bool)
        for p in pairs.tolist():
            flip_kernel(p, self._kernel_state, changed)
        self._flip_changed |= changed
        self._refresh_bound()
        return True

    def _flippable(self, pair: int) -> bool:
        if not 0 <= pair < len(self._pair_state):
            raise ExecutionError(f"pair {pair} does not exist (there are {len(self._pair_state)})")
        return self._pair_state[pair] != PairState.OPEN and not self.settled(pair)

    def switchable(self, in_window: bool = True) -> np.ndarray:
        """Pairs fixed and unsettled (and inside both robots' prediction windows), bool ``[P]``.

        Args:
            in_window: only those inside the window of both robots.
        """
        o = self.orders
        state = self._pair_state.astype(np.int64)
        fixed = state != PairState.OPEN
        side = np.where(fixed, state, 0)
        ids = np.arange(len(state))
        a_first = o.pair_arrive[ids, side]
        settled = (a_first < self._front[self._robot_of[a_first]]) | self._delivered[a_first]
        if not in_window:
            return fixed & ~settled
        limit = self.window_end()[self._robot_of[o.pair_depart]]
        return fixed & ~settled & (o.pair_depart < limit).all(axis=1)

    def _pairs_by_robots(self) -> tuple[np.ndarray, np.ndarray]:
        """(sorted keys ``min * N + max`` of the pairs' two robots, pair ids in that order)."""
        if not hasattr(self, "_by_robots"):  # static
            o = self.orders
            r = o.robot[o.pair_arrive]
            ukey = np.minimum(r[:, 0], r[:, 1]) * self._n + np.maximum(r[:, 0], r[:, 1])
            order = np.argsort(ukey, kind="stable")
            self._by_robots = (np.ascontiguousarray(ukey[order]), order)
        return self._by_robots

    def group_of(self, first: int, second: int) -> np.ndarray:
        """Fixed, unsettled pairs where robot ``first`` passes before ``second`` (ascending ids)."""
        keys, order = self._pairs_by_robots()
        k = min(first, second) * self._n + max(first, second)
        ids = order[np.searchsorted(keys, k) : np.searchsorted(keys, k, side="right")]
        o = self.orders
        state = self._pair_state[ids].astype(np.int64)
        ids, state = ids[state != PairState.OPEN], state[state != PairState.OPEN]
        a_first = o.pair_arrive[ids, state]
        settled = (a_first < self._front[self._robot_of[a_first]]) | self._delivered[a_first]
        return ids[~settled & (self._robot_of[a_first] == first)]

    def flippable_groups(
        self, firsts: np.ndarray, seconds: np.ndarray, limit: int, budget: int = FLIP_BUDGET
    ) -> list[np.ndarray]:
        """The first ``limit`` groups ``group_of(firsts[i], seconds[i])`` that flip acyclically.

        Each group is checked on its own (:meth:`group_closes_cycle` under the tracker's flags),
        in the order given.

        Args:
            firsts: int ``[k]`` robots passing first.
            seconds: int ``[k]`` robots passing second.
            limit: most groups returned.
            budget: as for :meth:`closes_cycle` (per pair).
        """
        o = self.orders
        keys, order = self._pairs_by_robots()
        robots = (np.ascontiguousarray(firsts, np.int64), np.ascontiguousarray(seconds, np.int64))
        ptr, ids = _group_kernels().flippable_groups(
            *robots, int(limit), keys, order, self._n, self._pair_state, o.pair_arrive, self._front,
            self._delivered, self._max_back, int(budget), o.pair_depart, o.pair_edge,
            o.planned_time, self._robot_of, self._ends, self._out_ptr, self._succ, self._edge_on,
            self._label, self._scanned, self._stack,
        )  # fmt: skip
        return [ids[a:b] for a, b in zip(ptr[:-1].tolist(), ptr[1:].tolist())]

    def take_changed(self) -> np.ndarray:
        """Robots (int ``[k]``) whose releases grew through flips since the last call."""
        mask = self._flip_changed
        out = np.flatnonzero(mask)
        mask[:] = False
        return out
