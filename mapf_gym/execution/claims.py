"""The ``claim`` executor: BTPG whose undecided passes a policy may claim, step by step.

:class:`ClaimExecutor` runs exactly as :class:`~mapf_gym.execution.passing.BTPGExecutor`
(open pairs taken first come, first served within ``lookahead``) until it is given claims:
:meth:`ClaimExecutor.claim` lets robots that face an undecided pass (see
:mod:`mapf_gym.adg.claims`) take it now, by fixing an open pair with them first or flipping
a fixed pair whose flip closes no cycle. :meth:`ClaimExecutor.passes` says which robot faces
which pass and whether its claim is legal; an illegal claim is a no-op. Not claiming
("yield") leaves everything to the BTPG rule, so a policy that never claims executes bit
for bit as ``btpg``. The environments' ``order`` action mode drives this executor.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, runtime_checkable

import numpy as np

from mapf_gym.execution.passing import BTPGExecutor, passing_orders_of

if TYPE_CHECKING:  # pragma: no cover
    from mapf_gym.adg.claims import ClaimTracker, Passes
    from mapf_gym.execution.protocol import ActionGraph
    from mapf_gym.seeding import Seed


@runtime_checkable
class ClaimingExecutor(Protocol):
    """What the ``order`` action mode needs of an executor (:class:`ClaimExecutor`)."""

    def passes(self) -> Passes:
        """The pass each robot faces now and whether its claim is legal."""

    def claim(self, want: np.ndarray) -> np.ndarray:
        """Apply claims (bool ``[N]``) atomically; returns the claims applied, bool ``[N]``."""


class ClaimExecutor(BTPGExecutor):
    """BTPG with claims from outside (see the module docstring).

    Args:
        world, adg, controller, uncertainty, rng: as for
            :class:`~mapf_gym.execution.ADGExecutor`.
        **kwargs: the keyword options of :class:`~mapf_gym.execution.passing.BTPGExecutor`
            (``lookahead``, ``reverse_lookahead``, ``reverse_margin``: the BTPG rule that
            decides the open passes nobody claims) and of
            :class:`~mapf_gym.execution.ADGExecutor`.

    Attributes:
        num_claims: claims applied since the last reset.
    """

    def _make_tracker(self, adg: ActionGraph) -> ClaimTracker:
        from mapf_gym.adg.claims import ClaimTracker

        return ClaimTracker(passing_orders_of(adg).with_states(True, self.lookahead))

    def reset(self, seed: Seed | None = None, *, adg: ActionGraph | None = None) -> None:
        """As :meth:`~mapf_gym.execution.ADGExecutor.reset`; also zeroes :attr:`num_claims`."""
        self.num_claims = 0
        super().reset(seed, adg=adg)

    def warm_up(self) -> None:
        """Compile the step's kernels and the claim kernels (this state is not changed)."""
        super().warm_up()
        self.tracker.passes()
        self.tracker.claim(np.zeros(self.num_robots, dtype=bool))

    def passes(self) -> Passes:
        """The pass each robot faces now (:class:`~mapf_gym.adg.claims.Passes`, ``[N]``)."""
        return self.tracker.passes()

    def claim(self, want: np.ndarray) -> np.ndarray:
        """Let the robots with ``want`` set claim the pass they face, atomically.

        Claims of robots facing no pass, or whose flip would close a cycle, are no-ops;
        when both robots of a pair claim together, the plan's first one passes first. The
        robots released by a claim start driving in the next control step.

        Args:
            want: bool ``[N]``.

        Returns:
            bool ``[N]``: the claims applied.

        Raises:
            ConfigError: on a wrong shape.
        """
        want = self._per_robot(want, bool, "claims")
        if self._status is not None or not want.any():
            return np.zeros(self.num_robots, dtype=bool)
        claimed, robots = self.tracker.claim(want)
        self.num_claims += int(claimed.sum())
        self._changed[robots] = True
        self._replan(r for r in robots.tolist() if not self._finished[r])
        return claimed
