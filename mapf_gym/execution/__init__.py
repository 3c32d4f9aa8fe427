"""ADG-driven execution of MAPF plans on simulated differential-drive robots.

:func:`execute` runs a plan to its end and returns an :class:`ExecutionResult` (AET,
makespan, finish times, status, contacts, minimum separation, ADG features). For control
step by step (environments, learned policies) use :class:`ADGExecutor` directly, e.g. via
:func:`make_executor`.
"""

from mapf_gym.execution.executor import ADGExecutor
from mapf_gym.execution.result import STATUSES, ExecutionResult
from mapf_gym.execution.runner import collect_result, execute, make_executor, run_executor

__all__ = [
    "ADGExecutor",
    "ExecutionResult",
    "STATUSES",
    "collect_result",
    "execute",
    "make_executor",
    "run_executor",
]
