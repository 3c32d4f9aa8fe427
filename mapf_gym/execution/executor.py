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

An execution :class:`~mapf_gym.execution.profile.Profile` (``profile=``) changes that:
``testbed`` robots fetch releases only every few steps, confirm the last move of a drive at
rest, and turn through consecutive turns at once (:mod:`mapf_gym.execution.profile`).

The per-step work is one compiled pass over the robots (:mod:`mapf_gym.execution.kernels`):
only robots whose state changes (an action completed, new actions released, waiting to come
to rest before a turn) are re-planned, and releases are kept by the ADG's
:class:`~mapf_gym.adg.ADGTracker` (``adg.tracker()``), whose completions the kernel delivers
through :func:`~mapf_gym.adg.tracker_kernels.deliver_kernel` without a Python call per
completion. With latency, the tracker learns of a completion when it is delivered.

Policy hook: :meth:`ADGExecutor.step` accepts a per-robot ``speed_scale`` (multiplies the
commanded linear and angular speeds) and a ``hold`` mask (a held robot is commanded to
stop, braking within its deceleration limit, and resumes its ADG actions once released from
the hold). Neither can make a robot execute an action the ADG has not released.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from mapf_gym.aliases import HEADING_ANGLES
from mapf_gym.errors import ConfigError, ExecutionError
from mapf_gym.execution import kernels as K
from mapf_gym.execution.hook import PolicyInput
from mapf_gym.execution.latency import LatencyQueue, has_latency
from mapf_gym.execution.loading import PlanArrays
from mapf_gym.execution.observe import ExecutorState
from mapf_gym.execution.profile import Profile
from mapf_gym.execution.setup import (
    check_options,
    controller_modes,
    world_for,
)
from mapf_gym.execution.stall import describe_stall, unfinish
from mapf_gym.execution.warmup import warm_up_kernels
from mapf_gym.seeding import np_random

if TYPE_CHECKING:  # pragma: no cover
    from mapf_gym.adg.tracker import ADGTracker
    from mapf_gym.execution.protocol import ActionGraph, Controller, PhysicsWorld
    from mapf_gym.seeding import Seed
    from mapf_gym.sim.uncertainty import Uncertainty


