"""Re-optimising passing orders online: a greedy pass and a bounded best-first search.

Both work on a :class:`~mapf_gym.adg.switching.PassingTracker` and a :class:`Forecast` (the
time now, the extra wait expected before each robot's next action, the expected duration
of each action). Their objective is the tracker's receding-horizon prediction: the sum over
robots of the predicted finish of their next :attr:`~PassingTracker.horizon` actions
(longest paths over the dependencies that are on; open pairs relaxed, both directions off).

* :func:`greedy_orders`: rank the unsettled pairs by the local gain of reversing one
  (:meth:`~PassingTracker.flip_gains`), keep the best ``max_flips`` that flip together
  without a cycle, and return them if the prediction confirms them (else the best alone).
* :func:`search_orders`: the switchable-edge search of the switchable TPG papers (Feng et
  al. 2024; Jiang, Lin and Li 2025), bounded. Decisions are taken per *group*: the
  unsettled pairs in the horizon between the same first and second robot, which often flip
  only together (two robots crossing a stretch of locations; one pair alone closes a
  cycle). A node fixes some groups (kept or flipped) and relaxes the others; its
  prediction is then a lower bound on every completion (removing dependencies never delays
  an action). A relaxed group is *settled* by the relaxed times if all its pairs already
  keep one direction; otherwise the node branches on it. A node without such a conflict is
  a complete assignment whose prediction is exact, so the first one taken from the queue
  is optimal over the candidate groups. The search stops after ``max_nodes`` predictions;
  it starts with the greedy's assignment as the incumbent, so it is never worse than it.

Every assignment returned was checked against the cycle test of the tracker in the order
given; :meth:`~PassingTracker.flip_group` checks each group again when it is applied.
"""

from __future__ import annotations

import heapq
import itertools
from dataclasses import dataclass, field

import numpy as np

from mapf_gym.adg.arrays import PairState
from mapf_gym.adg.switching import PassingTracker

#: Slack (s) under which a predicted wait counts as none.
EPS = 1e-9
#: Most actions one cycle check of a candidate scans (beyond: treated as a cycle).
CHECK_BUDGET = 2_000


@dataclass(frozen=True)
class Buffers:
    """Arrays a re-optimisation writes its predictions into, reused from round to round.

    Attributes:
        finish: float ``[A]``: predicted finish times, s.
        work: float ``[A]``: the search's working copy of them, s.
        flags: bool ``[E]``: the dependency flags predicted with.
        gains: float ``[P]``: the pairs' local gains, s.
    """

    finish: np.ndarray
    work: np.ndarray
    flags: np.ndarray
    gains: np.ndarray

    @classmethod
    def of(cls, tr: PassingTracker) -> Buffers:
        """Buffers sized for the tracker's graph."""
        a, e, p = len(tr.delivered), len(tr.orders.type2_dst), len(tr.pair_state)
        return cls(np.zeros(a), np.zeros(a), np.zeros(e, dtype=bool), np.zeros(p))


@dataclass(frozen=True)
class Forecast:
    """What a re-optimisation predicts with.

    Attributes:
        now: current time, s.
        start_delay: float ``[N]``: extra wait expected before each robot's next action, s.
        duration: float ``[A]``: expected duration of each action, s.
        buffers: arrays to predict into (``None``: allocated per call).
    """

    now: float
    start_delay: np.ndarray
    duration: np.ndarray
    buffers: Buffers | None = None


@dataclass(frozen=True)
class Reordering:
    """The result of a re-optimisation.

    Attributes:
        groups: pair groups to flip, in order (each one :meth:`PassingTracker.flip_group`).
        objective: predicted sum of finish times with them, s.
        baseline: predicted sum without any flip, s.
        nodes: predictions the search evaluated (0 for the greedy alone).
    """

    groups: list[np.ndarray] = field(default_factory=list)
    objective: float = np.inf
    baseline: float = np.inf
    nodes: int = 0


def _predict(tr: PassingTracker, fc: Forecast, flags: np.ndarray, finish=None) -> float:
    return tr.predict(fc.now, fc.start_delay, fc.duration, edge_on=flags, finish=finish)


def _set(tr: PassingTracker, flags: np.ndarray, pairs: np.ndarray, flipped: bool) -> None:
    """Turn the kept (or flipped) direction of ``pairs`` on in ``flags``, the other off."""
    on = tr.pair_state[pairs].astype(np.int64)
    if flipped:
        on = 1 - on
    edges = tr.orders.pair_edge[pairs]
    flags[edges[np.arange(len(pairs)), on]] = True
    flags[edges[np.arange(len(pairs)), 1 - on]] = False


def _back_time(tr: PassingTracker, pairs: np.ndarray) -> float:
    """Latest planned source time of the dependencies going back that flipping adds."""
    fwd = pairs[tr.pair_state[pairs] == PairState.FORWARD]
    o = tr.orders
    return float(o.planned_time[o.pair_depart[fwd, 1]].max()) if len(fwd) else -np.inf


