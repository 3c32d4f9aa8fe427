"""The graph arrays an :class:`~mapf_gym.adg.ADGTracker` reads, gathered and checked.

* :func:`graph_from_edges`: the arrays of a custom graph given as raw dependency lists
  (for :meth:`ADGTracker.from_edges`), validated;
* :func:`pass_gates`: the switchable passing orders' arrays (dependency flags, pair states,
  pass gates, lookahead) of a :class:`~mapf_gym.adg.passing.PassingOrders` graph, or the
  neutral ones of a plain ADG (every flag on, no gates);
* :func:`held_at_start`: the arrivals a tracker holds back at a reset.

The tracker keeps the execution state; this module only prepares what it reads.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

from mapf_gym.adg.arrays import PAIR_OPEN, csr
from mapf_gym.errors import ExecutionError


def graph_from_edges(
    offsets: np.ndarray, edge_src: np.ndarray, edge_dst: np.ndarray
) -> SimpleNamespace:
    """The tracker's graph arrays of raw dependencies (read-only, as an ADG's).

    Args:
        offsets: int ``[N + 1]``: the actions of robot ``i`` are ``offsets[i]:offsets[i+1]``.
        edge_src: int ``[E]``: the action (global index) that must complete first.
        edge_dst: int ``[E]``: the action that waits for it.

    Returns:
        ``offsets``, ``robot``, ``out_ptr``, ``type2_dst``, ``in_ptr`` and ``in_src``.

    Raises:
        ExecutionError: offsets decrease, or an edge names an action that does not exist.
    """
    off = np.asarray(offsets, dtype=np.int64)
    src = np.asarray(edge_src, dtype=np.int64).reshape(-1)
    dst = np.asarray(edge_dst, dtype=np.int64).reshape(-1)
    if len(off) == 0 or off[0] != 0 or (np.diff(off) < 0).any():
        raise ExecutionError(f"offsets must start at 0 and not decrease, got {off.tolist()}")
    a = int(off[-1])
    for name, arr in (("edge_src", src), ("edge_dst", dst)):
        bad = np.flatnonzero((arr < 0) | (arr >= a))
        if len(bad) or len(src) != len(dst):
            what = f"{arr[bad[0]]}" if len(bad) else f"{len(arr)} entries"
            raise ExecutionError(f"{name}: bad action {what} (there are {a} actions)")
    out_ptr, succ = csr(src, dst, a)
    in_ptr, in_src = csr(dst, src, a)
    robot = np.repeat(np.arange(len(off) - 1, dtype=np.int64), np.diff(off))
    arrays = {"offsets": off.copy(), "robot": robot, "out_ptr": out_ptr, "type2_dst": succ}
    arrays.update(in_ptr=in_ptr, in_src=in_src)
    for value in arrays.values():
        value.setflags(write=False)  # as an ADG's: one compiled kernel signature
    return SimpleNamespace(**arrays)


@dataclass(frozen=True)
class PassGates:
    """The passing-order arrays of a tracker's graph (see :func:`pass_gates`).

    Attributes:
        edge_on: bool ``[E]``: initial flag of each successor entry.
        pair_state: int8 ``[P]``: initial pair states.
        gate: int ``[A]``: the pair gating each action, or -1.
        gate_alt: int ``[A]``: a second pair gating it, or -1.
        pair_arrive: int ``[P, 2]``: the pairs' arrivals.
        pair_edge: int ``[P, 2]``: the pairs' successor entries.
        in_pos: int ``[E]``: the successor entry of each predecessor entry (``None``: none).
        look: int ``[4]``: (first, second, hold, reverse margin); -1: no hold, no margin.
    """

    edge_on: np.ndarray
    pair_state: np.ndarray
    gate: np.ndarray
    gate_alt: np.ndarray
    pair_arrive: np.ndarray
    pair_edge: np.ndarray
    in_pos: np.ndarray | None
    look: np.ndarray


def pass_gates(graph: Any, num_edges: int, num_actions: int) -> PassGates:
    """Dependency flags and pass gates: all on and none for a plain ADG.

    A graph of switchable passing orders (:class:`~mapf_gym.adg.passing.PassingOrders`)
    provides ``edge_on``, ``pair_state``, ``gate``, optionally ``gate_alt``,
    ``pair_arrive``, ``pair_edge``, ``in_pos`` and ``lookahead``.

    Args:
        graph: the tracker's graph.
        num_edges: its successor entries.
        num_actions: its actions.
    """
    e, a = num_edges, num_actions
    edge_on = np.asarray(getattr(graph, "edge_on", np.ones(e, dtype=bool)), dtype=bool)
    states = np.asarray(getattr(graph, "pair_state", np.zeros(0, dtype=np.int8)), dtype=np.int8)
    gate = np.asarray(getattr(graph, "gate", np.full(a, -1)), dtype=np.int64)
    alt = getattr(graph, "gate_alt", None)  # a second pair per arrival, or none
    gate_alt = np.full(a, -1, dtype=np.int64) if alt is None else np.asarray(alt)
    pairs = np.zeros((0, 2), dtype=np.int64)
    arrive = np.asarray(getattr(graph, "pair_arrive", pairs), dtype=np.int64)
    pair_edge = np.asarray(getattr(graph, "pair_edge", pairs), dtype=np.int64)
    lookahead = np.asarray(getattr(graph, "lookahead", (0, 0)), dtype=np.int64).reshape(-1)
    look = np.full(4, -1, dtype=np.int64)
    look[:2] = lookahead[:2]
    look[2 : len(lookahead)] = lookahead[2:4]
    in_pos = getattr(graph, "in_pos", None)
    return PassGates(edge_on, states, gate, gate_alt, arrive, pair_edge, in_pos, look)


def held_at_start(
    hold: int,
    pair_state: np.ndarray,
    pair_arrive: np.ndarray,
    first: np.ndarray,
    robot_of: np.ndarray,
) -> np.ndarray:
    """Arrivals held back at a reset (see ``hold`` in :mod:`.tracker_kernels`), bool ``[A]``.

    Args:
        hold: ``h >= 0``: each fixed pair's first arrival more than ``h`` actions after its
            robot's first action is held; -1: none.
        pair_state: int8 ``[P]`` pair states.
        pair_arrive: int ``[P, 2]`` pair arrivals.
        first: int ``[N]``: each robot's first action.
        robot_of: int ``[A]``: each action's robot.
    """
    held = np.zeros(len(robot_of), dtype=bool)
    fixed = np.flatnonzero(pair_state != PAIR_OPEN)
    if hold >= 0 and len(fixed):
        a = pair_arrive[fixed, pair_state[fixed].astype(np.int64)]
        held[a[first[robot_of[a]] < a - hold]] = True
    return held