class ADGExecutor(PlanArrays, PolicyInput, ExecutorState):
    """Executes an ADG in a world, one control step per :meth:`step`.

    Implements the :class:`~mapf_gym.execution.protocol.Executor` protocol.

    Args:
        world: a :class:`mapf_gym.sim.World` (any
            :class:`~mapf_gym.execution.protocol.PhysicsWorld`); the executor places one body
            per ADG robot at every :meth:`reset`.
        adg: the :class:`mapf_gym.adg.ADG` to execute (any
            :class:`~mapf_gym.execution.protocol.ActionGraph`); :meth:`load` swaps it later.
        controller: a :class:`mapf_gym.sim.MotionController` for the ADG's robots.
        uncertainty: ``None`` for the world's own model (the world applies it to the motion;
            the executor uses its release latency), or the world's model or the template
            the world copied. A model given for a world without one is not attached to that
            world (the executor never changes the objects it is given): the executor runs on
            a new :class:`~mapf_gym.sim.World` like it (same grid, robot and separation
            horizon) carrying a copy of the model, which :attr:`world` then is. Either way
            :attr:`uncertainty` is the world's own copy, so executors built from one model
            object are independent.
        rng: the random generator the uncertainty model draws from (required when there is
            an uncertainty model); every :meth:`reset` continues its stream, unless given a
            ``seed`` (``reset(seed=s)`` is ``ex.rng = np.random.default_rng(s); ex.reset()``,
            and reproduces a fresh ``make_executor(..., seed=s)`` run exactly).
        stall_time: seconds without progress (no action completed and no driven robot, i.e.
            one with a commanded speed, moved more than ``stall_distance``; robots merely
            pushed around by disturbances do not count) after which execution ends as
            ``"stalled"``. Time in which the policy hook holds back a robot that has work
            to do does not count (see :meth:`step`).
        stall_distance: metres a robot must move to count as progress.
        overshoot_tolerance: metres a robot may come to rest beyond a drive target (e.g. with
            speed noise; robots never reverse) and still count as on it, before a turn or at
            its goal. Within ``robot.position_tolerance`` of the target always counts.
        max_time: simulated seconds after which execution ends as ``"timeout"`` (default:
            generous, from each loaded plan's length).
        record_rate: trajectory samples per simulated second, or ``None`` not to record.
        profile: the execution profile (a :class:`~mapf_gym.execution.profile.Profile` or
            its name): release polling, confirmation at rest, merged turns, and the
            tolerances of ``profile.effective_robot(world.robot)``. The world's robot and the
            controller's law are not changed: :func:`~mapf_gym.execution.make_executor`
            builds them for the profile.
        goals: ``[N, 2]`` goal cells ``(x, y)`` of the instance: a robot finishes only at rest
            on its goal, so one whose plan ends elsewhere never finishes (the run ends as
            stalled, naming it). ``None``: the last cell of each robot's plan is its goal.

    Raises:
        ConfigError: on a parameter out of range, an uncertainty model without ``rng``, a
            model other than the world's, or a controller for another number of robots.

    Observable state (read-only arrays, ``[N]`` unless stated): ``current`` (next local
    action of each robot), ``released`` (one past the last released local action),
    ``num_actions``, ``finished``, ``finish_times`` (s, ``nan`` until finished), ``mode``
    (controller mode), ``targets`` (``[N, 2]`` m), ``changed`` (robots whose actions changed
    in the last step), ``policy_held`` (robots the last step's policy input stopped),
    ``time`` (s), ``status`` (``None`` while running). ``tracker`` is the
    :class:`~mapf_gym.adg.ADGTracker` holding the releases (read it; completing actions on
    it is the executor's job): with communication latency its ``next_action`` lags
    ``current``, as completions reach it late.
    """

    def __init__(
        self,
        world: PhysicsWorld,
        adg: ActionGraph,
        controller: Controller,
        uncertainty: Uncertainty | None = None,
        rng: np.random.Generator | None = None,
        *,
        stall_time: float = 60.0,
        stall_distance: float = 0.05,
        overshoot_tolerance: float = 0.25,
        max_time: float | None = None,
        record_rate: float | None = None,
        profile: Profile | str = "ideal",
        goals: np.ndarray | None = None,
    ):
        self.profile = Profile.named(profile)
        world = world_for(world, uncertainty)
        uncertainty = world.uncertainty
        if uncertainty is not None and rng is None:
            raise ConfigError("an uncertainty model needs an explicit rng")
        check_options(stall_time, stall_distance, overshoot_tolerance, record_rate, max_time)
        if int(controller.num_robots) != int(adg.num_robots):
            raise ConfigError(
                f"the controller is for {controller.num_robots} robots but the ADG has "
                f"{adg.num_robots}"
            )
        self.world, self.controller = world, controller
        self.uncertainty, self.rng = uncertainty, rng
        self.robot = world.robot
        self.stall_time, self.stall_distance = float(stall_time), float(stall_distance)
        self.overshoot_tolerance = float(overshoot_tolerance)
        self.record_rate = record_rate
        self._max_time_arg = None if max_time is None else float(max_time)
        self._hold_mode, self._turn_mode, self._drive_mode = controller_modes()
        self._goals = goals
        self._load(adg)
        self.reset()

    # ---- loading a plan -----------------------------------------------------------------

    def load(
        self,
        adg: ActionGraph,
        *,
        seed: Seed | None = None,
        controller: Controller | None = None,
        goals: np.ndarray | None = None,
    ) -> None:
        """Execute another plan from now on, in the same world, and reset (see :meth:`reset`).

        The ADG may have another number of robots; the world places them at the reset.

        Args:
            adg: the new plan's ADG (on the world's map).
            seed: as for :meth:`reset`.
            controller: a controller for the new ADG's robots; default: the current one when
                it has as many robots, else a new one of the same class for the robot model.
            goals: the new instance's goal cells (see the class docstring); ``None``: the last
                cell of each robot's plan.

        Raises:
            ExecutionError: if the ADG's actions are malformed (naming the robot).
            ConfigError: on a bad seed.
        """
        rng = None if seed is None else np_random(seed)  # checked before anything changes
        self._goals = goals
        self._load(adg, controller)
        self.reset(rng)

    def warm_up(self) -> None:
        """Compile the numba kernels of ADG building and execution now (once per process).

        Runs a one-robot plan on a tiny private world, so the first episode runs at full
        speed; this executor's state is not touched. Kernels are also cached on disk.
        """
        warm_up_kernels(ADGExecutor)

    def _make_tracker(self, adg: ActionGraph) -> ADGTracker:
        """The release bookkeeping of a plan (executors on other graphs override this)."""
        return adg.tracker()

    def reset(self, seed: Seed | None = None, *, adg: ActionGraph | None = None) -> None:
        """Put every robot back on its start pose and forget all progress.

        Args:
            seed: a new seed (int >= 0) or generator for the uncertainty model's random
                stream (Gymnasium style): ``reset(seed=s)`` reproduces a fresh executor built
                with ``make_executor(..., seed=s)`` exactly. ``None`` continues :attr:`rng`.
            adg: a new plan's ADG to execute from now on (``reset(adg=g)`` is
                :meth:`load` ``(g)``); ``None`` keeps the current one.

        Raises:
            ConfigError: if ``seed`` is not an int >= 0 or a ``numpy.random.Generator``.
            ExecutionError: if a new ADG's actions are malformed (naming the robot).
        """
        if adg is not None:
            self.load(adg, seed=seed)
            return
        if seed is not None:
            self.rng = np_random(seed)
        n = self.num_robots
        angles = HEADING_ANGLES[self._start_headings].astype(np.float64)
        seed = self.rng if self.uncertainty is not None else None
        self.world.reset(self._start_positions.copy(), angles, seed=seed)
        self.controller.reset()
        self._latency = has_latency(self.uncertainty)
        self._late = LatencyQueue(self.uncertainty)
        self.tracker.reset()
        polled = self.profile.release_poll_steps > 0  # robots then know only what they fetch
        self._known = self._first.copy() if polled else self._released_end
        self._cur = self._first.copy()
        self._seg_end = np.full(n, -1, dtype=np.int64)
        self._dir = np.zeros((n, 2))
        self._mode = np.full(n, self._hold_mode, dtype=np.int8)
        self._target_pos = self._start_positions.copy()
        self._target_angle = angles.copy()
        self._settle = np.zeros(n, dtype=bool)
        self._finished = np.zeros(n, dtype=bool)
        self._finish_times = np.full(n, math.nan)
        self._steps = 0
        self._status: str | None = None
        self._message = ""
        self._stalled: tuple[int, ...] = ()
        self._anchor = self._start_positions.copy()
        self._clock.reset()
        if self._recorder is not None:
            self._recorder.clear()
        self._changed = np.zeros(n, dtype=bool)
        self._nxt = np.zeros((n, 2))
        self._nxt_idx = np.full(n, -1, dtype=np.int64)
        self._num_finished = 0
        self._replan_all()
        self._record(force=True)
        if self._num_finished == n:
            self._status = "completed"

    # ---- the control step ---------------------------------------------------------------

    def _advance(self, scale: np.ndarray | None, held: np.ndarray | None) -> bool:
        """Simulate one control step with checked policy input."""
        w = self.world
        mode = self._mode
        if held is not None:
            mode = np.where(held, np.int8(self._hold_mode), mode)
        self._clock.restrain(self._mode != self._hold_mode, self._finished, held, scale)
        v_cmd, w_cmd = self.controller.command(
            w.positions, w.angles, w.speeds, mode, self._target_pos, self._target_angle
        )
        if scale is not None:
            v_cmd, w_cmd = v_cmd * scale, w_cmd * scale
        return self._simulate(v_cmd, w_cmd, self.controller.speed_ceiling)  # stop-curve cap

    def _simulate(self, v_cmd: np.ndarray, w_cmd: np.ndarray, ceiling: np.ndarray | None) -> bool:
        """Step the world with these commands, then update the ADG bookkeeping."""
        w = self.world
        w.step(v_cmd, w_cmd, v_ceiling=ceiling)
        self._steps += 1
        late = self._late.pop_due(w.time) if self._latency else None
        if late is None:
            late = self._no_actions
        n_late = len(late)
        nc, n_fin, moved, bad = K.step_kernel(
            w.positions, w.angles, w.speeds, w.angular_speeds, float(w.time), self._anchor,
            self._cur, self._seg_end, self._dir, self._mode, self._target_pos,
            self._target_angle, self._settle, self._finished, self._finish_times,
            self._changed, self._kind, self._heading, self._end_pos, self._run_end,
            self._goal_pos, self._last_is_move, self._last, self._releases, self._known, late,
            n_late, not self._latency, self._completed, self._nxt, self._nxt_idx, self._params,
        )  # fmt: skip
        if bad >= 0:
            raise ExecutionError(f"t={w.time:.1f} s: {self.tracker.why_not_delivered(bad)}")
        poll = self.profile.release_poll_steps
        if poll and (self._steps - 1) % poll == 0:  # first at the end of step 1, then every poll
            K.fetch_releases(
                w.positions, w.speeds, self._cur, self._seg_end, self._dir, self._mode,
                self._target_pos, self._target_angle, self._settle, self._finished,
                self._kind, self._heading, self._end_pos, self._run_end, self._goal_pos,
                self._last_is_move, self._last, self._released_end, self._known, self._params,
            )  # fmt: skip
        if nc and self._latency:
            self._late.push(w.time, self._completed[:nc].copy())
        self._num_finished += n_fin
        self._unfinish_off_goal()
        self._record()
        self._check_end(nc > 0 or moved)
        return self._status is not None

    def _replan_all(self) -> None:
        """Choose every robot's mode and target from scratch (at reset)."""
        w = self.world
        self._replan(range(self.num_robots))
        self._num_finished += K.finish_check(
            w.positions, w.speeds, float(w.time), self._cur, self._last, self._goal_pos,
            self._dir, self._finished, self._finish_times, self._mode, self._seg_end,
            self._params,
        )  # fmt: skip
        self._unfinish_off_goal()

    def _replan(self, robots: Iterable[int]) -> None:
        """Choose the mode and target of these robots from their next action and releases."""
        w = self.world
        for i in robots:
            K.replan_robot(
                i, w.positions, w.speeds, self._cur, self._seg_end, self._dir, self._mode,
                self._target_pos, self._target_angle, self._settle, self._finished,
                self._kind, self._heading, self._end_pos, self._run_end, self._goal_pos,
                self._last_is_move, self._last, self._known, self._params,
            )  # fmt: skip

    # ---- finishing, recording, ending ---------------------------------------------------

    def _unfinish_off_goal(self) -> None:
        """A robot resting where its plan ends, off its goal, does not count as finished."""
        if self._off_goal is not None:
            self._num_finished -= unfinish(self._off_goal, self._finished, self._finish_times)

    def _record(self, force: bool = False) -> None:
        if self._recorder is not None:
            w = self.world
            self._recorder.sample(w.time, w.positions, w.angles, self._finished, force)

    def _check_end(self, progressed: bool) -> None:
        w = self.world
        if self._num_finished == self.num_robots:
            self._status = "completed"
            self._record(force=True)
            return
        if progressed:
            self._anchor = np.array(w.positions, dtype=np.float64)
        if self._clock.tick(progressed):
            self._status = "stalled"
        if self._status is None and w.time >= self.max_time - 1e-9:
            self._status = "timeout"
        if self._status is not None:
            self._stalled, self._message = describe_stall(self, self._status)
            self._record(force=True)