def _acyclic_prefix(tr: PassingTracker, groups: list[np.ndarray]) -> list[np.ndarray]:
    """The groups that flip one after the other without a cycle (the others are dropped)."""
    flags, kept, back = tr.edge_flags(), [], -np.inf
    for g in groups:
        if tr.group_closes_cycle(g, flags, back, budget=CHECK_BUDGET):
            continue
        _set(tr, flags, g, True)
        back = max(back, _back_time(tr, g))
        kept.append(g)
    return kept


def _objective_of(tr: PassingTracker, fc: Forecast, groups: list[np.ndarray]) -> float:
    flags = tr.prediction_flags()
    for g in groups:
        _set(tr, flags, g, True)
    return _predict(tr, fc, flags)


@dataclass(frozen=True)
class _Root:
    """The prediction every decision starts from (open pairs relaxed)."""

    flags: np.ndarray  # bool [E]
    finish: np.ndarray  # float [A], s
    value: float  # s
    gains: np.ndarray  # float [P], s
    waiting: np.ndarray  # int [k]: the pairs with a gain, ascending


def _root(tr: PassingTracker, fc: Forecast) -> _Root:
    buf = fc.buffers
    flags = tr.prediction_flags(None if buf is None else buf.flags)
    finish = np.empty(len(fc.duration)) if buf is None else buf.finish
    gains = np.empty(len(tr.pair_state)) if buf is None else buf.gains
    value = tr.predict(fc.now, fc.start_delay, fc.duration, flags, finish, gains)
    return _Root(flags, finish, value, gains, tr.last_gainers)


def greedy_orders(
    tr: PassingTracker,
    fc: Forecast,
    max_flips: int = 8,
    min_gain: float = 0.5,
    root: _Root | None = None,
) -> Reordering:
    """The greedy improvement (see the module docstring).

    Args:
        tr: the tracker (not modified).
        fc: the forecast.
        max_flips: most pairs tried.
        min_gain: smallest local gain (s) worth trying a pair for.
        root: the prediction to start from (computed when not given).
    """
    root = _root(tr, fc) if root is None else root
    base, gains = root.value, root.gains
    worth = root.waiting[gains[root.waiting] > min_gain]  # ascending ids
    order = worth[np.argsort(-gains[worth], kind="stable")[:max_flips]]  # ties: lower id first
    picked = [np.array([p]) for p in order.tolist()]
    tried = _acyclic_prefix(tr, picked)
    for groups in (tried, tried[:1]):  # all of them, else the best one alone
        if groups:
            value = _objective_of(tr, fc, groups)
            if value < base - EPS:
                return Reordering(groups, value, base)
    return Reordering([], base, base)


def candidate_groups(
    tr: PassingTracker, gains: np.ndarray, limit: int, waiting: np.ndarray | None = None
) -> list[np.ndarray]:
    """The groups worth deciding: those where a second robot waits, best local gain first.

    ``gains`` are :meth:`~PassingTracker.flip_gains` (finite where the second robot waits);
    ``waiting``, if given, the pairs where they are finite (ascending).

    A group is every unsettled fixed pair with the same first and second robot. Of the
    ``limit`` best, those that flip without a cycle on their own are returned (a check
    scanning more than :data:`CHECK_BUDGET` actions counts as a cycle).
    """
    if waiting is None:
        waiting = np.flatnonzero(np.isfinite(gains))
    if len(waiting) == 0 or limit == 0:
        return []
    keys, inverse = np.unique(_group_key(tr, waiting), return_inverse=True)
    best = np.full(len(keys), -np.inf)
    np.maximum.at(best, inverse, gains[waiting])
    ranked = keys[np.lexsort((keys, -best))][:limit]  # best gain first, then lower key
    first, second = np.divmod(ranked, len(tr.orders.offsets) - 1)
    return tr.flippable_groups(first, second, limit, CHECK_BUDGET)


def _group_key(tr: PassingTracker, pairs: np.ndarray) -> np.ndarray:
    """``first robot * N + second robot`` of each fixed pair in its current state."""
    o = tr.orders
    first = tr.pair_state[pairs].astype(np.int64)
    a_first = o.pair_arrive[pairs, first]
    a_second = o.pair_arrive[pairs, 1 - first]
    return o.robot[a_first] * (len(o.offsets) - 1) + o.robot[a_second]


