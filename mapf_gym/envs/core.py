"""The array core both env views share: episodes, actions, rewards and endings for N robots.

:class:`ExecutionCore` holds the executor (the only place execution and physics happen)
and turns per-robot action arrays into control steps, and the execution's state into
observation, reward and ending arrays. The PettingZoo and Gymnasium classes only convert
between these arrays and their own conventions.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np
from numba import njit

from mapf_gym.envs.config import EnvConfig
from mapf_gym.envs.episode import EpisodeSource, load_grid
from mapf_gym.envs.observations import ObservationLayout, Observer
from mapf_gym.envs.order import OrderMode
from mapf_gym.errors import ConfigError
from mapf_gym.execution.protocol import Executor
from mapf_gym.execution.runner import collect_result, resolve_robot
from mapf_gym.maps.instance import Instance
from mapf_gym.plan.types import Plan

#: Which ending of the executor truncates the episode, and the name infos give it.
TRUNCATIONS = {"timeout": "time_limit", "stalled": "stall"}


@njit(cache=True)
def _account(  # pragma: no cover - compiled
    t0, t1, ft, contacts, seen, penalty, cur, rel, fin, blocked, since, ret, rewards, waiting
):
    """One decision's rewards and waiting times, in place (see ``ExecutionCore._rewards``).

    Each robot: ``-(seconds unfinished in [t0, t1])`` minus ``penalty`` per new contact
    (``seen``: contacts already charged, updated), added to ``ret``; ``waiting``: seconds
    its next action has waited for a release (``blocked``, ``since`` updated).
    """
    for i in range(len(ft)):
        until = t1 if np.isnan(ft[i]) else min(ft[i], t1)
        r = -max(until - t0, 0.0)
        r -= penalty * (contacts[i] - seen[i])
        seen[i] = contacts[i]
        ret[i] += r
        rewards[i] = r
        b = cur[i] >= rel[i] and not fin[i]
        if b and not blocked[i]:
            since[i] = t1
        waiting[i] = t1 - since[i] if b else 0.0
        blocked[i] = b


def _num(x: float) -> float | None:
    """``x`` as a float, ``None`` for nan (unfinished)."""
    return None if math.isnan(x) else float(x)


class ExecutionCore:
    """N robots executing a plan per episode, driven by per-robot action arrays.

    Args:
        cfg: the env's options.
    """

    def __init__(self, cfg: EnvConfig):
        self.cfg = cfg
        self.robot = resolve_robot(cfg.robot)
        self.grid = load_grid(cfg)
        if not math.isclose(self.grid.cell_size, self.robot.cell_size):
            raise ConfigError(
                f"map cell size {self.grid.cell_size} m differs from the robot's "
                f"{self.robot.cell_size} m"
            )
        self.source = EpisodeSource(cfg, self.grid)
        self.num_robots = cfg.num_robots
        self.layout = ObservationLayout(
            cfg.neighbours, float(cfg.neighbour_radius), cfg.patch_radius,
            float(max(self.grid.width, self.grid.height)), float(cfg.num_robots),
            float(cfg.max_time if cfg.max_time is not None else 1e6),
        )  # fmt: skip
        self.observer = Observer(self.layout, self.grid, self.robot)
        self.order: OrderMode | None = None  # the order mode's claims, fields and masks
        if cfg.action_mode == "order":
            self.order = OrderMode(self.layout, self.robot)
            self.layout = self.order.layout
        self.executor: Executor | None = None
        self.instance: Instance | None = None
        self.plan: Plan | None = None
        self.episode_seed = 0
        self.dt = self.robot.control_dt

    # ---- episodes -------------------------------------------------------------------

    def reset(self, rng: np.random.Generator, options: dict[str, Any] | None) -> list[dict]:
        """Start an episode; returns the per-robot reset infos (ADG features, plan facts)."""
        from mapf_gym.adg import build_adg

        options = dict(options or {})
        unknown = sorted(set(options) - {"plan", "instance"})
        if unknown:
            warnings.warn(
                f"reset options {unknown} are not used (known: 'instance', 'plan')",
                UserWarning,
                stacklevel=3,
            )
        inst = self.source.instance(rng, options.get("instance"))
        plan_seed, self.episode_seed = (int(s) for s in rng.integers(0, 2**31 - 1, size=2))
        plan, facts = self.source.plan(inst, plan_seed, options.get("plan"))
        adg = build_adg(plan, inst, split_moves=self.cfg.split_moves)
        self._start(adg, plan, inst)
        features = dict(adg.features())
        facts["episode_seed"] = self.episode_seed
        self.plan_facts = facts  # with the planner's wall-clock plan_time (not in infos)
        same = {k: v for k, v in facts.items() if k != "plan_time"}
        return [{**features, **same, "robot": i} for i in range(self.num_robots)]

    def _start(self, adg: Any, plan: Plan, inst: Instance) -> None:
        """Load the plan into the executor (built on the first episode)."""
        cfg = self.cfg
        if self.executor is None:
            from mapf_gym.execution.runner import make_executor

            options = dict(cfg.executor_options)
            if self.order is not None:
                options = self.order.options(options)
            self.executor = make_executor(
                plan, inst, self.robot, cfg.uncertainty, self.episode_seed, adg=adg,
                stall_time=cfg.stall_time, max_time=cfg.max_time, **options,
            )  # fmt: skip
            if self.order is not None:
                self.order.check(self.executor)
            self.executor.warm_up()
        else:
            self.executor.load(adg, seed=self.episode_seed)
        self.instance, self.plan = inst, plan
        n = self.num_robots
        c = self.robot.cell_size
        self.goals = np.asarray(inst.goals, dtype=np.float64) + 0.5  # [N, 2] cell centres
        self.goal_pos = self.goals * c
        self._contacts = np.zeros(n, dtype=np.int64)
        self._num_actions = self.executor.num_actions  # constant in an episode
        self._wait_since = np.zeros(n)
        self._waiting = np.zeros(n)
        self._blocked = np.zeros(n, dtype=bool)
        self.episode_return = np.zeros(n)
        self._update_waiting()

    # ---- stepping ---------------------------------------------------------------------

    def apply(self, mode: str, actions: np.ndarray, live: np.ndarray) -> np.ndarray:
        """Run ``decision_steps`` control steps under the actions; returns ``[N]`` rewards.

        Args:
            mode: the action mode.
            actions: hold or order (claims) ``[N]`` bool, speed ``[N]`` float64 in [0, 1],
                or velocity ``[N, 2]`` float64 in [-1, 1] (checked by the caller).
            live: ``[N]`` bool, robots whose agent is still in the episode (the others
                keep going on with their ADG in hold and speed modes and stop in velocity).
        """
        ex = self.executor
        t0 = ex.time
        if mode == "velocity":
            r = self.robot
            v = np.clip(actions[:, 0], 0.0, 1.0) * r.max_speed * live
            w = actions[:, 1] * r.max_angular_speed * live
            for _ in range(self.cfg.decision_steps):
                if ex.drive(v, w):
                    break
        else:
            if mode == "order":  # claims first, then the decision's steps (no hold, no slow-down)
                self.order.apply(ex, actions & live)
            hold = actions if mode == "hold" else None
            scale = actions if mode == "speed" else None
            for _ in range(self.cfg.decision_steps):
                if ex.step_unchecked(scale, hold):
                    break
        return self._rewards(t0)

    def _rewards(self, t0: float) -> np.ndarray:
        """``-dt`` per control step each robot spent unfinished, minus contact penalties."""
        ex = self.executor
        rewards, self._waiting = np.empty(self.num_robots), np.empty(self.num_robots)
        _account(
            t0, ex.time, ex.finish_times, ex.world.contacts_per_robot, self._contacts,
            float(self.cfg.contact_penalty), ex.current, ex.released, ex.finished,
            self._blocked, self._wait_since, self.episode_return, rewards, self._waiting,
        )  # fmt: skip
        return rewards

    def _update_waiting(self) -> None:
        ex = self.executor
        blocked = (ex.current >= ex.released) & ~ex.finished
        started = blocked & ~self._blocked
        self._wait_since[started] = ex.time
        self._waiting = np.where(blocked, ex.time - self._wait_since, 0.0)
        self._blocked = blocked

    def observe(self) -> np.ndarray:
        """``[N, size]`` float32 observations now (with the order fields in ``order`` mode)."""
        obs = self.observer.observe(self.executor, self.goals, self._waiting, self._num_actions)
        return obs if self.order is None else self.order.observe(self.executor, obs)

    @property
    def truncation(self) -> str | None:
        """``"time_limit"`` or ``"stall"`` once the episode is truncated, else ``None``."""
        return TRUNCATIONS.get(self.executor.status)

    @property
    def completed(self) -> bool:
        """Whether every robot has finished."""
        return self.executor.status == "completed"

    def end_infos(self) -> list[dict[str, Any]]:
        """Per-robot infos at the episode's end: the ExecutionResult figures.

        ``aet``, ``makespan`` and ``finish_time`` are ``None`` when not every robot (or that
        robot) finished, as in :meth:`ExecutionResult.to_dict`.
        """
        res = collect_result(self.executor, wall_time=0.0, seed=self.episode_seed)
        common = {
            "aet": _num(res.aet), "makespan": _num(res.makespan), "status": res.status,
            "contacts": int(res.contacts), "wall_contacts": int(res.wall_contacts),
            "min_separation": float(res.min_separation), "message": res.message,
            "truncation": self.truncation,
        }  # fmt: skip
        ft = res.finish_times.tolist()
        return [{**common, "finish_time": _num(ft[i])} for i in range(self.num_robots)]

    def render_frame(self) -> np.ndarray:
        """An RGB frame of the robots now, ``[H, W, 3]`` uint8."""
        from mapf_gym.render import FrameRenderer

        if getattr(self, "_renderer_goals", None) is not self.goals:
            goals = np.asarray(self.instance.goals, dtype=np.int64)
            self._renderer = FrameRenderer(self.grid, self.robot.radius, goals=goals)
            self._renderer_goals = self.goals
        w = self.executor.world
        return self._renderer.render(w.positions, w.angles, self.executor.finished)

    def render_text(self) -> str:
        """The map as text: ``@`` blocked, ``.`` free, robots as ``0-9a-z`` (upper: finished)."""
        rows = [list(r) for r in self.grid.to_ascii().splitlines()]
        cells = np.floor(self.executor.world.positions / self.robot.cell_size).astype(int)
        done = self.executor.finished
        for i, (x, y) in enumerate(cells.tolist()):
            if 0 <= y < len(rows) and 0 <= x < len(rows[y]):
                ch = "0123456789abcdefghijklmnopqrstuvwxyz"[i % 36]
                rows[y][x] = ch.upper() if done[i] else ch
        head = f"t = {self.executor.time:.1f} s, {int(done.sum())}/{self.num_robots} finished"
        return head + "\n" + "\n".join("".join(r) for r in rows) + "\n"
