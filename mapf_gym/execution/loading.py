"""Loading a plan into :class:`~mapf_gym.execution.ADGExecutor`: its per-plan arrays.

:class:`PlanArrays` reads an :class:`~mapf_gym.execution.protocol.ActionGraph` into the flat
arrays the compiled step works on (action kinds, headings, end positions in metres, each
robot's action range and straight runs), builds its release tracker, stall clock, recorder
and time limit (seconds), and fits the controller to the number of robots.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from mapf_gym.adg.tracker_kernels import K_RELEASED_END
from mapf_gym.execution.recording import TrajectoryRecorder
from mapf_gym.execution.segments import MOVE, check_actions, straight_runs
from mapf_gym.execution.setup import default_max_time, kernel_params
from mapf_gym.execution.stall import StallClock, off_goal

if TYPE_CHECKING:  # pragma: no cover
    from mapf_gym.execution.protocol import ActionGraph, Controller


class PlanArrays:
    """The plan-loading part of the ADG executor (a mixin; the executor sets its options)."""

    def _load(self, adg: ActionGraph, controller: Controller | None = None) -> None:
        """Set up every per-plan array, the stall clock, the recorder and the time limit."""
        n = int(adg.num_robots)
        if controller is not None:
            self.controller = controller
        elif int(self.controller.num_robots) != n:
            old = self.controller  # a MotionController keeps its robot and law
            extra = {"law": old.law} if hasattr(old, "law") else {}
            self.controller = type(old)(getattr(old, "robot", self.robot), n, **extra)
        self.adg = adg
        self._setup_adg(adg)
        self._off_goal = off_goal(self._goal_pos, self._goals, self.robot.cell_size)
        stall_steps = self.stall_time / self.robot.control_dt - 1e-6
        self._clock = StallClock(self.num_robots, stall_steps)  # policy holds do not count
        self._recorder = None
        if self.record_rate is not None:
            goals = np.floor(self._goal_pos / self.robot.cell_size).astype(np.int64)
            self._recorder = TrajectoryRecorder(self.record_rate, self.robot.radius, goals)
        arg = self._max_time_arg
        self.max_time = (
            arg
            if arg is not None
            else default_max_time(
                self.robot,
                self._kind,
                self._start_pos,
                self._end_pos,
                self._robot_of,
                self.num_robots,
            )
        )

    def _setup_adg(self, adg: ActionGraph) -> None:
        self.num_robots = int(adg.num_robots)
        self._offsets = np.asarray(adg.offsets, dtype=np.int64)
        self._kind = np.ascontiguousarray(adg.kind, dtype=np.int64)
        self._heading = np.asarray(adg.heading, dtype=np.int64)
        self._end_pos = np.asarray(adg.end_pos, dtype=np.float64).reshape(-1, 2)
        start_pos = self._start_pos = np.asarray(adg.start_pos, dtype=np.float64).reshape(-1, 2)
        self._start_headings = np.asarray(adg.start_headings, dtype=np.int64)
        self._goal_pos = np.asarray(adg.goal_pos, dtype=np.float64).reshape(-1, 2)
        check_actions(
            self._kind,
            self._heading,
            np.asarray(adg.quarter_turns),
            start_pos,
            self._end_pos,
            self._offsets,
            self._start_headings,
        )
        self._robot_of = np.repeat(np.arange(self.num_robots), np.diff(self._offsets))
        self._run_end = straight_runs(self._kind, self._heading, self._robot_of)
        self._first = self._offsets[:-1]
        self._last = self._offsets[1:]
        counts = np.diff(self._offsets)
        self._start_positions = self._goal_pos.copy()
        has = counts > 0
        self._start_positions[has] = start_pos[self._first[has]]
        self.tracker = self._make_tracker(adg)  # the releases, fed by the compiled step
        self._releases = self.tracker.kernel_state
        self._released_end = self._releases[K_RELEASED_END]
        self._last_is_move = np.zeros(self.num_robots, dtype=bool)
        self._last_is_move[has] = self._kind[self._last[has] - 1] == MOVE
        self._completed = np.zeros(max(len(self._kind), 1), dtype=np.int64)
        self._no_actions = np.zeros(0, dtype=np.int64)
        self._params = kernel_params(
            self.robot, self.stall_distance, self.overshoot_tolerance, self.profile
        )
