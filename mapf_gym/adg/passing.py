"""Switchable passing orders: type-2 dependencies whose direction is fixed, flipped or open.

The ADG orders every pair of robots at every shared location as the plan did. Here some of
those orders become *pairs* with a direction (:class:`~mapf_gym.adg.arrays.PairState`):
``FORWARD`` (the plan's order), ``REVERSED`` (flipped), or ``OPEN`` (the first robot ready
takes the pass, then the order is fixed). A pair joins two consecutive visits ``X`` (robot
``i``, plan first) and ``Y`` (robot ``j``) of one location ``L``: ``i``'s arrival ``a_X`` and
departure ``d_X``, ``j``'s ``a_Y`` and ``d_Y`` (moves into and out of ``L``). Forward means
``d_X -> a_Y``, reversed ``d_Y -> a_X``; both dependencies are stored, with one on. Pairs are
kept at least one fixed visit apart at a location, and that neighbour's order is made
explicit for both robots (``d_h -> a_Y`` from the visit before, ``d_X -> a_k`` to the visit
after), so any direction of any pair keeps every other visit of ``L`` ordered. The fixed
dependencies are the visit chains of every location (each arrival after the last earlier
visit by another robot): the ADG's type-2 edges before their transitive reduction, which
could lean on a pair that is later reversed.

Which pairs may stay open is decided once (:func:`passing_orders`), as in the Bidirectional
TPG (Su, Veerapaneni and Li, AAAI 2024): pairs are tried in order of the second robot's
planned departure, and one is marked *bidirectional* when, with both directions of every
pair marked so far on, reversing it closes no cycle. By induction no choice of directions
of the marked pairs ever has a cycle, so executing them first-come-first-served can never
deadlock. The check is the incremental one of :func:`~mapf_gym.adg.passing_kernels.reaches`
(a bounded search from ``a_X`` for ``d_Y``, never a rebuild); it is conservative (a path
through both directions of one pair also counts), so some safe pairs stay fixed.

Two structures (:data:`STRUCTURES`): ``"isolated"`` (above, the default) and
``"consecutive"``: every consecutive visit pair of two robots at a location is a pair, as in
the switchable TPG (Berndt et al. 2023). Pairs then share visits, and the order of visits
two and three apart is made explicit (``d_u -> a_w`` for every such ``u`` before ``w``).
Two pairs sharing a visit can then never both be reversed (that closes a cycle through the
explicit dependency, or through the robot's own order when the same robot visits on both
sides), so every acyclic choice of directions swaps disjoint neighbours only. Then every
two visits next to each other in the new order were at most three apart, and their order
is on: any acyclic choice keeps every visit of the location ordered. An arrival may gate
two pairs (``gate`` and ``gate_alt``); the bidirectional ones never share a visit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from mapf_gym.adg.arrays import PairState, argsort_stable, csr
from mapf_gym.adg.switching import PassingTracker
from mapf_gym.errors import ADGCycleError, ConfigError

if TYPE_CHECKING:  # pragma: no cover
    from mapf_gym.adg.graph import ADGData

#: Most actions one cycle check scans before it gives up (and keeps the pair fixed).
CHECK_BUDGET = 20_000
#: The switchable structures :func:`passing_orders` builds (see the module docstring).
STRUCTURES = ("isolated", "consecutive")


@dataclass(frozen=True, eq=False)
class PassingOrders:
    """The switchable dependency graph of an ADG (static; trackers hold the directions).

    Attributes:
        offsets, robot: as the ADG's.
        out_ptr, type2_dst, edge_src: successor rows over all dependencies: each visit's
            arrival after the last earlier visit of its location by another robot, both
            directions of each pair and the neighbour edges; ``edge_src[e]`` is entry
            ``e``'s source.
        in_ptr, in_src, in_pos: predecessor rows; ``in_pos`` maps each to its successor entry.
        edge_on: bool ``[E]``, the initial flags (every pair forward).
        pair_loc: int ``[P]`` location of each pair.
        pair_arrive, pair_depart: int ``[P, 2]``: ``(a_X, a_Y)``, ``(d_X, d_Y)``.
        pair_edge: int ``[P, 2]``: successor entries of ``d_X -> a_Y`` and ``d_Y -> a_X``.
        bidirectional: bool ``[P]``: may stay open (BTPG marking).
        gate: int ``[A]``: the pair whose arrival each action is, or -1 (the open one, if
            any, else preferably the one where it is the plan's first robot's arrival).
        planned_time: float ``[A]`` (plan time units).
        pair_state: int8 ``[P]``, the initial states (see :meth:`with_states`).
        lookahead: ``(first, second[, hold[, margin]])``: the plan's first (second) robot
            of a pair claims an open pass once its next action is at most this many actions
            before its arrival; ``hold`` see :meth:`with_states`; ``margin >= 0``: the
            second robot claims only while the first one's next action is more than
            ``margin`` actions before the first's arrival (-1: no such condition).
        gate_alt: int ``[A]``: the other pair whose arrival each action is, or -1
            (``"consecutive"`` only; ``None``: none).
        structure: one of :data:`STRUCTURES`.
    """

    offsets: np.ndarray
    robot: np.ndarray
    out_ptr: np.ndarray
    type2_dst: np.ndarray
    edge_src: np.ndarray
    in_ptr: np.ndarray
    in_src: np.ndarray
    in_pos: np.ndarray
    edge_on: np.ndarray
    pair_loc: np.ndarray
    pair_arrive: np.ndarray
    pair_depart: np.ndarray
    pair_edge: np.ndarray
    bidirectional: np.ndarray
    gate: np.ndarray
    planned_time: np.ndarray
    pair_state: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int8))
    lookahead: tuple[int, ...] = (3, 0)
    gate_alt: np.ndarray | None = None
    structure: str = "isolated"

    @property
    def num_pairs(self) -> int:
        """Number of switchable pairs."""
        return int(len(self.pair_loc))

    def with_states(
        self, open_bidirectional: bool, lookahead: tuple[int, ...] = (3, 0), hold: int = -1
    ) -> PassingOrders:
        """A copy whose trackers start with the bidirectional pairs open (or all forward).

        Args:
            open_bidirectional: leave the marked pairs open (BTPG), else all forward.
            lookahead: ``(first, second[, margin])``, see :attr:`lookahead`.
            hold: ``h >= 0``: hold back the release of each fixed pair's first arrival until
                the robot is within ``h`` actions of it (the pair stays switchable till
                then); -1: release as the ADG does.
        """
        states = np.full(self.num_pairs, int(PairState.FORWARD), dtype=np.int8)
        if open_bidirectional:
            states[self.bidirectional] = int(PairState.OPEN)
        on = self.edge_on.copy()
        on[self.pair_edge[self.bidirectional, 1]] = open_bidirectional
        margin = int(lookahead[2]) if len(lookahead) > 2 else -1
        look = (int(lookahead[0]), int(lookahead[1]), int(hold), margin)
        kw = dict(vars(self), pair_state=states, edge_on=on, lookahead=look)
        return PassingOrders(**kw)

    def tracker(self) -> PassingTracker:
        """Fresh execution bookkeeping over these dependencies."""
        return PassingTracker(self)


def _visits(adg: ADGData) -> tuple[np.ndarray, ...]:
    """Every robot's visits of locations, sorted by (location, passing order).

    Returns:
        (loc, robot, arrive, depart) per visit; arrive -1 at a robot's start, depart -1 at
        its goal (robots that never move are left out: nobody else may visit their cell).
    """
    moves = np.flatnonzero(adg.start_loc != adg.end_loc)
    if len(moves) == 0:
        e = np.zeros(0, dtype=np.int64)
        return e, e, e, e
    rob = adg.robot[moves]
    first = np.r_[True, rob[1:] != rob[:-1]]
    prev = np.where(first, -1, np.r_[-1, moves[:-1]])
    last = np.r_[rob[1:] != rob[:-1], True]
    loc = np.concatenate([adg.start_loc[moves], adg.end_loc[moves[last]]])
    robot = np.concatenate([rob, rob[last]])
    arrive = np.concatenate([prev, moves[last]])
    depart = np.concatenate([moves, np.full(int(last.sum()), -1)])
    t_dep = np.where(depart >= 0, adg.planned_time[np.maximum(depart, 0)], np.inf)
    order = np.lexsort((robot, t_dep, loc))
    return loc[order], robot[order], arrive[order], depart[order]


def _chain_edges(loc, robot, arrive, depart) -> tuple[np.ndarray, np.ndarray]:
    """Each visit's arrival waits for the last earlier visit of its location by another robot.

    Over every location these edges imply every type-2 pair of the full rule (for a valid
    plan). They are the ADG's kept edges before its transitive reduction, which may not be
    used here: the reduction can lean on a pair that is later reversed.
    """
    n = len(loc)
    if n == 0:
        e = np.zeros(0, dtype=np.int64)
        return e, e
    idx = np.arange(n)
    new_run = np.r_[True, (loc[1:] != loc[:-1]) | (robot[1:] != robot[:-1])]
    prev = np.maximum.accumulate(np.where(new_run, idx, 0)) - 1  # before this robot's run
    p0 = np.maximum(prev, 0)
    k = np.flatnonzero((prev >= 0) & (loc[p0] == loc) & (arrive >= 0) & (depart[p0] >= 0))
    return depart[prev[k]], arrive[k]


def _pairs(loc, robot, arrive, depart):
    """The pairs and their neighbour edges (see the module docstring)."""
    from mapf_gym.adg.passing_kernels import isolated_pairs  # numba: on first use

    k = isolated_pairs(loc, robot, arrive, depart)
    x, y = k, k + 1
    h, nxt = k - 1, k + 2
    last = len(loc) - 1
    has_h = (h >= 0) & (loc[np.maximum(h, 0)] == loc[k])
    has_h &= robot[np.maximum(h, 0)] != robot[y]
    has_n = (nxt <= last) & (loc[np.minimum(nxt, last)] == loc[k])
    has_n &= robot[np.minimum(nxt, last)] != robot[x]
    extra_src = np.concatenate([depart[h[has_h]], depart[x[has_n]]])
    extra_dst = np.concatenate([arrive[y[has_h]], arrive[nxt[has_n]]])
    arr = np.stack([arrive[x], arrive[y]], axis=1).astype(np.int64)
    dep = np.stack([depart[x], depart[y]], axis=1).astype(np.int64)
    return loc[k], arr, dep, extra_src, extra_dst


def _consecutive_pairs(loc, robot, arrive, depart):
    """Every consecutive visit pair and the explicit orders two and three visits apart."""
    n = len(loc)
    k = np.flatnonzero(
        (loc[:-1] == loc[1:]) & (robot[:-1] != robot[1:]) & (arrive[:-1] >= 0) & (depart[1:] >= 0)
    )
    src, dst = [], []
    for gap in (2, 3):
        u = np.arange(max(n - gap, 0))
        w = u + gap
        ok = (loc[u] == loc[w]) & (robot[u] != robot[w]) & (depart[u] >= 0) & (arrive[w] >= 0)
        src.append(depart[u[ok]])
        dst.append(arrive[w[ok]])
    arr = np.stack([arrive[k], arrive[k + 1]], axis=1).astype(np.int64)
    dep = np.stack([depart[k], depart[k + 1]], axis=1).astype(np.int64)
    return loc[k], arr, dep, np.concatenate(src), np.concatenate(dst)


def _gates(arr: np.ndarray, marked: np.ndarray, num_actions: int) -> tuple[np.ndarray, ...]:
    """``(gate, gate_alt)`` of the ``"consecutive"`` structure (see :class:`PassingOrders`).

    Raises:
        ADGCycleError: two bidirectional pairs share a visit (the marking rules it out:
            both reversed would close a cycle).
    """
    ids = np.arange(len(arr))
    gate = np.full(num_actions, -1, dtype=np.int64)
    alt = gate.copy()
    gate[arr[:, 1]] = ids
    gate[arr[:, 0]] = ids  # a visit's own pair with the next visit wins
    for side in (0, 1):
        other = gate[arr[:, side]] != ids
        alt[arr[other, side]] = ids[other]
    if (np.bincount(arr[marked].ravel(), minlength=num_actions) > 1).any():
        raise ADGCycleError("BTPG marking: two bidirectional pairs share a visit")
    for side in (0, 1):
        a = arr[marked, side]
        swap = gate[a] != ids[marked]
        alt[a[swap]], gate[a[swap]] = gate[a[swap]], ids[marked][swap]
    return gate, alt


def check_structure(structure: str) -> str:
    """``structure`` if it is one of :data:`STRUCTURES`, else a ConfigError naming it."""
    if structure not in STRUCTURES:
        raise ConfigError(f"structure must be one of {', '.join(STRUCTURES)}, got {structure!r}")
    return structure


def isolated_marks(isolated: PassingOrders) -> np.ndarray:
    """Arrivals ``(a_X, a_Y)`` of the ``"isolated"`` structure's bidirectional pairs, ``[k, 2]``.

    The ``"consecutive"`` structure leaves open only these (each still checked on its own
    graph): its own marking opened more pairs, and the extra first-come-first-served
    passes made ``stpg`` slower than ``adg`` without uncertainty on a shared plan
    (maze-32-32-4, 100 robots: AET 312.63 s against 312.52 s), which the isolated
    marking, with ``btpg``'s lookahead and margin, never was.
    """
    return isolated.pair_arrive[isolated.bidirectional]


def _checked_candidates(candidates: np.ndarray) -> np.ndarray:
    """``candidates`` as int64 ``[k, 2]`` action pairs, else a ConfigError."""
    c = np.asarray(candidates)
    if c.ndim != 2 or c.shape[1] != 2 or (c.size and not np.issubdtype(c.dtype, np.integer)):
        raise ConfigError(
            f"candidates must be integer [k, 2] arrival pairs, got {c.dtype} {c.shape}"
        )
    return c.astype(np.int64, copy=False)


def passing_orders(
    adg: ADGData,
    budget: int = CHECK_BUDGET,
    structure: str = "isolated",
    candidates: np.ndarray | None = None,
) -> PassingOrders:
    """Build the switchable dependency graph of ``adg`` and mark its bidirectional pairs.

    Args:
        adg: the graph (a valid plan's ADG, acyclic).
        budget: most actions one cycle check may scan (beyond it the pair stays fixed).
        structure: which visit pairs are switchable, one of :data:`STRUCTURES`.
        candidates: int ``[k, 2]`` arrivals ``(a_X, a_Y)`` of the only pairs that may be
            marked bidirectional (``None``: every pair may; ``"consecutive"`` then takes the
            ``"isolated"`` marking's, see :func:`isolated_marks`).

    Returns:
        The :class:`PassingOrders`, every pair forward (use :meth:`~PassingOrders.with_states`
        to open the bidirectional ones).

    Raises:
        ConfigError: an unknown ``structure``, or ``candidates`` not integer ``[k, 2]``.
    """
    check_structure(structure)
    a = adg.num_actions
    visits = _visits(adg)
    c_src, c_dst = _chain_edges(*visits)
    fine = structure == "consecutive"
    p_loc, arr, dep, x_src, x_dst = (_consecutive_pairs if fine else _pairs)(*visits)
    w = max(a, 1)
    kept = ~np.isin(c_src * w + c_dst, dep[:, 0] * w + arr[:, 1])  # the pairs' own: below
    fixed_src, fixed_dst = c_src[kept], c_dst[kept]
    if fine:  # the explicit orders may repeat chain edges: keep one of each
        key = np.unique(np.concatenate([fixed_src * w + fixed_dst, x_src * w + x_dst]))
        fixed_src, fixed_dst = key // w, key % w
        x_src = x_dst = np.zeros(0, dtype=np.int64)
    src = np.concatenate([fixed_src, dep[:, 0], dep[:, 1], x_src]).astype(np.int64)
    dst = np.concatenate([fixed_dst, arr[:, 1], arr[:, 0], x_dst]).astype(np.int64)
    on = np.ones(len(src), dtype=bool)
    nk, npairs = len(fixed_src), len(p_loc)
    on[nk + npairs : nk + 2 * npairs] = False  # reverse directions start off
    order = argsort_stable(src)
    position = np.empty(len(src), dtype=np.int64)
    position[order] = np.arange(len(src))
    out_ptr, succ = csr(src, dst, a)
    edge_on = on[order]
    edge_src = src[order]
    in_ptr, in_pos = csr(dst[order], np.arange(len(src)), a)
    ids = np.arange(npairs)
    pair_edge = np.stack([position[nk + ids], position[nk + npairs + ids]], axis=1)
    robot_of = np.asarray(adg.robot, dtype=np.int64)
    ends = np.ascontiguousarray(adg.offsets[1:], dtype=np.int64)
    t = np.asarray(adg.planned_time, dtype=np.float64)
    try_order = np.argsort(t[dep[:, 1]], kind="stable") if npairs else ids
    if fine and candidates is None:
        candidates = isolated_marks(passing_orders(adg, budget))
    if candidates is not None:
        candidates = _checked_candidates(candidates)
        keep = np.isin(arr[try_order, 0] * w + arr[try_order, 1], candidates @ np.array([w, 1]))
        try_order = try_order[keep]
    from mapf_gym.adg.passing_kernels import mark_bidirectional

    marked = mark_bidirectional(
        try_order, arr, dep, pair_edge, int(budget), robot_of, ends, t, out_ptr, succ,
        edge_on.copy(),
    )  # fmt: skip
    if fine:
        gate, gate_alt = _gates(arr, marked, a)
    else:
        gate, gate_alt = np.full(a, -1, dtype=np.int64), np.full(a, -1, dtype=np.int64)
        gate[arr[:, 0]] = ids
        gate[arr[:, 1]] = ids
    arrays = dict(
        offsets=np.asarray(adg.offsets, dtype=np.int64), robot=robot_of, out_ptr=out_ptr,
        type2_dst=succ, edge_src=edge_src, in_ptr=in_ptr, in_src=edge_src[in_pos],
        in_pos=in_pos, edge_on=edge_on, pair_loc=p_loc.astype(np.int64), pair_arrive=arr,
        pair_depart=dep, pair_edge=pair_edge, bidirectional=marked, gate=gate, planned_time=t,
        pair_state=np.zeros(npairs, dtype=np.int8), gate_alt=gate_alt,
    )  # fmt: skip
    for value in arrays.values():
        value.setflags(write=False)
    return PassingOrders(**arrays, structure=structure)
