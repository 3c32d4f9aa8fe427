"""Claims on passing orders: robots (a policy) decide who passes a shared location first.

:class:`ClaimTracker` is a :class:`~mapf_gym.adg.switching.PassingTracker` (BTPG states:
the bidirectional pairs start open) that also takes *claims*. A robot faces a pass when its
first unreleased action is its arrival into a pair's location, nothing but the pair holds
it back, and the pass is undecided: the pair is open, or fixed with the other robot first
and that robot not yet released into the location. Claiming it releases the robot into the
location at once:

* an open pair is fixed with the claimant first (what the BTPG delivery does by itself
  once a robot comes within its lookahead);
* a fixed pair is flipped, if the incremental cycle check finds no cycle (otherwise the
  claim is illegal).

An illegal claim (no pass faced, or a flip that would close a cycle) changes nothing.
Claims in one batch are atomic: the plan's first robots of their pairs are served first,
so when both robots of a pair claim together the plan's first one passes first. Every
flip is checked against the current flags, in which each open pair has both directions
on, so every later choice of the open pairs stays acyclic too.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mapf_gym.adg.arrays import PAIR_OPEN
from mapf_gym.adg.switching import FLIP_BUDGET, PassingGraph, PassingTracker


class Passes(NamedTuple):
    """The pass each robot faces now (``[N]`` arrays; -1 / False where none).

    Attributes:
        pair: the pair, int.
        side: 0 when the robot is the plan's first of the pair, 1 when second, int.
        is_open: the pair is still open (else fixed with the other robot first), bool.
        legal: a claim now is allowed (open, or the flip closes no cycle), bool.
        gate: the robot's arrival into the location (global action), int.
        rival: the pair's other robot, int.
        rival_gate: the other robot's arrival into the location (global action), int.
    """

    pair: np.ndarray
    side: np.ndarray
    is_open: np.ndarray
    legal: np.ndarray
    gate: np.ndarray
    rival: np.ndarray
    rival_gate: np.ndarray


def _kernels():
    """The compiled kernels, imported on first use (importing the package needs no numba)."""
    from mapf_gym.adg import claims_kernels

    return claims_kernels


class ClaimTracker(PassingTracker):
    """A :class:`PassingTracker` that takes claims (see the module docstring).

    Args:
        orders: the graph, with its initial pair states (usually the BTPG ones).
    """

    def __init__(self, orders: PassingGraph):
        super().__init__(orders)
        self._scratch = (self._label, self._scanned, self._stack)

    def copy(self) -> ClaimTracker:
        """An independent copy of the current state."""
        new = super().copy()
        new._scratch = (new._label, new._scanned, new._stack)
        return new

    def _args(self) -> tuple:
        o = self.orders
        return self._max_back, FLIP_BUDGET, o.planned_time, o.pair_depart, self._scratch

    def passes(self) -> Passes:
        """The pass every robot faces now and whether it may claim it (one compiled pass)."""
        n = self._n
        pair = np.empty(n, dtype=np.int64)
        side = np.empty(n, dtype=np.int64)
        legal = np.empty(n, dtype=bool)
        _kernels().pass_table(self._kernel_state, *self._args(), pair, side, legal)
        has = pair >= 0
        p, s = np.maximum(pair, 0), np.maximum(side, 0)
        arrive = self.orders.pair_arrive
        gate = np.where(has, arrive[p, s], -1) if len(arrive) else np.full(n, -1)
        other = np.where(has, arrive[p, 1 - s], -1) if len(arrive) else np.full(n, -1)
        rival = np.where(has, self._robot_of[np.maximum(other, 0)], -1)
        is_open = (
            has & (self._pair_state[p] == PAIR_OPEN) if len(arrive) else np.zeros(n, dtype=bool)
        )
        return Passes(pair, side, is_open, legal, gate, rival, other)

    def claim(self, want: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Apply the claims of the robots with ``want`` set (bool ``[N]``), atomically.

        Returns:
            ``(claimed, changed)``: bool ``[N]`` claims applied (the others were illegal:
            no-ops), and int ``[k]`` robots whose releases grew.
        """
        want = np.ascontiguousarray(want, dtype=bool)
        claimed = np.zeros(self._n, dtype=bool)
        changed = np.zeros(self._n, dtype=bool)
        if want.any() and len(self._pair_state):
            self._max_back = float(
                _kernels().claim_passes(want, self._kernel_state, *self._args(), changed, claimed)
            )
        return claimed, np.flatnonzero(changed)
