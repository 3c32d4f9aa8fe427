"""Turn a plan into per-robot action sequences (vectorised over all robots).

A robot's plan becomes a sequence of actions: straight forward moves between adjacent
locations and in-place quarter turns. Waits are dropped; they survive only as the planned
times of later actions. Every action carries the plan time at which it starts: the time of
the waypoint it departs from. Inserted turns and both halves of a split move therefore carry
the planned departure time of their move.

Locations are integers: cell ``(x, y)`` is ``y * W + x`` (``0 .. W*H-1``); the midpoint of the
horizontal edge ``(x, y)-(x+1, y)`` is ``W*H + y*(W-1) + x``; the midpoint of the vertical
edge ``(x, y)-(x, y+1)`` is ``W*H + H*(W-1) + y*W + x``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from mapf_gym.aliases import step_headings
from mapf_gym.errors import InvalidPlanError
from mapf_gym.maps.instance import Instance
from mapf_gym.plan.types import Plan


class ActionKind(IntEnum):
    """Kinds of ADG actions (the values of ``ADG.kind``, stored as ``int8``)."""

    MOVE = 0
    """A straight forward move (a whole cell, or half of one when moves are split)."""
    TURN = 1
    """An in-place quarter turn."""


# turns needed for a heading change of (after - before) % 4, and their direction
_TURN_COUNT = np.array([0, 1, 2, 1], dtype=np.int64)
_TURN_SIGN = np.array([0, 1, 1, -1], dtype=np.int64)  # a reversal is two right turns


def num_locations(width: int, height: int) -> int:
    """Number of location ids on a ``width x height`` grid (cells plus edge midpoints)."""
    return width * height + height * (width - 1) + (height - 1) * width


def cell_location(x: np.ndarray, y: np.ndarray, width: int) -> np.ndarray:
    """Location ids of cells ``(x, y)``.

    >>> int(cell_location(np.array([2]), np.array([1]), 4)[0])
    6
    """
    return y * width + x


def midpoint_location(
    x0: np.ndarray, y0: np.ndarray, x1: np.ndarray, y1: np.ndarray, width: int, height: int
) -> np.ndarray:
    """Location ids of the midpoints of the edges between 4-neighbour cells ``(x0,y0)-(x1,y1)``.

    >>> int(midpoint_location(np.array([0]), np.array([0]), np.array([1]), np.array([0]), 2, 2)[0])
    4
    """
    horizontal = y0 == y1
    mx, my = np.minimum(x0, x1), np.minimum(y0, y1)
    base = width * height
    h_id = base + my * (width - 1) + mx
    v_id = base + height * (width - 1) + my * width + mx
    return np.where(horizontal, h_id, v_id)


@dataclass(frozen=True)
class ActionArrays:
    """Flat action arrays over all robots, robot-major (see :class:`mapf_gym.adg.ADG`)."""

    offsets: np.ndarray  # [N+1]
    robot: np.ndarray  # [A]
    kind: np.ndarray  # [A] int8
    start_pos: np.ndarray  # [A, 2] metres
    end_pos: np.ndarray  # [A, 2] metres
    heading: np.ndarray  # [A]
    quarter_turns: np.ndarray  # [A]
    start_loc: np.ndarray  # [A]
    end_loc: np.ndarray  # [A]
    planned_time: np.ndarray  # [A]
    waypoint: np.ndarray  # [A] index of the path waypoint each action departs from
    part: np.ndarray  # [A] int8: -1 full move or turn, 0/1 first/second half of a split move
    start_headings: np.ndarray  # [N]
    goal_pos: np.ndarray  # [N, 2] metres
    moves: np.ndarray  # [N] cell-to-cell moves per robot
    wait_time: np.ndarray  # [N] planned waiting before each robot's final arrival
    costs: np.ndarray  # [N] plan cost of each robot
    final_loc: np.ndarray  # [N] location id of each robot's final cell


@dataclass
class _Waypoints:
    """Every robot's waypoints concatenated (robot-major), and the steps between them."""

    x: np.ndarray
    y: np.ndarray
    times: np.ndarray
    heads: np.ndarray  # -1 where the plan gives no heading
    robot: np.ndarray
    firsts: np.ndarray  # [N] index of each robot's first waypoint
    lengths: np.ndarray  # [N]
    steps: np.ndarray  # index of the waypoint each step departs from
    dx: np.ndarray
    dy: np.ndarray


