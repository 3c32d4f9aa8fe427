"""The step-able ADG executor: robots of a world driven through their ADG actions.

:class:`ADGExecutor` drives every robot of a :class:`~mapf_gym.sim.World` through its ADG
actions, one control step at a time.

Each robot executes every released action ahead of it. Consecutive released straight moves
form one drive segment that the robot drives without stopping; the motion controller's
speed profile stops it exactly at the segment's end (the end of what is released) unless the
segment is extended first. The robot stops for turns and at its goal. A move (to an edge
midpoint or a cell centre) is confirmed as complete as soon as the robot's centre, projected
onto the drive direction, passes the move's end point; a turn once the controller reports it
done. Completions reach the other robots' releases after the communication latency of the
uncertainty model (the robot itself carries on at once).

The per-step work is vectorised over robots: only robots whose state changes (an action
completed, new actions released, waiting to come to rest before a turn) are re-planned,
with numpy over just those robots.

Policy hook: :meth:`ADGExecutor.step` accepts a per-robot ``speed_scale`` (multiplies the
commanded linear and angular speeds) and a ``hold`` mask (a held robot is commanded to
stop, braking within its deceleration limit, and resumes its ADG actions once released from
the hold). Neither can make a robot execute an action the ADG has not released.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from mapf_gym.aliases import HEADING_ANGLES
from mapf_gym.errors import ConfigError
from mapf_gym.execution.release import ReleaseState
from mapf_gym.execution.segments import (
    HEADING_UNITS,
    MOVE,
    TURN,
    check_actions,
    count_passed,
    straight_runs,
)
from mapf_gym.execution.stall import describe_stall
from mapf_gym.sim.trajectory import Trajectory

# Controller modes (``mapf_gym.sim``): kept as plain ints so this module imports cheaply.
_HOLD, _TURN, _DRIVE = 0, 1, 2


def _controller_modes() -> tuple[int, int, int]:
    """The HOLD, TURN and DRIVE mode codes of :mod:`mapf_gym.sim`."""
    from mapf_gym import sim

    return int(sim.HOLD), int(sim.TURN), int(sim.DRIVE)


def adg_edges(adg: Any) -> tuple[np.ndarray, np.ndarray]:
    """Cross-robot dependency edges ``(src, dst)`` (global action indices) of an ADG."""
    return np.asarray(adg.type2_src, dtype=np.int64), np.asarray(adg.type2_dst, dtype=np.int64)


class ADGExecutor:
    """Executes an ADG in a world, one control step per :meth:`step`.

    Args:
        world: a :class:`mapf_gym.sim.World` with one body per ADG robot.
        adg: the :class:`mapf_gym.adg.ADG` to execute.
        controller: a :class:`mapf_gym.sim.MotionController` for the same robots.
        uncertainty: an uncertainty model (``mapf_gym.sim.uncertainty``) or ``None``.
        rng: the random generator the uncertainty model draws from (required when
            ``uncertainty`` is given).
        stall_time: seconds without progress (no action completed and no robot moved more
            than ``stall_distance``) after which execution ends as ``"stalled"``.
        stall_distance: metres a robot must move to count as progress.
        max_time: simulated seconds after which execution ends as ``"timeout"``.
        record_rate: trajectory samples per simulated second, or ``None`` not to record.

    Observable state (read-only arrays, ``[N]`` unless stated): ``current`` (next local
    action of each robot), ``released`` (one past the last released local action),
    ``num_actions``, ``finished``, ``finish_times`` (s, ``nan`` until finished), ``mode``
    (controller mode), ``targets`` (``[N, 2]`` m), ``time`` (s), ``status`` (``None``
    while running).
    """

    def __init__(
        self,
        world: Any,
        adg: Any,
        controller: Any,
        uncertainty: Any = None,
        rng: np.random.Generator | None = None,
        *,
        stall_time: float = 60.0,
        stall_distance: float = 0.05,
        max_time: float | None = None,
        record_rate: float | None = None,
    ):
        if uncertainty is not None and rng is None:
            raise ConfigError("an uncertainty model needs an explicit rng")
        if not stall_time > 0 or not stall_distance > 0:
            raise ConfigError(
                f"stall_time and stall_distance must be positive, got {stall_time}, "
                f"{stall_distance}"
            )
        if record_rate is not None and not record_rate > 0:
            raise ConfigError(f"record_rate must be positive, got {record_rate}")
        self.world, self.adg, self.controller = world, adg, controller
        self.uncertainty, self.rng = uncertainty, rng
        self.robot = world.robot
        self.stall_time, self.stall_distance = float(stall_time), float(stall_distance)
        self.record_rate = record_rate
        self._hold_mode, self._turn_mode, self._drive_mode = _controller_modes()
        self._setup_adg(adg)
        self.max_time = float(max_time) if max_time is not None else self._default_max_time()
        if not self.max_time > 0:
            raise ConfigError(f"max_time must be positive, got {max_time}")
        self.reset()

    # ---- set-up -------------------------------------------------------------------------

    def _setup_adg(self, adg: Any) -> None:
        self.num_robots = int(adg.num_robots)
        self._offsets = np.asarray(adg.offsets, dtype=np.int64)
        self._kind = np.asarray(adg.kind, dtype=np.int64)
        self._heading = np.asarray(adg.heading, dtype=np.int64)
        self._end_pos = np.asarray(adg.end_pos, dtype=np.float64).reshape(-1, 2)
        start_pos = np.asarray(adg.start_pos, dtype=np.float64).reshape(-1, 2)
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
        robot_of = np.repeat(np.arange(self.num_robots), np.diff(self._offsets))
        self._run_end = straight_runs(self._kind, self._heading, robot_of)
        self._first = self._offsets[:-1]
        self._last = self._offsets[1:]
        counts = np.diff(self._offsets)
        self._start_positions = self._goal_pos.copy()
        has = counts > 0
        self._start_positions[has] = start_pos[self._first[has]]
        self._releases = ReleaseState(self._offsets, *adg_edges(adg))
        self._last_is_move = np.zeros(self.num_robots, dtype=bool)
        self._last_is_move[has] = self._kind[self._last[has] - 1] == MOVE

    def _default_max_time(self) -> float:
        """A generous time limit: 20 times the longest solo rest-to-rest run, plus 10 min."""
        r = self.robot
        cost = np.where(self._kind == TURN, r.quarter_turns_time(1), 0.0)
        moves = self._kind == MOVE
        dist = np.linalg.norm(self._end_pos - np.asarray(self.adg.start_pos).reshape(-1, 2), axis=1)
        cost[moves] = [r.straight_time(d) for d in dist[moves].tolist()] if moves.any() else []
        per_robot = np.add.reduceat(cost, self._first) if len(cost) else np.zeros(0)
        per_robot = per_robot[np.diff(self._offsets) > 0] if len(cost) else per_robot
        longest = float(per_robot.max()) if len(per_robot) else 0.0
        return 600.0 + 20.0 * longest

    def reset(self) -> None:
        """Put every robot back on its start pose and forget all progress."""
        n = self.num_robots
        angles = HEADING_ANGLES[self._start_headings].astype(np.float64)
        self.world.reset(self._start_positions.copy(), angles)
        self.controller.reset()
        if self.uncertainty is not None:
            self.uncertainty.reset(self.rng, n)
        self._latency = self.uncertainty is not None and _has_latency(self.uncertainty)
        self._releases.reset()
        self._cur = self._first.copy()
        self._seg_end = np.full(n, -1, dtype=np.int64)
        self._dir = np.zeros((n, 2))
        self._mode = np.full(n, self._hold_mode, dtype=np.int8)
        self._target_pos = self._start_positions.copy()
        self._target_angle = angles.copy()
        self._settle = np.zeros(n, dtype=bool)
        self._finished = np.zeros(n, dtype=bool)
        self._finish_times = np.full(n, math.nan)
        self._q_due = np.zeros(0)
        self._q_act = np.zeros(0, dtype=np.int64)
        self._steps = 0
        self._status: str | None = None
        self._message = ""
        self._stalled: tuple[int, ...] = ()
        self._anchor = self._start_positions.copy()
        self._last_progress = 0.0
        self._samples: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
        self._next_sample = 0.0
        self._replan(np.arange(n))
        self._check_finished()
        self._record(force=True)
        if self._finished.all():
            self._status = "completed"

    # ---- the control step ---------------------------------------------------------------

    def step(self, speed_scale: np.ndarray | None = None, hold: np.ndarray | None = None) -> bool:
        """Simulate one control step; returns True once the execution has ended.

        Args:
            speed_scale: optional float array ``[N]`` in ``[0, 1]`` multiplying each robot's
                commanded linear and angular speed (a learned policy's slow-down).
            hold: optional bool array ``[N]``; held robots are commanded to stop this step.
        """
        if self._status is not None:
            return True
        w = self.world
        mode = self._mode
        if hold is not None:
            mode = np.where(np.asarray(hold, dtype=bool), np.int8(self._hold_mode), mode)
        v_cmd, w_cmd = self.controller.command(
            w.positions, w.angles, w.speeds, mode, self._target_pos, self._target_angle
        )
        if speed_scale is not None:
            scale = np.clip(np.asarray(speed_scale, dtype=np.float64), 0.0, 1.0)
            v_cmd, w_cmd = v_cmd * scale, w_cmd * scale
        if self.uncertainty is not None:
            v_cmd, w_cmd = self.uncertainty.apply(w.time, self.robot.control_dt, v_cmd, w_cmd)
        w.step(v_cmd, w_cmd)
        self._steps += 1
        progressed = self._update()
        self._check_finished()
        self._record()
        self._check_end(progressed)
        return self._status is not None

    def _update(self) -> bool:
        """Confirm passed actions, deliver completions, re-plan changed robots."""
        w = self.world
        pos = w.positions
        changed = [np.flatnonzero(self._settle)]
        done_actions = []
        driving = np.flatnonzero(self._seg_end >= 0)
        if len(driving):
            cur = self._cur[driving]
            k = count_passed(
                pos[driving],
                cur,
                self._seg_end[driving],
                self._end_pos,
                self._dir[driving],
                self.robot.position_tolerance,
            )
            hit = k > 0
            if hit.any():
                robots, cur, k = driving[hit], cur[hit], k[hit]
                offs = np.arange(int(k.sum())) - np.repeat(np.cumsum(k) - k, k)
                done_actions.append(np.repeat(cur, k) + offs)
                self._cur[robots] += k
                changed.append(robots)
        turning = np.flatnonzero(self._mode == self._turn_mode)
        if len(turning):
            ok = self.controller.turned(
                w.angles[turning], w.angular_speeds[turning], self._target_angle[turning]
            )
            robots = turning[np.asarray(ok, dtype=bool)]
            if len(robots):
                done_actions.append(self._cur[robots].copy())
                self._cur[robots] += 1
                self._mode[robots] = self._hold_mode
                changed.append(robots)
        completed = np.concatenate(done_actions) if done_actions else np.zeros(0, np.int64)
        changed.append(self._deliver(completed))
        idx = np.unique(np.concatenate(changed))
        if len(idx):
            self._replan(idx)
        return len(completed) > 0

    def _deliver(self, completed: np.ndarray) -> np.ndarray:
        """Pass completions to the release state now or after the latency.

        Returns the robots whose releases grew.
        """
        if not self._latency:
            return self._releases.deliver(completed)
        t = self.world.time
        if len(completed):
            delay = np.asarray(self.uncertainty.release_delay(len(completed)), dtype=np.float64)
            self._q_due = np.concatenate([self._q_due, t + np.maximum(delay, 0.0)])
            self._q_act = np.concatenate([self._q_act, completed])
        if not len(self._q_due):
            return np.zeros(0, dtype=np.int64)
        due = self._q_due <= t + 1e-12
        if not due.any():
            return np.zeros(0, dtype=np.int64)
        acts = self._q_act[due]
        self._q_due, self._q_act = self._q_due[~due], self._q_act[~due]
        return self._releases.deliver(acts)

    def _replan(self, idx: np.ndarray) -> None:
        """Choose mode and target of robots ``idx`` from their next action and releases."""
        cur = self._cur[idx]
        rel = self._releases.released_end[idx]
        rel = np.maximum(rel, cur)  # own completions may run ahead of late deliveries
        self._seg_end[idx] = -1
        self._settle[idx] = False
        done = cur >= self._last[idx]
        ready = ~done & (cur < rel)
        safe_cur = np.minimum(cur, max(len(self._kind) - 1, 0))
        is_move = ready & (self._kind[safe_cur] == MOVE) if len(self._kind) else ready
        is_turn = ready & ~is_move
        waiting = ~done & ~ready
        # Finished their actions: drive onto the goal (after a move) or hold (after a turn).
        d = idx[done]
        goal_drive = d[self._last_is_move[d]]
        self._mode[goal_drive] = self._drive_mode
        self._target_pos[goal_drive] = self._goal_pos[goal_drive]
        self._mode[d[~self._last_is_move[d]]] = self._hold_mode
        # Waiting for a release: keep settling onto the last drive target, or hold.
        wt = idx[waiting]
        self._mode[wt[self._mode[wt] != self._drive_mode]] = self._hold_mode
        # Released straight moves: one drive segment up to the end of what is released.
        m, mc = idx[is_move], cur[is_move]
        if len(m):
            seg_end = np.minimum(self._run_end[mc], rel[is_move] - 1)
            self._seg_end[m] = seg_end
            self._dir[m] = HEADING_UNITS[self._heading[mc]]
            self._target_pos[m] = self._end_pos[seg_end]
            self._mode[m] = self._drive_mode
        # Released turns: come to rest on the drive target first, then turn in place.
        t, tc = idx[is_turn], cur[is_turn]
        if len(t):
            moving = self._mode[t] == self._drive_mode
            if moving.any():
                tm = t[moving]
                w = self.world
                rest = np.asarray(
                    self.controller.at_target(w.positions[tm], w.speeds[tm], self._target_pos[tm]),
                    dtype=bool,
                )
                self._settle[tm[~rest]] = True
                ready_turn = np.ones(len(t), dtype=bool)
                ready_turn[np.flatnonzero(moving)[~rest]] = False
                t, tc = t[ready_turn], tc[ready_turn]
            self._mode[t] = self._turn_mode
            self._target_angle[t] = HEADING_ANGLES[self._heading[tc]]

    # ---- finishing, recording, ending ---------------------------------------------------

    def _check_finished(self) -> None:
        """Mark robots finished once their last action is done and they rest at the goal."""
        cand = np.flatnonzero(~self._finished & (self._cur >= self._last))
        if not len(cand):
            return
        w = self.world
        rest = np.asarray(
            self.controller.at_target(w.positions[cand], w.speeds[cand], self._goal_pos[cand]),
            dtype=bool,
        )
        done = cand[rest]
        if len(done):
            self._finished[done] = True
            self._finish_times[done] = w.time
            self._mode[done] = self._hold_mode

    def _record(self, force: bool = False) -> None:
        if self.record_rate is None:
            return
        t = self.world.time
        if not force and t + 1e-9 < self._next_sample:
            return
        w = self.world
        self._samples.append(
            (
                t,
                np.array(w.positions, dtype=np.float32),
                np.array(w.angles, dtype=np.float32),
                self._finished.copy(),
            )
        )
        self._next_sample = t + 1.0 / self.record_rate

    def _check_end(self, progressed: bool) -> None:
        w = self.world
        if self._finished.all():
            self._status = "completed"
            self._record(force=True)
            return
        moved = np.abs(w.positions - self._anchor).max(axis=1, initial=0.0)
        if progressed or (len(moved) and moved.max() > self.stall_distance):
            self._anchor = np.array(w.positions, dtype=np.float64)
            self._last_progress = w.time
        elif w.time - self._last_progress >= self.stall_time:
            self._status = "stalled"
        if self._status is None and w.time >= self.max_time - 1e-9:
            self._status = "timeout"
        if self._status is not None:
            self._stalled, self._message = describe_stall(self, self._status)
            self._record(force=True)

    # ---- observable state ---------------------------------------------------------------

    @property
    def time(self) -> float:
        """Simulated time, seconds."""
        return float(self.world.time)

    @property
    def status(self) -> str | None:
        """``None`` while running, else ``"completed"``, ``"stalled"`` or ``"timeout"``."""
        return self._status

    @property
    def message(self) -> str:
        """How the execution ended (empty while running or when completed)."""
        return self._message

    @property
    def stalled_robots(self) -> tuple[int, ...]:
        """Robots found stuck when the execution stalled or timed out."""
        return self._stalled

    @property
    def steps(self) -> int:
        """Control steps simulated since :meth:`reset`."""
        return self._steps

    @property
    def num_actions(self) -> np.ndarray:
        """Number of ADG actions of each robot, ``[N]``."""
        return np.diff(self._offsets)

    @property
    def current(self) -> np.ndarray:
        """Local index of each robot's next action (== its action count once done), ``[N]``."""
        return self._cur - self._first

    @property
    def released(self) -> np.ndarray:
        """One past each robot's last released local action, ``[N]``."""
        return np.maximum(self._releases.released_end, self._cur) - self._first

    @property
    def progress(self) -> np.ndarray:
        """Fraction of its actions each robot has completed, ``[N]`` in [0, 1]."""
        n = self.num_actions
        return np.where(n > 0, self.current / np.maximum(n, 1), 1.0)

    @property
    def finished(self) -> np.ndarray:
        """Whether each robot has finished, ``[N]`` bool."""
        return self._finished.copy()

    @property
    def finish_times(self) -> np.ndarray:
        """Finish time of each robot, seconds (``nan`` until it finishes), ``[N]``."""
        return self._finish_times.copy()

    @property
    def mode(self) -> np.ndarray:
        """Controller mode of each robot (``mapf_gym.sim.HOLD``/``TURN``/``DRIVE``), ``[N]``."""
        return self._mode.copy()

    @property
    def targets(self) -> np.ndarray:
        """Current drive target of each robot, metres, ``[N, 2]``."""
        return self._target_pos.copy()

    def waiting_on(self, robot: int) -> list[tuple[int, int]]:
        """``(robot, local action)`` pairs whose completion ``robot``'s next action awaits."""
        cur = int(self._cur[robot])
        if cur >= int(self._last[robot]) or cur < int(self._releases.released_end[robot]):
            return []
        robot_of = np.searchsorted(self._offsets, np.arange(len(self._kind)), side="right") - 1
        return [
            (int(robot_of[a]), int(a - self._offsets[robot_of[a]]))
            for a in self._releases.waiting_on(cur)
        ]

    def trajectory(self) -> Trajectory | None:
        """The recorded motion (``None`` when not recording)."""
        if self.record_rate is None or not self._samples:
            return None
        times = np.array([s[0] for s in self._samples])
        keep = np.concatenate([[True], np.diff(times) > 1e-12])
        samples = [s for s, k in zip(self._samples, keep) if k]
        goals = np.floor(self._goal_pos / self.robot.cell_size).astype(np.int64)
        return Trajectory(
            np.array([s[0] for s in samples]),
            np.stack([s[1] for s in samples]),
            np.stack([s[2] for s in samples]),
            self.robot.radius,
            goals,
            np.stack([s[3] for s in samples]),
        )


def _has_latency(model: Any) -> bool:
    """Whether an uncertainty model delays releases (it has a non-trivial release_delay)."""
    probe = getattr(model, "has_latency", None)
    if probe is not None:
        return bool(probe() if callable(probe) else probe)
    return hasattr(model, "release_delay")
