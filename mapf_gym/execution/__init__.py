"""ADG-driven execution of MAPF plans on simulated differential-drive robots.

:func:`execute` runs a plan to its end and returns an :class:`ExecutionResult` (AET,
makespan, finish times, status, contacts, minimum separation, ADG features). For control
step by step (environments, learned policies) use :class:`ADGExecutor` directly, e.g. via
:func:`make_executor`; ``executor="btpg"`` / ``"stpg"`` choose the executors that switch
passing orders (:mod:`mapf_gym.execution.passing`), ``"claim"`` the one that takes a policy's
claims (:mod:`mapf_gym.execution.claims`), by name through
:mod:`mapf_gym.execution.registry`. Every executor implements the :class:`Executor` protocol
(:mod:`mapf_gym.execution.protocol`), which is all :func:`run_executor`, the environments
and their policies rely on. An execution :class:`Profile` (``profile="ideal"`` or
``"testbed"``, :mod:`mapf_gym.execution.profile`) chooses how ideally robots execute.
"""

from mapf_gym.execution.claims import ClaimExecutor
from mapf_gym.execution.executor import ADGExecutor
from mapf_gym.execution.passing import BTPGExecutor, STPGExecutor
from mapf_gym.execution.profile import IDEAL, PROFILES, TESTBED, Profile
from mapf_gym.execution.protocol import ActionGraph, Controller, Executor, PhysicsWorld
from mapf_gym.execution.registry import available_executors, get_executor, register_executor
from mapf_gym.execution.result import STATUSES, ExecutionResult
from mapf_gym.execution.runner import (
    DEFAULT_ROBOT,
    collect_result,
    execute,
    make_executor,
    resolve_robot,
    run_executor,
    warm_up,
)

__all__ = [
    "DEFAULT_ROBOT",
    "ADGExecutor",
    "BTPGExecutor",
    "ClaimExecutor",
    "ActionGraph",
    "Controller",
    "ExecutionResult",
    "Executor",
    "IDEAL",
    "PROFILES",
    "PhysicsWorld",
    "Profile",
    "STATUSES",
    "STPGExecutor",
    "available_executors",
    "TESTBED",
    "collect_result",
    "execute",
    "get_executor",
    "make_executor",
    "register_executor",
    "resolve_robot",
    "run_executor",
    "warm_up",
]
