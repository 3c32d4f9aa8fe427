"""The PettingZoo parallel environment: one agent per robot executing a MAPF plan."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from pettingzoo import ParallelEnv

from mapf_gym.envs.config import EnvConfig
from mapf_gym.envs.core import ExecutionCore
from mapf_gym.envs.rendering import Renderer
from mapf_gym.envs.spaces import agent_action_space, gather, render_modes, to_array
from mapf_gym.envs.views import CoreViews
from mapf_gym.seeding import np_random


class MAPFExecParallelEnv(CoreViews, ParallelEnv):
    """Robots executing a planned MAPF solution, one PettingZoo agent per robot.

    ## Description

    Each episode draws (or loads) a MAPF instance on the map, plans it with the planner,
    builds the plan's Action Dependency Graph (ADG) and places differential-drive disc
    robots on their starts in a pymunk world. Each robot is an agent (``robot_0``,
    ``robot_1``, ...) deciding how to execute its part: the ADG executor releases each
    robot's actions once the actions they depend on are done, so in the ``hold`` and
    ``speed`` modes an agent can only delay its robot (never break the ADG, so robots stay
    collision-free); in ``velocity`` mode it drives its robot itself, with the ADG as
    guidance. The objective is the Average Execution Time (AET): the mean time at which the
    robots come to rest on their goals.

    ## Action Space

    Per agent, by ``action_mode``:

    - ``"hold"``: ``Discrete(2)``: 0 = go on with the ADG, 1 = hold (brake to a stop).
    - ``"speed"``: ``Box(0, 1, (1,), float32)``: scale of the commanded speeds.
    - ``"velocity"``: ``Box(-1, 1, (2,), float32)``: forward speed ``max(a0, 0) *
      max_speed`` (robots never reverse) and turn rate ``a1 * max_angular_speed``.
    - ``"order"``: ``Discrete(2)``: 1 = claim the undecided pass the robot waits to enter
      (go first), 0 = yield (leave it to the BTPG rule); illegal claims are no-ops. The
      legal actions are ``infos[agent]["action_mask"]`` (int8 ``(yield, claim)``) and the
      ``action_mask`` field of the observation (see :mod:`mapf_gym.envs.order`).

    ## Observation Space

    Per agent a ``Box`` of float32 (length ``15 + 5 K + (2P + 1)^2``): own position
    (normalised), heading (cos, sin), speeds (relative to the limits), next waypoint and
    goal relative in the robot's frame (cells), progress, ADG status (released, pending
    dependencies, seconds waiting), finished flag, the ``K`` nearest robots within
    ``neighbour_radius`` (present, relative position in cells, relative velocity), and a
    ``(2P + 1)^2`` occupancy patch (1 = blocked); in ``order`` mode followed by the action
    mask and the pass faced (see :mod:`mapf_gym.envs.order`).
    ``env.observation_layout.describe()`` lists the slices; the README has the table.

    ## Rewards

    ``-dt`` per control step (``dt = robot.control_dt`` s) for every robot not yet on its
    goal, so the episode's return summed over the agents is ``-AET * num_robots``; minus
    ``contact_penalty`` per contact the robot takes part in (only possible in velocity mode
    or under disturbances).

    ## Starting State

    Robots at rest on the instance's starts, facing their start headings.

    ## Episode End

    Terminated (every agent) when all robots are at rest on their goals. Truncated (every
    agent) when the executor's time limit (``max_time``) is reached or no progress is made
    for ``stall_time`` seconds; ``infos[agent]["truncation"]`` is ``"time_limit"`` or
    ``"stall"``. A finished robot's agent stays in the episode until it ends (so parameter
    sharing sees a fixed set of agents); with ``remove_finished=True`` each agent is
    terminated and removed when its robot finishes (the PettingZoo style). At the end every
    agent's info has ``aet``, ``makespan``, ``status``, ``contacts``, ``min_separation`` and
    its ``finish_time`` (s).

    ## Arguments

    ``map`` (benchmark name, ``.map`` path or GridMap; default ``"warehouse"``), ``scen``
    (scenario name or path, or ``None`` for a seeded random instance per episode),
    ``num_robots`` (8), ``planner`` (registered name or object with ``solve``; ``"pp"``),
    ``model`` (``"standard"``), ``robot`` (RobotModel), ``uncertainty`` (model of
    ``mapf_gym.sim.uncertainty``), ``action_mode`` (``"hold"``), ``max_time`` (s, default
    from the plan), ``decision_steps`` (control steps per env step, 1 = 0.1 s),
    ``neighbours`` (K = 4), ``neighbour_radius`` (4 cells), ``patch_radius`` (P = 2),
    ``contact_penalty`` (1.0), ``remove_finished`` (False), ``stall_time`` (60 s),
    ``planner_time_limit`` (10 s), ``planner_options`` (dict for ``solve``, e.g. ``k``),
    ``map_seed`` (0, for generated random maps), ``data_dir``, ``split_moves`` (True),
    ``executor_options`` (dict passed to ``make_executor``), ``render_mode``
    (``"rgb_array"``, ``"ansi"``, ``"human"`` with pygame). ``reset(options=...)`` takes
    ``"plan"`` (a Plan or plan file) and ``"instance"`` (an Instance or scenario path).

    ## Version History

    - v0: initial release.
    """

    metadata = {
        "name": "mapf_exec_v0",
        "render_modes": render_modes(),
        "render_fps": 10,
        "is_parallelizable": True,
    }

    def __init__(self, **kwargs: Any):
        self.cfg = EnvConfig.from_kwargs(kwargs)
        self.render_mode = self.cfg.render_mode
        self._renderer = Renderer(self.cfg.render_mode, self.metadata["render_modes"])
        self.core = ExecutionCore(self.cfg)
        n = self.core.num_robots
        self.possible_agents = [f"robot_{i}" for i in range(n)]
        self.agents: list[str] = []
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        # {agent: flag} of every agent, copied per step (a dict copy is a memcpy; the
        # values are immutable bools): the flag dicts, and the presized base of the others
        self._all_flags = tuple(dict.fromkeys(self.possible_agents, f) for f in (False, True))
        low, high = self.core.layout.bounds()
        mode = self.cfg.action_mode
        self.observation_spaces = {a: self._box(low, high) for a in self.possible_agents}
        self.action_spaces = {a: agent_action_space(mode) for a in self.possible_agents}
        self._rng: np.random.Generator | None = None

    def _box(self, low: np.ndarray, high: np.ndarray) -> spaces.Box:
        """An agent's observation Box, its ``fields`` listing ``(name, start, stop, meaning)``."""
        box = spaces.Box(low, high, dtype=np.float32)
        box.fields = self.core.layout.describe()
        return box

    def observation_space(self, agent: str) -> spaces.Space:
        """The (cached) observation space of ``agent``."""
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> spaces.Space:
        """The (cached) action space of ``agent``."""
        return self.action_spaces[agent]

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict]]:
        """Start an episode: instance, plan, ADG, robots on their starts.

        Args:
            seed: seeds the episode stream (instance, planner, uncertainty); ``None``
                continues it (the first reset without a seed uses seed 0).
            options: ``{"plan": Plan | path, "instance": Instance | scen path}``.
        """
        if seed is not None or self._rng is None:
            self._rng = np_random(0 if seed is None else seed)
        infos = self.core.reset(self._rng, options)
        self.agents = list(self.possible_agents)
        self._live = np.ones(self.core.num_robots, dtype=bool)
        obs = self.core.observe()
        if self.core.order is not None:
            self.core.order.add_masks(infos)
        self._renderer.after_step(self.core)
        return dict(zip(self.agents, obs)), dict(zip(self.agents, infos))

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """One decision: ``decision_steps`` control steps under the agents' actions."""
        core, agents = self.core, self.agents
        if not agents:
            raise RuntimeError("step() called on an ended episode: call reset() first")
        mode = self.cfg.action_mode
        acts = to_array(mode, gather(actions, self.possible_agents, agents, mode), len(self._live))
        rewards = core.apply(mode, acts, self._live)
        obs = core.observe()
        done_all = core.completed
        trunc = core.truncation is not None
        if len(agents) == len(self.possible_agents):  # fast path: every robot still in
            out_obs, out_rew = self._all_agents(obs), self._all_agents(rewards.tolist())
            term, truncs = self._all_flags[done_all].copy(), self._all_flags[trunc].copy()
            idx = list(range(len(agents)))
        else:
            idx = [self._index[a] for a in agents]
            out_obs = {a: obs[i] for a, i in zip(agents, idx)}
            out_rew = {a: float(rewards[i]) for a, i in zip(agents, idx)}
            term, truncs = dict.fromkeys(agents, done_all), dict.fromkeys(agents, trunc)
        if self.cfg.remove_finished and not done_all:
            finished = core.executor.finished
            term = {a: bool(finished[i]) for a, i in zip(agents, idx)}
        infos: dict[str, dict] = {a: {} for a in agents}
        if done_all or trunc:
            ends = core.end_infos()
            infos = {a: ends[i] for a, i in zip(agents, idx)}
            self.agents = []
        elif self.cfg.remove_finished:
            self._remove_finished(term, infos, idx)
        if core.order is not None:
            core.order.add_masks(infos, idx)
        self._renderer.after_step(core)
        return out_obs, out_rew, term, truncs, infos

    def _all_agents(self, values: Any) -> dict[str, Any]:
        """``{agent: value}`` over every agent, in order (``values``: one per agent)."""
        out = self._all_flags[0].copy()  # presized: no rehashing while filling
        out.update(zip(self.possible_agents, values))
        return out

    def _remove_finished(self, term: dict, infos: dict, idx: list[int]) -> None:
        """Terminate and drop the agents whose robot finished (``remove_finished``)."""
        ft = self.core.executor.finish_times
        for a, i in zip(list(self.agents), idx):
            if term[a]:
                infos[a] = {"finish_time": float(ft[i])}  # finished: never nan
                self._live[i] = False
        self.agents = [a for a in self.agents if not term[a]]