class _Search:
    """Best-first search over keep (0) / flip (1) / relaxed (-1) decisions per group.

    Every node is evaluated incrementally from one prediction with all groups relaxed
    (:meth:`PassingTracker.raise_prediction`): a decision only adds dependencies. It is
    computed in the root's arrays (the root is not used after).
    """

    def __init__(self, tr: PassingTracker, fc: Forecast, groups: list[np.ndarray], root: _Root):
        self.tr, self.fc, self.groups = tr, fc, groups
        o = tr.orders
        self.flags = root.flags
        for g in groups:
            self.flags[o.pair_edge[g].ravel()] = False
        self.base = root.finish
        self.value = _predict(tr, fc, self.flags, self.base)
        if fc.buffers is None:
            self.finish = self.base.copy()
        else:
            self.finish = fc.buffers.work
            np.copyto(self.finish, self.base)
        self.cap = 4 * int((tr.window_end() - tr.next_action - tr.orders.offsets[:-1]).sum()) + 64
        self.nodes = 1
        inside = tr.switchable()
        self.sides, self.edges = [], []  # per group: its pairs' actions; the entries to add
        for g in groups:
            f = tr.pair_state[g].astype(np.int64)
            self.edges.append((o.pair_edge[g, f], o.pair_edge[g, 1 - f]))
            f, g = f[inside[g]], g[inside[g]]  # beyond the horizon nothing is predicted
            self.sides.append(
                (o.pair_arrive[g, f], o.pair_depart[g, f], o.pair_arrive[g, 1 - f],
                 o.pair_depart[g, 1 - f])
            )  # fmt: skip

    def evaluate(self, decision: tuple[int, ...]) -> tuple[float, tuple[int, ...] | int | None]:
        """(lower bound, the completed decision, else the first conflicting group's index).

        The second item is None when the decision closes a cycle inside the horizon.
        """
        added = [self.edges[i][d] for i, d in enumerate(decision) if d >= 0]
        edges = np.concatenate(added) if added else np.zeros(0, dtype=np.int64)
        self.nodes += 1
        tr = self.tr
        delta = tr.raise_prediction(
            self.base, self.finish, self.fc.duration, edges, self.flags, self.cap
        )
        done = self._complete(decision) if np.isfinite(delta) else None
        moved = tr.last_touched
        self.finish[moved] = self.base[moved]
        return self.value + delta, done

    def _complete(self, decision: tuple[int, ...]) -> tuple[int, ...] | int:
        """The decision with every relaxed group settled by the times, or the first conflict."""
        fin, dur = self.finish, self.fc.duration
        out = list(decision)
        for i, d in enumerate(decision):
            if d >= 0:
                continue
            a_f, d_f, a_s, d_s = self.sides[i]
            if np.all(fin[a_s] - dur[a_s] >= fin[d_f] - EPS):
                out[i] = 0
            elif np.all(fin[a_f] - dur[a_f] >= fin[d_s] - EPS):
                out[i] = 1
            else:
                return i
        return tuple(out)

    def run(self, incumbent: float, max_nodes: int) -> tuple[float, tuple[int, ...] | None]:
        """Best (value, decision) found below ``incumbent``, or (incumbent, None)."""
        tick = itertools.count()
        root = (-1,) * len(self.groups)
        done = self._complete(root)
        queue = [(self.value, next(tick), root, done)]
        while queue:
            value, _, decision, done = heapq.heappop(queue)
            if value >= incumbent - EPS:
                break
            if isinstance(done, tuple):
                return value, done
            if self.nodes + 2 > max_nodes:
                return self._fallback(decision, incumbent)
            for choice in (0, 1):
                child = decision[:done] + (choice,) + decision[done + 1 :]
                v, c = self.evaluate(child)
                if c is not None:
                    heapq.heappush(queue, (v, next(tick), child, c))
        return incumbent, None

    def _fallback(self, decision: tuple[int, ...], incumbent: float):
        """Out of nodes: complete the most promising node by keeping its relaxed groups."""
        kept = tuple(max(d, 0) for d in decision)
        value, done = self.evaluate(kept)
        if isinstance(done, tuple) and value < incumbent - EPS:
            return value, done
        return incumbent, None


def search_orders(
    tr: PassingTracker,
    fc: Forecast,
    max_groups: int = 12,
    max_nodes: int = 64,
    max_flips: int = 8,
    min_gain: float = 0.5,
) -> Reordering:
    """The bounded best-first search, started from the greedy's result (module docstring).

    Args:
        tr: the tracker (not modified).
        fc: the forecast.
        max_groups: most candidate groups decided (the others keep their orders).
        max_nodes: most predictions the search evaluates.
        max_flips: the greedy's (:func:`greedy_orders`).
        min_gain: the greedy's.
    """
    root = _root(tr, fc)
    greedy = greedy_orders(tr, fc, max_flips, min_gain, root)
    groups = candidate_groups(tr, root.gains, max_groups, root.waiting)
    if not groups:
        return greedy
    search = _Search(tr, fc, groups, root)
    value, decision = search.run(greedy.objective, max_nodes)
    if decision is None:
        return Reordering(greedy.groups, greedy.objective, greedy.baseline, search.nodes)
    chosen = _acyclic_prefix(tr, [g for g, d in zip(groups, decision) if d == 1])
    if len(chosen) < sum(decision):  # a joint cycle beyond the horizon: re-check the rest
        value = _objective_of(tr, fc, chosen)
        if not value < greedy.objective - EPS:
            return Reordering(greedy.groups, greedy.objective, greedy.baseline, search.nodes)
    return Reordering(chosen, value, greedy.baseline, search.nodes)
