"""Explain why an execution stopped making progress: a deadlock or a stuck robot."""

from __future__ import annotations

from typing import Any

import numpy as np

_SHOWN = 5


def _wait_graph(ex: Any, robots: np.ndarray) -> dict[int, list[tuple[int, int]]]:
    """For each unfinished robot waiting for a release: the (robot, local action) it awaits."""
    return {r: ex.waiting_on(r) for r in robots.tolist() if ex.waiting_on(r)}


def _find_cycle(graph: dict[int, list[tuple[int, int]]]) -> list[int]:
    """A cycle of robots in the wait-for graph (each waits for the next), or ``[]``."""
    state: dict[int, int] = {}
    for root in graph:
        if state.get(root):
            continue
        stack, path = [root], []
        while stack:
            r = stack[-1]
            if state.get(r) is None:
                state[r] = 1
                path.append(r)
                for nxt, _ in graph.get(r, []):
                    if state.get(nxt) == 1 and nxt in path:
                        return path[path.index(nxt) :]
                    if state.get(nxt) is None:
                        stack.append(nxt)
            else:
                stack.pop()
                if path and path[-1] == r:
                    state[r] = 2
                    path.pop()
    return []


def describe_stall(ex: Any, status: str) -> tuple[tuple[int, ...], str]:
    """The robots to blame and a message for a ``"stalled"`` or ``"timeout"`` ending.

    A cycle of robots each waiting for the next one's action is reported as a deadlock;
    otherwise the unfinished robots that are not waiting for any release (they are executing
    an action but not getting anywhere, e.g. physically blocked) are reported as stuck.

    Args:
        ex: the :class:`~mapf_gym.execution.ADGExecutor`.
        status: ``"stalled"`` or ``"timeout"``.

    Returns:
        ``(robots, message)``.
    """
    unfinished = np.flatnonzero(~ex.finished)
    head = (
        f"no progress for {ex.stall_time:g} s at t = {ex.time:.1f} s"
        if status == "stalled"
        else f"time limit of {ex.max_time:g} s reached"
    )
    head += f" with {len(unfinished)} of {ex.num_robots} robots unfinished"
    graph = _wait_graph(ex, unfinished)
    cycle = _find_cycle(graph)
    cur, n_act = ex.current, ex.num_actions
    if cycle:
        parts = []
        for i, r in enumerate(cycle[:_SHOWN]):
            nxt = cycle[(i + 1) % len(cycle)]
            act = next(a for rr, a in graph[r] if rr == nxt)
            parts.append(f"robot {r} (action {int(cur[r])}) waits for robot {nxt} action {act}")
        more = f" (+{len(cycle) - _SHOWN} more)" if len(cycle) > _SHOWN else ""
        return tuple(cycle), f"{head}: deadlock: " + "; ".join(parts) + more
    stuck = [r for r in unfinished.tolist() if r not in graph]
    if not stuck:
        return tuple(unfinished.tolist()), head
    parts = []
    targets = ex.targets
    for r in stuck[:_SHOWN]:
        if cur[r] >= n_act[r]:
            parts.append(f"robot {r} has done its actions but is not at rest on its goal")
        else:
            x, y = targets[r].tolist()
            parts.append(
                f"robot {r} is stuck in action {int(cur[r])} of {int(n_act[r])} "
                f"(target ({x:.2f}, {y:.2f}) m)"
            )
    more = f" (+{len(stuck) - _SHOWN} more)" if len(stuck) > _SHOWN else ""
    waiting = f"; {len(graph)} robots wait for them" if graph else ""
    return tuple(stuck), f"{head}: " + "; ".join(parts) + more + waiting