def _concat_paths(plan: Plan, instance: Instance) -> _Waypoints:
    """Concatenate every robot's waypoints; headings -1 where unknown."""
    n = plan.num_robots
    lengths = np.array([len(p) for p in plan.paths], dtype=np.int64)
    cells = np.concatenate([p.cells for p in plan.paths]) if n else np.zeros((0, 2), np.int64)
    times = np.concatenate([p.times for p in plan.paths]) if n else np.zeros(0)
    heads = np.full(len(times), -1, dtype=np.int64)
    firsts = np.zeros(n, dtype=np.int64)
    firsts[1:] = np.cumsum(lengths)[:-1]
    for i, p in enumerate(plan.paths):
        if p.headings is not None:
            heads[firsts[i] : firsts[i] + len(p)] = p.headings
        else:
            heads[firsts[i]] = instance.start_heading(i)
    robot = np.repeat(np.arange(n, dtype=np.int64), lengths)
    x, y = np.ascontiguousarray(cells[:, 0]), np.ascontiguousarray(cells[:, 1])
    steps = np.flatnonzero(robot[1:] == robot[:-1])
    return _Waypoints(
        x,
        y,
        times,
        heads,
        robot,
        firsts,
        lengths,
        steps,
        x[steps + 1] - x[steps],
        y[steps + 1] - y[steps],
    )


def _check_input(
    plan: Plan, instance: Instance, w: _Waypoints, ids: np.ndarray | None = None
) -> None:
    """Cheap checks that action building needs (full validation is :func:`validate`).

    Messages name robot ``i`` as ``ids[i]`` (default: ``i``).
    """
    if plan.num_robots != instance.num_robots:
        raise InvalidPlanError(
            [f"plan has {plan.num_robots} robots, instance has {instance.num_robots}"]
        )
    grid = instance.grid
    xs, ys, times = w.x, w.y, w.times
    robot = w.robot if ids is None else ids[w.robot]
    name = np.arange(plan.num_robots) if ids is None else ids

    def at(k: int) -> str:
        return f"({int(xs[k])}, {int(ys[k])})"

    bad = np.flatnonzero((xs < 0) | (xs >= grid.width) | (ys < 0) | (ys >= grid.height))
    errors = [
        f"robot {int(robot[k])}: at time {times[k]:g} on {at(k)}, outside the "
        f"{grid.width}x{grid.height} map"
        for k in bad[:5].tolist()
    ]
    bad_h = np.flatnonzero((w.heads < -1) | (w.heads > 3))
    errors += [
        f"robot {int(robot[k])}: heading {int(w.heads[k])} at time {times[k]:g} not in 0..3"
        for k in bad_h[:5].tolist()
    ]
    f = w.firsts
    start_bad = np.flatnonzero((xs[f] != instance.starts[:, 0]) | (ys[f] != instance.starts[:, 1]))
    errors += [
        f"robot {int(name[i])}: plan starts at {at(f[i])}, instance start is {instance.start(i)}"
        for i in start_bad[:5].tolist()
    ]
    steps = w.steps
    jump = np.abs(w.dx) + np.abs(w.dy) > 1
    for k in steps[jump][:5].tolist():
        errors.append(
            f"robot {int(robot[k])}: jumps from {at(k)} at time {times[k]:g} to {at(k + 1)} "
            "(not a 4-neighbour)"
        )
    back = times[steps + 1] <= times[steps]
    for k in steps[back][:5].tolist():
        errors.append(f"robot {int(robot[k])}: time goes from {times[k]:g} to {times[k + 1]:g}")
    if errors:
        raise InvalidPlanError(errors)


def _costs(w: _Waypoints) -> np.ndarray:
    """Per-robot costs as :meth:`RobotPath.cost` defines them, vectorised."""
    if len(w.firsts) == 0:
        return np.zeros(0)
    last = (w.firsts + w.lengths - 1)[w.robot]
    away = (w.x != w.x[last]) | (w.y != w.y[last])
    last_away = np.maximum.reduceat(np.where(away, np.arange(len(away)), -1), w.firsts)
    after = np.minimum(last_away + 1, len(w.times) - 1)  # last_away < 0: never read
    return np.where(last_away >= 0, w.times[np.maximum(after, 0)], 0.0)


