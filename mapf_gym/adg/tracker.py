"""Execution bookkeeping on an ADG: which actions each robot may execute now.

Per robot the tracker keeps the index of its next action and its *frontier*: the first action
that still waits on a type-2 dependency. The actions ``[next_action, frontier)`` are
released: they may be executed in type-1 order without further checks. Completing an action
decrements the pending type-2 count of its successors and advances a successor robot's
frontier when it unblocks, in O(out-degree) amortised.

Two ways in, over one set of state arrays (so they may be mixed freely):

- :meth:`ADGTracker.complete` (one action, Python; for environments and analysis), with
  :meth:`~ADGTracker.released`, :meth:`~ADGTracker.waiting_on` and friends;
- :meth:`ADGTracker.deliver` (a batch, one compiled pass; for executors), and the compiled
  :func:`mapf_gym.adg.tracker_kernels.deliver_kernel` over :attr:`ADGTracker.kernel_state`
  for numba callers. A batch may report a robot's actions out of order, e.g. when
  completions reach the bookkeeping after a random communication latency.

The Python path reads and writes the numpy state through memoryviews (close to list speed).
The graph arrays it reads (raw dependency lists, pass gates) are gathered by
:mod:`mapf_gym.adg.tracker_graph`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from mapf_gym.adg.tracker_graph import graph_from_edges, held_at_start, pass_gates
from mapf_gym.errors import ExecutionError

if TYPE_CHECKING:  # pragma: no cover
    from mapf_gym.adg.graph import ADGData as ADG


class ADGTracker:
    """Execution state of one run over an :class:`~mapf_gym.adg.ADG`.

    Args:
        adg: the graph (or any object with its ``offsets``, ``robot``, ``out_ptr``,
            ``type2_dst``, ``in_ptr`` and ``in_src`` arrays; see :meth:`from_edges`).

    Attributes:
        adg: the graph.

    Per-robot arrays (fresh ``[N]`` int arrays, local action indices): :attr:`next_action`
    and :attr:`frontier`; read-only views of the state (global action indices):
    :attr:`released_end`, :attr:`pending`, :attr:`delivered`.

    >>> from mapf_gym.adg import build_adg
    >>> from mapf_gym.maps import GridMap, Instance
    >>> from mapf_gym.plan import Plan
    >>> inst = Instance(GridMap.from_ascii("..."), [(0, 0), (1, 0)], [(1, 0), (2, 0)], [1, 1])
    >>> tr = build_adg(Plan.from_cell_paths([[(0, 0), (1, 0)], [(1, 0), (2, 0)]]), inst).tracker()
    >>> tr.released(0), tr.released(1)
    (range(0, 1), range(0, 2))
    >>> tr.complete(1, 0); tr.released(0)
    range(0, 2)
    >>> tr.deliver(np.array([0, 3])).tolist(), tr.done  # robot 0's first, robot 1's second
    ([], False)
    """

    def __init__(self, adg: ADG | Any):
        self.adg = adg
        self._offsets = np.asarray(adg.offsets, dtype=np.int64)
        self._first = self._offsets[:-1]
        self._ends = np.ascontiguousarray(self._offsets[1:])
        self._robot_of = np.asarray(adg.robot, dtype=np.int64)
        self._out_ptr = np.asarray(adg.out_ptr, dtype=np.int64)
        self._succ = np.asarray(adg.type2_dst, dtype=np.int64)
        self._in_ptr = np.asarray(adg.in_ptr, dtype=np.int64)
        self._in_src = np.asarray(adg.in_src, dtype=np.int64)
        self._n = len(self._first)
        self._total = int(self._offsets[-1])
        self._pending = np.diff(self._in_ptr)
        self._delivered = np.zeros(self._total, dtype=bool)
        self._next = self._first.copy()
        self._front = self._first.copy()
        self._count = np.zeros(1, dtype=np.int64)
        self._init_passing(adg)
        self._off = self._rob = self._optr = self._out = None  # see _static()
        self._batched = False  # whether kernel_state was handed out (deliveries may be ahead)
        self._bind()
        self.reset()

    @classmethod
    def from_edges(
        cls, offsets: np.ndarray, edge_src: np.ndarray, edge_dst: np.ndarray
    ) -> ADGTracker:
        """A tracker over raw dependencies instead of an ADG (custom graphs, tests).

        The arguments (per-robot action offsets, each dependency's source and target
        action) and errors are :func:`~mapf_gym.adg.tracker_graph.graph_from_edges`'s.
        """
        return cls(graph_from_edges(offsets, edge_src, edge_dst))

    def _init_passing(self, graph: Any) -> None:
        """Dependency flags and pass gates (:func:`~.tracker_graph.pass_gates`)."""
        gates = pass_gates(graph, len(self._succ), self._total)
        self._edge_on0, self._pair_state0 = gates.edge_on, gates.pair_state
        self._gate, self._gate_alt = gates.gate, gates.gate_alt
        self._pair_arrive, self._pair_edge = gates.pair_arrive, gates.pair_edge
        self._in_pos, self._look = gates.in_pos, gates.look
        self._gated = len(self._pair_state0) > 0
        self._edge_on = self._edge_on0.copy()
        self._pair_state = self._pair_state0.copy()

    def _bind(self) -> None:
        """Memoryviews for the Python path and the kernel tuple, over the state arrays."""
        self._pend = memoryview(self._pending)
        self._dlv = memoryview(self._delivered)
        self._nx = memoryview(self._next)
        self._fr = memoryview(self._front)
        self._kernel_state = (
            self._pending,
            self._delivered,
            self._next,
            self._front,
            self._count,
            self._out_ptr,
            self._succ,
            self._robot_of,
            self._ends,
            self._edge_on,
            self._pair_state,
            self._gate,
            self._pair_arrive,
            self._pair_edge,
            self._look,
            self._gate_alt,
        )

    def _static(self) -> list[int]:
        """Bind the graph's static lists on first per-action use; returns ``offsets``."""
        if self._off is None:
            lists = getattr(self.adg, "_tracker_lists", None)
            lists = lists() if lists is not None else _lists(self.adg)
            self._off, self._rob, self._optr, self._out = lists
        return self._off

    @property
    def kernel_state(self) -> tuple[np.ndarray, ...]:
        """The state and graph arrays, for numba callers of ``deliver_kernel``.

        In the order :func:`~mapf_gym.adg.tracker_kernels.deliver_kernel` unpacks them
        (``K_*`` name them); change them only through that kernel.
        """
        self._batched = True
        return self._kernel_state

    def reset(self) -> None:
        """Forget every completion (in place: views and :attr:`kernel_state` stay valid)."""
        self._edge_on[:] = self._edge_on0
        self._pair_state[:] = self._pair_state0
        if self._gated:
            self._pending[:] = np.bincount(self._succ[self._edge_on], minlength=self._total)
        else:
            self._pending[:] = np.diff(self._in_ptr)
        self._delivered[:] = False
        self._next[:] = self._first
        self._count[0] = 0  # completions through the kernel
        self._py_count = 0  # completions through complete()
        blocked = np.append(np.flatnonzero((self._pending > 0) | self._held0()), self._total)
        self._front[:] = np.minimum(blocked[np.searchsorted(blocked, self._first)], self._ends)
        if self._gated and hasattr(self, "_kernel_state"):
            from mapf_gym.adg.tracker_kernels import settle_gates

            settle_gates(self._kernel_state, np.zeros(self._n, dtype=bool))

    def _held0(self) -> np.ndarray:
        """Arrivals held back at the start (see ``hold`` in :mod:`.tracker_kernels`), bool [A]."""
        return held_at_start(
            int(self._look[2]), self._pair_state, self._pair_arrive, self._first, self._robot_of
        )

    # ---- per-action API -------------------------------------------------------------------

    def released(self, robot: int) -> range:
        """Local indices ``[next_action, frontier)`` of the robot's released actions."""
        if not 0 <= robot < self._n:
            raise ExecutionError(f"robot {robot} does not exist (the ADG has {self._n} robots)")
        off = self._off or self._static()
        base = off[robot]
        return range(self._nx[robot] - base, self._fr[robot] - base)

    def complete(self, robot: int, action: int) -> None:
        """Mark local action ``action`` of ``robot`` complete; O(out-degree).

        Raises:
            ExecutionError: ``action`` is not the robot's next action, or it is not released
                (it still waits on another robot), or the robot has no actions left.
        """
        if not 0 <= robot < self._n:
            raise ExecutionError(self._why_not(robot, action))
        nxt, off = self._nx, self._off or self._static()
        g = nxt[robot]
        if g - off[robot] != action or g >= self._fr[robot]:
            raise ExecutionError(self._why_not(robot, action))
        if self._gated:  # passes may be claimed on the way: the compiled path does it
            self.deliver(np.array([g], dtype=np.int64))
            return
        dlv = self._dlv
        dlv[g] = True
        self._py_count += 1
        h = g + 1
        if self._batched:  # later actions may have been delivered already, out of order
            end = off[robot + 1]
            while h < end and dlv[h]:
                h += 1
        nxt[robot] = h
        out_ptr = self._optr
        lo, hi = out_ptr[g], out_ptr[g + 1]
        if lo == hi:
            return
        pending, out, rob, front = self._pend, self._out, self._rob, self._fr
        for k in range(lo, hi):
            s = out[k]
            left = pending[s] - 1
            pending[s] = left
            if left == 0:
                r = rob[s]
                if front[r] == s:
                    end = off[r + 1]
                    s += 1
                    while s < end and pending[s] == 0:
                        s += 1
                    front[r] = s

    def _why_not(self, robot: int, action: int) -> str:
        self._static()
        if not 0 <= robot < self._n:
            return f"robot {robot} does not exist (the ADG has {self._n} robots)"
        nxt = self._nx[robot] - self._off[robot]
        count = self._off[robot + 1] - self._off[robot]
        if nxt >= count:
            return f"robot {robot} has completed all its {count} actions; cannot complete {action}"
        if action != nxt:
            return f"robot {robot}: completed action {action}, but its next action is {nxt}"
        waits = ", ".join(f"robot {r} action {a}" for r, a in self.waiting_on(robot))
        return f"robot {robot}: action {action} is not released; it waits on {waits}"

    @property
    def next_action(self) -> np.ndarray:
        """Local index of each robot's first incomplete action, int ``[N]`` (a fresh array)."""
        return self._next - self._first

    @property
    def frontier(self) -> np.ndarray:
        """Local index of each robot's first action still waiting on another robot, ``[N]``.

        A robot's number of actions when none does; a fresh int array.
        """
        return self._front - self._first

    @property
    def num_completed(self) -> int:
        """Actions completed (or delivered) so far."""
        return self._py_count + int(self._count[0])

    @property
    def done(self) -> bool:
        """Whether every action of every robot is complete."""
        return self._py_count + int(self._count[0]) == self._total

    def robot_done(self, robot: int) -> bool:
        """Whether ``robot`` has completed all its actions."""
        return self._nx[robot] == (self._off or self._static())[robot + 1]

    def waiting_on(self, robot: int) -> list[tuple[int, int]]:
        """Incomplete type-2 dependencies ``(robot, local action)`` of the robot's frontier."""
        if not 0 <= robot < self._n:
            raise ExecutionError(f"robot {robot} does not exist (the ADG has {self._n} robots)")
        self._static()
        g = self._fr[robot]
        if g >= self._off[robot + 1]:
            return []
        out = []
        for k in range(self._in_ptr[g], self._in_ptr[g + 1]):
            s = int(self._in_src[k])
            if self._in_pos is not None and not self._edge_on[self._in_pos[k]]:
                continue
            if not self._dlv[s]:
                r = self._rob[s]
                out.append((r, s - self._off[r]))
        return out

    def blocked_robots(self) -> np.ndarray:
        """Robots (int ``[k]``) with actions left but none released (waiting on others)."""
        return np.flatnonzero((self._front == self._next) & (self._next < self._ends))

    # ---- batch API ------------------------------------------------------------------------

    def deliver(self, actions: np.ndarray) -> np.ndarray:
        """Report completed actions (global indices) in one compiled pass.

        Each action must be released when its turn in the batch comes and be reported only
        once; a robot's actions may come out of order (its next action is then its first
        one not reported). Mixes freely with :meth:`complete`.

        Args:
            actions: int array ``[k]`` of global action indices, in delivery order.

        Returns:
            The robots (int ``[m]``, ascending) whose released actions grew.

        Raises:
            ExecutionError: an action does not exist, was reported before, or is not
                released; the actions before it in the batch stay delivered.
        """
        from mapf_gym.adg.tracker_kernels import deliver_kernel

        arr = np.asarray(actions)
        if arr.size and arr.dtype.kind not in "iu":
            raise ExecutionError(f"deliver: actions must be integers, got dtype {arr.dtype}")
        acts = np.ascontiguousarray(arr, dtype=np.int64).reshape(-1)
        changed = np.zeros(self._n, dtype=bool)
        bad = deliver_kernel(acts, len(acts), self.kernel_state, changed)
        if bad >= 0:
            raise ExecutionError(self.why_not_delivered(int(acts[bad]), position=int(bad)))
        return np.flatnonzero(changed)

    def why_not_delivered(self, action: int, position: int | None = None) -> str:
        """Why global action ``action`` cannot be delivered now (for error messages)."""
        self._static()
        at = "" if position is None else f" (position {position} of the batch)"
        if not 0 <= action < self._total:
            return f"deliver: action {action}{at} does not exist (there are {self._total})"
        r = self._rob[action]
        what = f"deliver: robot {r} action {action - self._off[r]} (global {action}){at}"
        if self._dlv[action]:
            return f"{what} was already reported complete"
        waits = ", ".join(f"robot {q} action {a}" for q, a in self.waiting_on(r))
        return f"{what} is not released; the robot waits on {waits}"

    @property
    def released_end(self) -> np.ndarray:
        """One past each robot's last released action, global index, int ``[N]`` (read-only)."""
        return _read_only(self._front)

    @property
    def pending(self) -> np.ndarray:
        """Unmet type-2 dependencies of each action, int ``[A]`` (read-only view)."""
        return _read_only(self._pending)

    @property
    def delivered(self) -> np.ndarray:
        """Whether each action has been reported complete, bool ``[A]`` (read-only view)."""
        return _read_only(self._delivered)

    def __getstate__(self) -> dict[str, Any]:
        """Pickle / deepcopy support: the memoryviews are rebuilt on load."""
        return {k: v for k, v in self.__dict__.items() if k not in _VIEWS}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._bind()

    def copy(self) -> ADGTracker:
        """An independent copy of the current state."""
        new = object.__new__(type(self))
        new.__dict__.update(self.__dict__)
        for name in ("_pending", "_delivered", "_next", "_front", "_count", "_edge_on"):
            setattr(new, name, getattr(self, name).copy())
        new._pair_state = self._pair_state.copy()
        new._bind()
        return new


def _lists(graph: Any) -> tuple[list[int], ...]:
    """The static lists of a graph without ``_tracker_lists`` (see :meth:`ADG._tracker_lists`)."""
    return tuple(np.asarray(getattr(graph, k)).tolist() for k in _STATIC)


_STATIC = ("offsets", "robot", "out_ptr", "type2_dst")
_VIEWS = ("_pend", "_dlv", "_nx", "_fr", "_kernel_state")


def _read_only(arr: np.ndarray) -> np.ndarray:
    view = arr.view()
    view.setflags(write=False)
    return view
