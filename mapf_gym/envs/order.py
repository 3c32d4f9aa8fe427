"""The ``order`` action mode: each robot facing an undecided pass claims it (1) or yields (0).

The env drives a :class:`~mapf_gym.execution.claims.ClaimExecutor` (``executor="claim"``,
the default in this mode): at the start of each decision the claims of the robots whose
action is 1 are applied atomically (:meth:`~mapf_gym.execution.claims.ClaimExecutor.claim`),
then the decision's control steps run. Yielding (0) leaves the pass to the executor's BTPG
rule, so always yielding is exactly ``btpg``. Illegal claims are no-ops.

:class:`OrderLayout` is the observation layout of this mode: the usual fields followed by
:data:`ORDER_FIELDS` (the action mask first); :class:`OrderMode` computes those fields and
the masks for all robots at once (one compiled pass for the passes, numpy for the rest).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from mapf_gym.envs.observations import ObservationLayout
from mapf_gym.errors import ConfigError
from mapf_gym.robot import RobotModel

#: The executor the order mode uses unless ``executor_options`` names another one.
ORDER_EXECUTOR = "claim"
#: Fields appended to each robot's observation in ``order`` mode: (name, size, meaning).
ORDER_FIELDS = (
    ("action_mask", 2, "1 where an action is legal now: (yield, claim); yield always is"),
    ("facing", 1, "1 if the robot waits to enter a location whose pass is undecided"),
    ("pass_open", 1, "1 if that pass is an open pair (0: a fixed pair it would flip)"),
    ("own_eta", 1, "nominal seconds of its actions before it enters the location"),
    ("rival_eta", 1, "nominal seconds of the pair's other robot's actions before it enters"),
    ("rival_speed", 1, "the other robot's forward speed / max_speed"),
    ("rival_released", 1, "1 if the other robot's next action is released"),
)
#: Total size of :data:`ORDER_FIELDS`.
ORDER_SIZE = sum(size for _, size, _ in ORDER_FIELDS)


@dataclass(frozen=True)
class OrderLayout(ObservationLayout):
    """:class:`~mapf_gym.envs.observations.ObservationLayout` plus :data:`ORDER_FIELDS`."""

    @classmethod
    def extend(cls, base: ObservationLayout) -> OrderLayout:
        """The order-mode layout of a base layout."""
        return cls(**{f.name: getattr(base, f.name) for f in fields(base)})

    @property
    def order_start(self) -> int:
        """Where the order fields start (the base vector's length)."""
        return super().size

    @property
    def size(self) -> int:
        """Length of the whole vector."""
        return super().size + ORDER_SIZE

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(low, high)`` float32 arrays of the vector's length."""
        low, high = super().bounds()
        t = self.max_time
        extra_low = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, 0.0]
        extra_high = [1.0, 1.0, 1.0, 1.0, t, t, 1.0, 1.0]
        return (
            np.concatenate([low, np.array(extra_low, dtype=np.float32)]),
            np.concatenate([high, np.array(extra_high, dtype=np.float32)]),
        )

    def describe(self) -> list[tuple[str, int, int, str]]:
        """``(name, start, stop, meaning)`` of every field, in order."""
        out, at = super().describe(), self.order_start
        for name, size, meaning in ORDER_FIELDS:
            out.append((name, at, at + size, meaning))
            at += size
        return out


class OrderMode:
    """Claims, order fields and action masks of the ``order`` mode.

    Args:
        layout: the base observation layout.
        robot: the robot model (speed limit, for ``rival_speed``).

    Attributes:
        layout: the :class:`OrderLayout`.
        mask: int8 ``[N, 2]`` action masks of the last :meth:`observe` (``(yield, claim)``).
        claimed: bool ``[N]``: the claims applied by the last :meth:`apply`.
    """

    def __init__(self, layout: ObservationLayout, robot: RobotModel):
        self.layout = OrderLayout.extend(layout)
        self.robot = robot
        self._low, self._high = self.layout.bounds()
        self._adg: Any = None
        self.mask = np.zeros((0, 2), dtype=np.int8)
        self.claimed = np.zeros(0, dtype=bool)

    @staticmethod
    def options(executor_options: dict[str, Any]) -> dict[str, Any]:
        """``make_executor`` keywords of this mode: the claim executor unless one is named."""
        return {"executor": ORDER_EXECUTOR, **executor_options}

    @staticmethod
    def check(executor: Any) -> None:
        """Refuse an executor that takes no claims.

        Raises:
            ConfigError: naming the executor's class.
        """
        from mapf_gym.execution.claims import ClaimingExecutor

        if not isinstance(executor, ClaimingExecutor):
            raise ConfigError(
                f"action_mode 'order' needs an executor that takes claims (e.g. "
                f"{ORDER_EXECUTOR!r}), got {type(executor).__name__}"
            )

    def apply(self, executor: Any, claims: np.ndarray) -> None:
        """Apply the decision's claims (bool ``[N]``) before its control steps."""
        self.claimed = executor.claim(claims)

    def _durations(self, executor: Any) -> np.ndarray:
        """Prefix sums of the nominal action durations of the episode's ADG, s ``[A + 1]``."""
        if executor.adg is not self._adg:
            from mapf_gym.adg.features import nominal_durations

            self._adg = executor.adg
            self._first = np.asarray(executor.adg.offsets[:-1], dtype=np.int64)
            dur = nominal_durations(executor.adg, self.robot)
            self._csum = np.concatenate([[0.0], np.cumsum(dur)])
        return self._csum

    def observe(self, executor: Any, base: np.ndarray) -> np.ndarray:
        """``base`` ``[N, k]`` observations with the order fields appended; sets :attr:`mask`."""
        csum = self._durations(executor)
        ps = executor.passes()
        has = ps.pair >= 0
        cur = self._first + executor.current  # [N] global next actions
        rival = np.maximum(ps.rival, 0)
        own_eta = csum[np.maximum(ps.gate, 0)] - csum[cur]
        rival_eta = np.maximum(csum[np.maximum(ps.rival_gate, 0)] - csum[cur[rival]], 0.0)
        speed = executor.world.speeds[rival] / self.robot.max_speed
        released = executor.current[rival] < executor.released[rival]
        n, k = base.shape
        out = np.empty((n, k + ORDER_SIZE), dtype=np.float32)
        out[:, :k] = base
        cols = (np.ones(n), ps.legal, has, ps.is_open, own_eta, rival_eta, speed, released)
        out[:, k:] = np.where(has[:, None], np.stack(cols, axis=1), 0.0)
        out[:, k] = 1.0  # yield is always legal
        np.clip(out[:, k:], self._low[k:], self._high[k:], out=out[:, k:])
        self.mask = out[:, k : k + 2].astype(np.int8)
        return out

    def add_masks(self, infos: list[dict] | dict, index: list[int] | None = None) -> None:
        """Put each robot's ``action_mask`` (int8 ``[2]``) into its info dict.

        Args:
            infos: per-robot info dicts, a list over robots or a dict over agents.
            index: the robots of the dict's agents, in its order (``None``: a list).
        """
        rows = self.mask
        if index is None:
            for i, info in enumerate(infos):
                info["action_mask"] = rows[i]
        else:
            for info, i in zip(infos.values(), index):
                info["action_mask"] = rows[i]