def plan_actions(
    plan: Plan,
    instance: Instance,
    split_moves: bool = True,
    robot_ids: Sequence[int] | None = None,
) -> ActionArrays:
    """Convert a plan into flat action arrays.

    Args:
        plan: a plan of any model (standard, rotation, kinodynamic, unknown).
        instance: the instance (grid size, start headings for plans without headings).
        split_moves: split each move at the edge midpoint into two half-cell actions.
        robot_ids: the id each robot of ``plan`` has in error messages (default: its
            index), for a plan of some robots of a larger one.

    Raises:
        InvalidPlanError: robot counts differ, a cell is off the map, a plan does not start at
            the instance start, a step jumps more than one cell, or time does not increase.
    """
    grid = instance.grid
    width, height, size = grid.width, grid.height, float(grid.cell_size)
    w = _concat_paths(plan, instance)
    ids = None if robot_ids is None else np.asarray(robot_ids, dtype=np.int64)
    _check_input(plan, instance, w, ids)
    n = plan.num_robots
    steps, dx, dy, heads = w.steps, w.dx, w.dy, w.heads
    is_move = (np.abs(dx) + np.abs(dy)) == 1
    move_dir = step_headings(dx, dy)
    # heading after each waypoint: the move's direction, else the plan's heading, else carried
    head_w = heads.copy()
    head_w[steps + 1] = np.where(is_move, move_dir, heads[steps + 1])
    known = np.where(head_w >= 0, np.arange(len(head_w)), 0)
    head_w = head_w[np.maximum.accumulate(known)] if len(head_w) else head_w
    h_before = head_w[steps]
    diff = (head_w[steps + 1] - h_before) % 4
    n_turn = _TURN_COUNT[diff]
    n_act = n_turn + is_move * (2 if split_moves else 1)
    total = int(n_act.sum())
    step_of = np.repeat(np.arange(len(steps)), n_act)
    k = np.arange(total) - (np.cumsum(n_act) - n_act)[step_of]
    s = steps[step_of]
    turn = k < n_turn[step_of]
    sign = _TURN_SIGN[diff][step_of]
    heading = np.where(turn, (h_before[step_of] + sign * (k + 1)) % 4, move_dir[step_of])
    part = np.where(turn, -1, (k - n_turn[step_of]) if split_moves else -1).astype(np.int8)
    x0, y0, x1, y1 = w.x[s], w.y[s], w.x[s + 1], w.y[s + 1]
    cell0 = y0 * width + x0
    cell1 = y1 * width + x1
    start_pos = np.empty((total, 2))
    end_pos = np.empty((total, 2))
    if split_moves:
        mid = midpoint_location(x0, y0, x1, y1, width, height)
        first, second = part == 0, part == 1
        start_loc = np.where(second, mid, cell0)
        end_loc = np.where(turn, cell0, np.where(first, mid, cell1))
        for c, (a0, a1) in enumerate(((x0, x1), (y0, y1))):
            p0 = (a0 + 0.5) * size
            pm = ((a0 + a1) * 0.5 + 0.5) * size
            start_pos[:, c] = np.where(second, pm, p0)
            end_pos[:, c] = np.where(turn, p0, np.where(first, pm, (a1 + 0.5) * size))
    else:
        start_loc = cell0
        end_loc = np.where(turn, cell0, cell1)
        for c, (a0, a1) in enumerate(((x0, x1), (y0, y1))):
            start_pos[:, c] = (a0 + 0.5) * size
            end_pos[:, c] = (np.where(turn, a0, a1) + 0.5) * size
    act_robot = w.robot[s]
    offsets = np.zeros(n + 1, dtype=np.int64)
    offsets[1:] = np.cumsum(np.bincount(act_robot, minlength=n))
    last = w.firsts + w.lengths - 1
    goal_pos = (np.stack([w.x[last], w.y[last]], axis=1) + 0.5) * size
    costs = _costs(w)
    step_robot = w.robot[steps]
    times = w.times
    dt = times[steps + 1] - times[steps]
    waiting = ~is_move & (diff == 0) & (times[steps + 1] <= costs[step_robot])
    wait_time = np.bincount(step_robot, weights=dt * waiting, minlength=n)
    return ActionArrays(
        offsets=offsets,
        robot=act_robot,
        kind=np.where(turn, ActionKind.TURN, ActionKind.MOVE).astype(np.int8, copy=False),
        start_pos=start_pos.astype(np.float64, copy=False),
        end_pos=end_pos.astype(np.float64, copy=False),
        heading=heading.astype(np.int64, copy=False),
        quarter_turns=np.where(turn, sign, 0).astype(np.int64, copy=False),
        start_loc=start_loc.astype(np.int64, copy=False),
        end_loc=end_loc.astype(np.int64, copy=False),
        planned_time=times[s].astype(np.float64, copy=False),
        waypoint=(s - w.firsts[act_robot]).astype(np.int64, copy=False),
        part=part,
        start_headings=heads[w.firsts].astype(np.int64, copy=False),
        goal_pos=goal_pos.astype(np.float64).reshape(n, 2),
        moves=np.bincount(step_robot, weights=is_move, minlength=n).astype(np.int64, copy=False),
        wait_time=wait_time.astype(np.float64, copy=False),
        costs=costs.astype(np.float64, copy=False),
        final_loc=(w.y[last] * width + w.x[last]).astype(np.int64, copy=False),
    )
