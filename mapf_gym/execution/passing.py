"""Executors that change passing orders at run time, safely: ``btpg`` and ``stpg``.

Both run on the ADG's switchable passing orders (:mod:`mapf_gym.adg.passing`) with the
same compiled control step as :class:`~mapf_gym.execution.ADGExecutor`; only the release
bookkeeping differs (a :class:`~mapf_gym.adg.switching.PassingTracker`).

* :class:`BTPGExecutor` (Bidirectional TPG, Su, Veerapaneni and Li, AAAI 2024): the pairs
  marked bidirectional when the graph is built start open; the first robot ready (its
  other dependencies met and within ``lookahead`` actions of the shared location) takes
  the pass inside the compiled delivery, and the order is fixed from then on. The plan's
  second robot counts as ready only once it stands at the doorstep (``reverse_lookahead``)
  and while the plan's first robot is more than ``reverse_margin`` actions from its own
  arrival (it is really late, not a step short of its ``lookahead``). Two robots
  can never be released into the same location in one step: a claim switches the other
  direction off before anything else is delivered.
* :class:`STPGExecutor` (switchable TPG, after Berndt et al. 2023 and the switchable-edge
  searches of Feng et al. 2024 and Jiang, Lin and Li 2025): on a finer structure, every
  consecutive visit pair of a location switchable (``structure="consecutive"``), it
  starts from the BTPG (``btpg``'s bidirectional pairs open, taken first come first
  served) and holds back the release of
  each fixed pair's first robot until that robot is ``hold`` actions away, so the order
  stays switchable until then. When a robot is observed stopped with work released (a
  delay), or every ``period`` seconds (at most every ``min_interval``), it re-optimises
  over a receding horizon: it predicts the finish time of each robot's next actions
  (longest paths over the dependencies, nominal durations, the stopped robots' remaining
  delay assumed ``assumed_delay`` minus what was seen) and runs the bounded best-first
  search of :func:`mapf_gym.adg.reorder.search_orders` over groups of pairs (all the
  unsettled pairs between two robots flip together), started from the greedy pass's
  result; the chosen groups are flipped, each after an incremental cycle check. With
  nothing observed it never re-optimises.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.execution.executor import ADGExecutor
from mapf_gym.execution.stpg_kernels import observe_stops

if TYPE_CHECKING:  # pragma: no cover
    from mapf_gym.adg.passing import PassingOrders
    from mapf_gym.adg.switching import PassingTracker
    from mapf_gym.execution.protocol import ActionGraph, Controller, PhysicsWorld
    from mapf_gym.seeding import Seed
    from mapf_gym.sim.uncertainty import Uncertainty


#: The re-optimisations :class:`STPGExecutor` offers (its ``search`` option).
SEARCHES = ("search", "greedy")


def passing_orders_of(adg: ActionGraph, structure: str = "isolated") -> PassingOrders:
    """The graph's switchable passing orders (``structure``: see :mod:`mapf_gym.adg.passing`).

    Raises:
        ConfigError: if the graph has none (it is not a :class:`mapf_gym.adg.ADG`).
    """
    build = getattr(adg, "passing_orders", None)
    if build is None:
        raise ConfigError(
            f"this executor needs an ADG with passing orders, got {type(adg).__name__}"
        )
    return build() if structure == "isolated" else build(structure)


def _non_negative(name: str, value: float) -> float:
    value = float(value)
    if not value >= 0 or not np.isfinite(value):
        raise ConfigError(f"{name} must be finite and >= 0, got {value}")
    return value


def _count(name: str, value: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ConfigError(f"{name} must be an int >= 0, got {value!r}")
    return int(value)


class BTPGExecutor(ADGExecutor):
    """Bidirectional pairs taken first come, first served (see the module docstring).

    Args:
        world, adg, controller, uncertainty, rng: as for :class:`ADGExecutor`.
        lookahead: the plan's first robot of a pair claims an open pass once its next action
            is at most this many actions before its move into the shared location (default
            3: about a cell and a half ahead, split moves and turns counted).
        reverse_lookahead: the same for the plan's second robot (default 0: only once it
            stands at the location's doorstep, all its earlier actions done).
        reverse_margin: and only while the plan's first robot's next action is more than
            this many actions before its own arrival (default 4: one more than
            ``lookahead``, so a first robot merely a step short of claiming is not
            overtaken; ``None``: no such condition). A pass then goes against the plan
            only when the plan's first robot is really late.
        **kwargs: the keyword options of :class:`ADGExecutor`.
    """

    def __init__(
        self,
        world: PhysicsWorld,
        adg: ActionGraph,
        controller: Controller,
        uncertainty: Uncertainty | None = None,
        rng: np.random.Generator | None = None,
        *,
        lookahead: int = 3,
        reverse_lookahead: int = 0,
        reverse_margin: int | None = 4,
        **kwargs: float | None,
    ):
        margin = -1 if reverse_margin is None else _count("reverse_margin", reverse_margin)
        self.lookahead = (
            _count("lookahead", lookahead),
            _count("reverse_lookahead", reverse_lookahead),
            margin,
        )
        super().__init__(world, adg, controller, uncertainty, rng, **kwargs)

    def _make_tracker(self, adg: ActionGraph) -> PassingTracker:
        return passing_orders_of(adg).with_states(True, self.lookahead).tracker()

    @property
    def pair_state(self) -> np.ndarray:
        """Current :class:`~mapf_gym.adg.PairState` of each pair, int8 ``[P]`` (read-only)."""
        return self.tracker.pair_state


class STPGExecutor(BTPGExecutor):
    """Passing orders re-optimised online (see the module docstring).

    Args:
        world, adg, controller, uncertainty, rng: as for :class:`ADGExecutor`.
        period: also re-optimise every ``period`` simulated seconds (``None``: only when a
            delay is observed).
        detect_delay: seconds a robot with released work must stand still to count as
            delayed.
        assumed_delay: total length assumed for an observed delay, s (its remaining part
            enters the prediction).
        search: ``"search"`` (the bounded best-first search over pair groups) or
            ``"greedy"`` (the greedy pass alone), see :mod:`mapf_gym.adg.reorder`.
        max_groups: most pair groups the search decides per round.
        max_nodes: most predictions the search evaluates per round.
        max_flips: most single flips the greedy pass tries per round.
        min_gain: smallest local gain (s) worth trying a single flip for.
        min_interval: fewest simulated seconds between two re-optimisations (4 s: the
            consecutive structure's rounds cost more than the isolated one's, and rounds
            every 2 s took ``stpg`` past 1.5x ``adg``'s step time at 1000 robots).
        open_bidirectional: start from the BTPG (its bidirectional pairs open, taken first
            come first served as by ``btpg``); else every pair starts in the plan's order.
        hold: release the plan's first robot of a fixed pair into the shared location only
            once it is within ``hold`` actions of it (``None``: as soon as the ADG would),
            so that the order stays switchable until then.
        lookahead, reverse_lookahead, reverse_margin: as for :class:`BTPGExecutor` (open
            pairs).
        structure: which visit pairs are switchable: ``"consecutive"`` (every consecutive
            visit pair, the default) or ``"isolated"`` (pairs one fixed visit apart, as
            ``btpg``'s), see :mod:`mapf_gym.adg.passing`.
        **kwargs: the keyword options of :class:`ADGExecutor`.

    Attributes:
        num_flips: pairs flipped since the last reset.
        num_rounds: re-optimisations since the last reset.
        num_nodes: search predictions since the last reset.
    """

    def __init__(
        self,
        world: PhysicsWorld,
        adg: ActionGraph,
        controller: Controller,
        uncertainty: Uncertainty | None = None,
        rng: np.random.Generator | None = None,
        *,
        period: float | None = None,
        detect_delay: float = 1.0,
        assumed_delay: float = 5.0,
        search: str = "search",
        max_groups: int = 12,
        max_nodes: int = 64,
        max_flips: int = 8,
        min_gain: float = 0.5,
        min_interval: float = 4.0,
        open_bidirectional: bool = True,
        hold: int = 3,
        structure: str = "consecutive",
        **kwargs: float | None,
    ):
        from mapf_gym.adg.passing import check_structure

        self.structure = check_structure(structure)
        if period is not None and not _non_negative("period", period) > 0:
            raise ConfigError(f"period must be positive, got {period}")
        if search not in SEARCHES:
            raise ConfigError(f"search must be one of {', '.join(SEARCHES)}, got {search!r}")
        self.period = None if period is None else float(period)
        self.detect_delay = _non_negative("detect_delay", detect_delay)
        self.assumed_delay = _non_negative("assumed_delay", assumed_delay)
        self.min_gain = _non_negative("min_gain", min_gain)
        self.min_interval = _non_negative("min_interval", min_interval)
        self.search = search
        self.max_groups = _count("max_groups", max_groups)
        self.max_nodes = _count("max_nodes", max_nodes)
        self.max_flips = _count("max_flips", max_flips)
        self.open_bidirectional = bool(open_bidirectional)
        self.hold = -1 if hold is None else _count("hold", hold)
        super().__init__(world, adg, controller, uncertainty, rng, **kwargs)

    def _make_tracker(self, adg: ActionGraph) -> PassingTracker:
        from mapf_gym.adg.features import nominal_durations
        from mapf_gym.adg.reorder import Buffers

        self._duration = np.ascontiguousarray(nominal_durations(adg, self.robot))
        orders = passing_orders_of(adg, self.structure)
        tr = orders.with_states(self.open_bidirectional, self.lookahead, self.hold).tracker()
        self._buffers = Buffers.of(tr)  # the rounds' predictions, reused
        return tr

    def warm_up(self) -> None:
        """Compile the step's kernels and the re-optimisation's (prediction, gains, checks)."""
        super().warm_up()
        tr = self.tracker
        delay = np.zeros(self.num_robots)
        finish = np.empty(len(self._duration))
        tr.predict(0.0, delay, self._duration, finish=finish)
        tr.predict(0.0, delay, self._duration, finish=finish, gains=np.empty(len(tr.pair_state)))
        tr.flip_gains(0.0, delay, self._duration, finish)
        none = np.zeros(0, dtype=np.int64)
        tr.raise_prediction(finish, finish.copy(), self._duration, none, tr.edge_flags(), 1)
        if tr.orders.num_pairs:
            tr.closes_cycle(0, tr.edge_flags())
            tr.group_closes_cycle(np.zeros(1, dtype=np.int64), tr.edge_flags())
            tr.flippable_groups(np.zeros(1, dtype=np.int64), np.ones(1, dtype=np.int64), 1)

    def reset(self, seed: Seed | None = None, *, adg: ActionGraph | None = None) -> None:
        """As :meth:`ADGExecutor.reset`; also forgets observed delays and flips."""
        self._stopped = np.zeros(int(adg.num_robots if adg is not None else self.num_robots))
        self._last_round = -np.inf
        self._seen = False
        self.num_flips = self.num_rounds = self.num_nodes = 0
        super().reset(seed, adg=adg)

    def _simulate(self, v_cmd: np.ndarray, w_cmd: np.ndarray, ceiling: np.ndarray | None) -> bool:
        ended = super()._simulate(v_cmd, w_cmd, ceiling)
        if not ended and self.tracker.orders.num_pairs:
            self._observe()
        return self._status is not None

    def _observe(self) -> None:
        """Track robots standing still with work released; re-optimise when one is delayed.

        A delay seen within ``min_interval`` of the last round waits for the next one.
        Robots the policy holds are not delayed (their stop is the policy's choice).
        """
        w, rob = self.world, self.robot
        seen = observe_stops(
            w.speeds, w.angular_speeds, rob.rest_speed, self._finished, self._cur, self._known,
            self._clock.held, self._stopped, rob.control_dt, self.detect_delay,
        )  # fmt: skip
        self._seen |= bool(seen)
        now = float(w.time)
        due = self.period is not None and now - self._last_round >= self.period
        if (self._seen or due) and now - self._last_round >= self.min_interval:
            self._last_round, self._seen = now, False
            self._reoptimise(now)

    def _reoptimise(self, now: float) -> None:
        """One round: the search (or the greedy pass) and its flips, applied group by group."""
        from mapf_gym.adg.reorder import Forecast, greedy_orders, search_orders

        tr = self.tracker
        self.num_rounds += 1
        delayed = self._stopped >= self.detect_delay
        delay = np.where(delayed, np.maximum(self.assumed_delay - self._stopped, 0.0), 0.0)
        fc = Forecast(now, delay, self._duration, self._buffers)
        if self.search == "greedy":
            result = greedy_orders(tr, fc, self.max_flips, self.min_gain)
        else:
            result = search_orders(
                tr, fc, self.max_groups, self.max_nodes, self.max_flips, self.min_gain
            )
        self.num_nodes += result.nodes
        for group in result.groups:
            if tr.flip_group(group):
                self.num_flips += len(group)
        self._replan_robots(tr.take_changed())

    def _replan_robots(self, robots: np.ndarray) -> None:
        """Re-plan the robots whose releases grew outside the control step (flagged changed)."""
        self._changed[robots] = True
        self._replan(r for r in robots.tolist() if not self._finished[r])
