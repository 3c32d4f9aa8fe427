"""One run of a sweep: what it is (:class:`Run`, its key) and the shared steps of its work.

A run is one planner call on one instance (map, scenario, robot count) with one model, k,
seed, robot preset and executor. Its key, :attr:`Run.run_id`, hashes the config's settings hash with
those axis values, so a resumed sweep recognises the runs it has already stored. Every plan
a run keeps is executed under each execution profile of the config, one row per execution.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mapf_gym.robot import RobotModel, load_robot

if TYPE_CHECKING:
    from mapf_gym.maps.instance import Instance
    from mapf_gym.plan import Plan
    from mapf_gym.planners.models import MAPFModel
    from mapf_gym.sim.uncertainty import Uncertainty

#: Columns that measure wall-clock time: they differ between two runs of the same seed.
TIMING_COLUMNS = ("wall_time", "plan_runtime", "plan_elapsed", "run_wall_time")


@dataclass(frozen=True)
class Run:
    """One planner call of a sweep and the executions of its plans.

    Attributes:
        study: the study name.
        settings: the config's settings hash.
        map: map name or file.
        scen: scenario short name or file.
        agents: robot count.
        planner: planner registry name.
        model: MAPF model name.
        k: robustness (timesteps, or seconds for the kinodynamic model).
        seed: seed of the planner and of every execution.
        robot: robot preset name or TOML robot file (a label in the rows).
        executor: executor registry name the run's plans are executed with.
        robot_params: the robot's parameters (``RobotModel`` fields), resolved when the
            sweep is expanded, so workers (also on a Ray cluster) need no robot file.
        profiles: execution profiles each kept plan is executed under.
        time_limit: planner time limit, seconds.
        anytime: keep every improving plan of the planner (``iter_solutions``), not only
            its final one (``solve``).
        max_plans: with ``anytime``, most plans kept (0: all).
        uncertainty: uncertainty settings of the executions.
        planner_options: options of the planner.
        timeout: wall-clock limit of the whole run, seconds.
        data_dir: the benchmark data folder (``None``: the package default).
    """

    study: str
    settings: str
    map: str
    scen: str
    agents: int
    planner: str
    model: str
    k: float
    seed: int
    robot: str
    robot_params: tuple[tuple[str, float], ...]
    profiles: tuple[str, ...]
    time_limit: float
    anytime: bool = False
    max_plans: int = 0
    uncertainty: tuple[tuple[str, float], ...] = ()
    planner_options: tuple[tuple[str, Any], ...] = ()
    timeout: float = 600.0
    data_dir: str | None = None
    executor: str = "adg"

    @property
    def instance_key(self) -> str:
        """``map/scen/agents``: the instance, the unit of grouping in the analyses."""
        return f"{Path(self.map).stem}/{Path(self.scen).stem}/{self.agents}"

    @property
    def model_key(self) -> str:
        """``standard_k0`` ... ``rotation_k2`` for grid models, ``kinodynamic`` otherwise."""
        if self.model == "kinodynamic":
            return "kinodynamic"
        return f"{self.model}_k{self.k:g}"

    @property
    def run_id(self) -> str:
        """Key of the run: settings hash + instance + planner + model + seed (+ robot, executor).

        The executor enters the key only when it is not ``adg``, so the keys of runs stored
        before the executor axis existed (all ``adg``) stay valid.
        """
        parts = [self.settings, self.instance_key, self.planner, self.model_key, self.seed]
        parts += [self.robot, [list(p) for p in self.robot_params]]
        if self.executor != "adg":
            parts.append(self.executor)
        text = json.dumps(parts, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:20]

    def base_row(self) -> dict[str, Any]:
        """The columns every row of this run starts with."""
        return {
            "run_id": self.run_id,
            "config_hash": self.settings,
            "study": self.study,
            "map": Path(self.map).stem,
            "scen": Path(self.scen).stem,
            "agents": self.agents,
            "instance": self.instance_key,
            "planner": self.planner,
            "model": self.model,
            "k": float(self.k),
            "model_key": self.model_key,
            "seed": self.seed,
            "robot": Path(self.robot).stem,
            "executor": self.executor,
        }

    def robot_model(self) -> RobotModel:
        """The run's robot (from :attr:`robot_params`)."""
        return RobotModel(**dict(self.robot_params))

    def to_dict(self) -> dict[str, Any]:
        """Plain values (for logs and Ray)."""
        return asdict(self)


def robot_params(name: str) -> tuple[tuple[str, float], ...]:
    """The parameters of a robot preset or file, as sorted ``(name, value)`` pairs."""
    return tuple(sorted(robot_model(name).to_dict().items()))


def robot_model(name: str) -> RobotModel:
    """The robot of a preset name (``stated``, ``testbed``) or a TOML robot file.

    Raises:
        ConfigError: for an unknown preset; ``RobotFormatError`` for a bad robot file.
    """
    return load_robot(name)


def uncertainty(settings: Mapping[str, float]) -> Uncertainty | None:
    """The uncertainty model of a config's ``[uncertainty]`` table, or ``None`` for none.

    ``delay_prob`` / ``delay_duration`` (random stops, per second / seconds), ``speed_noise``
    (relative std) and ``latency`` / ``latency_jitter`` (seconds) combine.
    """
    from mapf_gym.sim import uncertainty  # the package's module (not a doctest copy)

    return uncertainty.from_settings(**dict(settings))


def load_instance(run: Run) -> tuple[Instance, list[str]]:
    """The run's instance and the warnings resolving it raised (e.g. a generated map)."""
    from mapf_gym.maps import resolve_instance

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        instance = resolve_instance(run.map, run.scen, run.agents, run.data_dir, seed=run.seed)
    return instance, [str(w.message) for w in caught]


def planning_model(run: Run, robot: RobotModel) -> MAPFModel:
    """The MAPF model object of the run (the kinodynamic one uses the run's robot)."""
    from mapf_gym.planners import get_model

    k = run.k if run.model == "kinodynamic" else int(run.k)
    return get_model(run.model, k=k, robot=robot if run.model == "kinodynamic" else None)


def execution_rows(
    run: Run, plan: Plan, instance: Instance, robot: RobotModel
) -> list[dict[str, Any]]:
    """Execute a plan with the run's executor under each profile: one dict per profile.

    Each dict holds ``profile`` and :meth:`ExecutionResult.to_dict` (``aet``, ``status`` as
    ``exec_status``, ADG features, ...) without the per-robot lists.
    """
    from mapf_gym.execution import execute

    unc = uncertainty(dict(run.uncertainty))
    rows = []
    for profile in run.profiles:
        result = execute(
            plan, instance, robot, unc, run.seed, profile=profile, executor=run.executor
        )
        out = result.to_dict()
        out["exec_status"] = out.pop("status")
        out.pop("profile", None)  # the run's profile name, set below
        out["exec_seed"] = out.pop("seed")
        for key in ("finish_times", "stalled_robots"):
            out.pop(key)
        out["exec_message"] = out.pop("message")
        rows.append({"profile": profile, **out})
    return rows
