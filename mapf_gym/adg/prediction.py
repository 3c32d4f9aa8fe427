"""Receding-horizon predictions over switchable passing orders (a tracker mixin).

:class:`WindowPrediction` gives :class:`~mapf_gym.adg.switching.PassingTracker` its
predictions: the finish time of each robot's next :attr:`~WindowPrediction.horizon` actions
(longest paths over the dependencies that are on, open pairs relaxed), the local gain of
reversing each pair, and the incremental update when dependencies are added. The compiled
kernels are in :mod:`mapf_gym.adg.reorder_kernels`.
"""

from __future__ import annotations

import numpy as np

from mapf_gym.adg.arrays import PAIR_OPEN

#: Actions per robot (from its next one) that :meth:`WindowPrediction.predict` looks ahead.
HORIZON = 24


def _reorder_kernels():
    """The compiled kernels, imported on first use (importing the package needs no numba)."""
    from mapf_gym.adg import reorder_kernels

    return reorder_kernels


class WindowPrediction:
    """Predictions over a receding window (a mixin of the passing tracker).

    A mixin: ``orders``, ``_edge_on``, ``_pair_state``, ``_delivered``, ``_robot_of``,
    ``_next``, ``_front``, ``_ends``, ``_gate``, ``_gate_alt``, ``_pair_arrive``, ``_out_ptr``,
    ``_succ``, ``_pair_state0`` and ``_total`` are the tracker's; :meth:`_init_prediction`
    sets up the scratch arrays.

    Attributes:
        horizon: actions per robot the predictions look ahead (a receding horizon).
        last_touched: the actions the last :meth:`raise_prediction` moved, int ``[k]``.
        last_gainers: the pairs with a gain in the last :meth:`flip_gains`, int ``[k]``
            ascending.
    """

    def _init_prediction(self, num_robots: int) -> None:
        """Scratch of :meth:`predict` (see :func:`~mapf_gym.adg.reorder_kernels.predict_finish`)."""
        n, a = num_robots, self._total
        self.horizon = HORIZON
        self._touched = np.empty(0, dtype=np.int64)
        self.last_touched = self._touched
        self.last_gainers = np.zeros(0, dtype=np.int64)
        self._waited = np.zeros(a, dtype=np.int64)
        self._succ_robot = self._robot_of[self._succ].astype(np.int32)  # [E]
        per_action = tuple(np.zeros(a, dtype=np.int32) for _ in range(3))
        per_robot = (np.zeros(n, dtype=np.int64), np.zeros(n), np.zeros(n, dtype=np.int64))
        lists = (np.zeros(n + a, dtype=np.int64), np.zeros(len(self._succ), dtype=np.int32))
        self._predict_scratch = (*per_action, *per_robot, *lists)
        self._open0 = np.flatnonzero(self._pair_state0 == PAIR_OPEN)  # open at a reset

    def prediction_flags(self, out: np.ndarray | None = None) -> np.ndarray:
        """A copy of the dependency flags with both directions of every open pair off.

        Open pairs are decided at run time; predictions relax them (a lower bound).

        Args:
            out: optional bool ``[E]`` array to write the copy into (returned).
        """
        flags = self._edge_on.copy() if out is None else out
        if out is not None:
            np.copyto(out, self._edge_on)
        opened = self._open0[self._pair_state[self._open0] == PAIR_OPEN]  # never reopened
        flags[self.orders.pair_edge[opened]] = False
        return flags

    def predict(
        self,
        now: float,
        start_delay: np.ndarray,
        duration: np.ndarray,
        edge_on: np.ndarray | None = None,
        finish: np.ndarray | None = None,
        gains: np.ndarray | None = None,
    ) -> float:
        """Predicted sum of the robots' finish times (s) within the receding horizon.

        Each robot's next :attr:`horizon` actions count, over the dependencies that are on.

        Args:
            now: current time, s.
            start_delay: float ``[N]``: extra wait before each robot's next action, s.
            duration: float ``[A]``: each action's expected duration, s.
            edge_on: dependency flags to predict with (default: the tracker's).
            finish: optional float ``[A]`` receiving each action's predicted finish, s.
            gains: optional float ``[P]`` receiving :meth:`flip_gains` of this prediction
                (computed from the arrivals it saw wait, not from a scan of the window).

        Returns:
            The sum, or ``inf`` if the flags have a cycle.
        """
        out = np.empty(self._total) if finish is None else finish
        on = self._edge_on if edge_on is None else edge_on
        limit = self.window_end()
        args = (self._delivered, self._robot_of, self._next, limit, self._out_ptr, self._succ)
        waited = self._waited
        total, count = _reorder_kernels().predict_finish(
            float(now), start_delay, duration, *args, self._succ_robot, on, self._gate,
            self._gate_alt, self._pair_arrive, self.orders.pair_depart, self._pair_state, out,
            waited,
            *self._predict_scratch,
        )  # fmt: skip
        if gains is not None:
            self._gains(now, start_delay, duration, out, on, gains, waited[:count])
        return float(total)

    def window_end(self) -> np.ndarray:
        """One past the last action of each robot's prediction window (global), int ``[N]``."""
        return np.minimum(self._next + self.horizon, self._ends)

    def flip_gains(
        self,
        now: float,
        start_delay: np.ndarray,
        duration: np.ndarray,
        finish: np.ndarray,
        edge_on: np.ndarray | None = None,
        out: np.ndarray | None = None,
    ) -> np.ndarray:
        """Local predicted gain (s) of flipping each pair; ``-inf`` where none.

        See :func:`~mapf_gym.adg.reorder_kernels.pair_gains` (pairs inside the window).
        The pairs with a gain are :attr:`last_gainers` afterwards.

        Args:
            now: current time, s.
            start_delay: as for :meth:`predict`.
            duration: as for :meth:`predict`.
            finish: the predicted finish times :meth:`predict` wrote.
            edge_on: the flags the prediction used (default: the tracker's).
            out: optional float ``[P]`` array to write the gains into (returned).
        """
        on = self._edge_on if edge_on is None else edge_on
        gains = np.empty(len(self._pair_state)) if out is None else out
        self._gains(now, start_delay, duration, finish, on, gains, np.full(1, -1))
        return gains

    def _gains(self, now, start_delay, duration, finish, on, gains, waited) -> None:
        """:func:`~mapf_gym.adg.reorder_kernels.pair_gains` into ``gains``."""
        o = self.orders
        graph = (o.pair_arrive, o.pair_depart, o.pair_edge, on, o.edge_src)
        state = (o.in_ptr, o.in_pos, self._delivered, self._front, self._robot_of)
        window = (self._next, self.window_end(), self._gate, self._gate_alt, gains, waited)
        self.last_gainers = _reorder_kernels().pair_gains(
            float(now), start_delay, duration, finish, self._pair_state, *graph, *state, *window
        )

    def raise_prediction(
        self,
        base: np.ndarray,
        finish: np.ndarray,
        duration: np.ndarray,
        edges: np.ndarray,
        edge_on: np.ndarray,
        cap: int,
    ) -> float:
        """Change (s) of the predicted sum when the dependency entries ``edges`` are added.

        See :func:`~mapf_gym.adg.reorder_kernels.raise_finish`: ``base`` are the finish
        times :meth:`predict` computed under ``edge_on`` (without ``edges``); ``finish``
        (equal to ``base`` on entry) receives the new times and must be restored from
        ``base`` at :attr:`last_touched` before the next call.

        Args:
            base: float ``[A]``, s.
            finish: float ``[A]``, s.
            duration: float ``[A]``: each action's expected duration, s.
            edges: int ``[k]`` successor entries to add.
            edge_on: the flags of the base prediction.
            cap: most updates before a cycle is assumed (the change is then ``inf``).
        """
        o = self.orders
        touched = self._touched
        if len(touched) < cap:
            touched = self._touched = np.empty(cap, dtype=np.int64)
        src = np.ascontiguousarray(o.edge_src[edges])
        dst = np.ascontiguousarray(o.type2_dst[edges])
        delta, count = _reorder_kernels().raise_finish(
            base, finish, touched, duration, self._delivered, self._robot_of, self._next,
            self.window_end(), self._out_ptr, self._succ, edge_on, src, dst, int(cap),
        )  # fmt: skip
        self.last_touched = touched[:count]
        return float(delta)
