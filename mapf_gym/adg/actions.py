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

from dataclasses import dataclass

import numpy as np

from mapf_gym.errors import InvalidPlanError
from mapf_gym.maps.instance import Instance
from mapf_gym.plan.types import Plan

#: Action kinds (values of ``ADG.kind``).
MOVE, TURN = 0, 1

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


def _concat_paths(plan: Plan, instance: Instance):
    """Concatenate every robot's waypoints; returns cells, times, headings (-1: none), robot."""
    n = plan.num_robots
    lengths = np.array([len(p) for p in plan.paths], dtype=np.int64)
    cells = np.concatenate([p.cells for p in plan.paths]) if n else np.zeros((0, 2), np.int64)
    times = np.concatenate([p.times for p in plan.paths]) if n else np.zeros(0)
    heads = np.full(len(times), -1, dtype=np.int64)
    firsts = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64) if n else lengths
    pos = 0
    for i, p in enumerate(plan.paths):
        if p.headings is not None:
            heads[pos : pos + len(p)] = p.headings
        else:
            heads[pos] = instance.start_heading(i)
        pos += len(p)
    robot = np.repeat(np.arange(n, dtype=np.int64), lengths)
    return cells, times, heads, robot, firsts, lengths


def _check_input(plan: Plan, instance: Instance, cells, times, heads, robot, firsts) -> None:
    """Cheap checks that action building needs (full validation is :func:`validate`)."""
    if plan.num_robots != instance.num_robots:
        raise InvalidPlanError(
            [f"plan has {plan.num_robots} robots, instance has {instance.num_robots}"]
        )
    grid = instance.grid
    xs, ys = cells[:, 0], cells[:, 1]
    bad = np.flatnonzero((xs < 0) | (xs >= grid.width) | (ys < 0) | (ys >= grid.height))
    errors = [
        f"robot {int(robot[w])}: at time {times[w]:g} on {tuple(cells[w].tolist())}, outside "
        f"the {grid.width}x{grid.height} map"
        for w in bad[:5].tolist()
    ]
    bad_h = np.flatnonzero((heads < -1) | (heads > 3))
    errors += [
        f"robot {int(robot[w])}: heading {int(heads[w])} at time {times[w]:g} not in 0..3"
        for w in bad_h[:5].tolist()
    ]
    start_bad = np.flatnonzero(np.any(cells[firsts] != instance.starts, axis=1))
    errors += [
        f"robot {i}: plan starts at {tuple(cells[firsts[i]].tolist())}, instance start "
        f"is {instance.start(i)}"
        for i in start_bad[:5].tolist()
    ]
    same = robot[1:] == robot[:-1]
    steps = np.flatnonzero(same)
    jump = np.abs(cells[steps + 1] - cells[steps]).sum(axis=1) > 1
    for w in steps[jump][:5].tolist():
        errors.append(
            f"robot {int(robot[w])}: jumps from {tuple(cells[w].tolist())} at time {times[w]:g} "
            f"to {tuple(cells[w + 1].tolist())} (not a 4-neighbour)"
        )
    back = times[steps + 1] <= times[steps]
    for w in steps[back][:5].tolist():
        errors.append(f"robot {int(robot[w])}: time goes from {times[w]:g} to {times[w + 1]:g}")
    if errors:
        raise InvalidPlanError(errors)


def _costs(cells, times, robot, firsts, lengths) -> np.ndarray:
    """Per-robot costs as :meth:`RobotPath.cost` defines them, vectorised."""
    if len(firsts) == 0:
        return np.zeros(0)
    last = firsts + lengths - 1
    away = np.any(cells != cells[last[robot]], axis=1)
    last_away = np.maximum.reduceat(np.where(away, np.arange(len(away)), -1), firsts)
    return np.where(last_away >= 0, times[np.maximum(last_away, 0) + 1], 0.0)


def plan_actions(plan: Plan, instance: Instance, split_moves: bool = True) -> ActionArrays:
    """Convert a plan into flat action arrays.

    Args:
        plan: a plan of any model (standard, rotation, kinodynamic, unknown).
        instance: the instance (grid size, start headings for plans without headings).
        split_moves: split each move at the edge midpoint into two half-cell actions.

    Raises:
        InvalidPlanError: robot counts differ, a cell is off the map, a plan does not start at
            the instance start, a step jumps more than one cell, or time does not increase.
    """
    grid = instance.grid
    width, height, size = grid.width, grid.height, float(grid.cell_size)
    cells, times, heads, robot, firsts, lengths = _concat_paths(plan, instance)
    _check_input(plan, instance, cells, times, heads, robot, firsts)
    n = plan.num_robots
    steps = np.flatnonzero(robot[1:] == robot[:-1])  # waypoint index each step departs from
    c0, c1 = cells[steps], cells[steps + 1]
    d = c1 - c0
    is_move = np.abs(d).sum(axis=1) == 1
    move_dir = np.select([d[:, 1] < 0, d[:, 0] > 0, d[:, 1] > 0], [0, 1, 2], 3)
    # heading after each waypoint: the move's direction, else the plan's heading, else carried
    after = np.where(is_move, move_dir, heads[steps + 1])
    head_w = heads.copy()
    head_w[steps + 1] = after
    known = np.where(head_w >= 0, np.arange(len(head_w)), 0)
    head_w = head_w[np.maximum.accumulate(known)] if len(head_w) else head_w
    h_before, h_after = head_w[steps], head_w[steps + 1]
    diff = (h_after - h_before) % 4
    n_turn = _TURN_COUNT[diff]
    n_move = is_move.astype(np.int64) * (2 if split_moves else 1)
    n_act = n_turn + n_move
    total = int(n_act.sum())
    step_of = np.repeat(np.arange(len(steps)), n_act)
    first_of_step = np.cumsum(n_act) - n_act
    k = np.arange(total) - first_of_step[step_of]
    s = steps[step_of]
    turn = k < n_turn[step_of]
    sign = _TURN_SIGN[diff][step_of]
    heading = np.where(turn, (h_before[step_of] + sign * (k + 1)) % 4, move_dir[step_of])
    part = np.where(turn, -1, (k - n_turn[step_of]) if split_moves else -1).astype(np.int8)
    a0, a1 = cells[s], cells[s + 1]
    cell0 = cell_location(a0[:, 0], a0[:, 1], width)
    cell1 = cell_location(a1[:, 0], a1[:, 1], width)
    p0 = (a0 + 0.5) * size
    p1 = (a1 + 0.5) * size
    if split_moves:
        mid = midpoint_location(a0[:, 0], a0[:, 1], a1[:, 0], a1[:, 1], width, height)
        pm = (p0 + p1) / 2.0
        first, second = part == 0, part == 1
        start_loc = np.where(second, mid, cell0)
        end_loc = np.where(turn, cell0, np.where(first, mid, cell1))
        start_pos = np.where(second[:, None], pm, p0)
        end_pos = np.where(turn[:, None], p0, np.where(first[:, None], pm, p1))
    else:
        start_loc = cell0
        end_loc = np.where(turn, cell0, cell1)
        start_pos = p0
        end_pos = np.where(turn[:, None], p0, p1)
    act_robot = robot[s]
    offsets = np.zeros(n + 1, dtype=np.int64)
    offsets[1:] = np.cumsum(np.bincount(act_robot, minlength=n))
    last = firsts + lengths - 1 if n else lengths
    goal_pos = (cells[last] + 0.5) * size
    costs = _costs(cells, times, robot, firsts, lengths)
    dt = times[steps + 1] - times[steps]
    waiting = ~is_move & (diff == 0) & (times[steps + 1] <= costs[robot[steps]])
    wait_time = np.bincount(robot[steps], weights=dt * waiting, minlength=n)
    return ActionArrays(
        offsets=offsets,
        robot=act_robot,
        kind=np.where(turn, TURN, MOVE).astype(np.int8),
        start_pos=start_pos.astype(np.float64),
        end_pos=end_pos.astype(np.float64),
        heading=heading.astype(np.int64),
        quarter_turns=np.where(turn, sign, 0).astype(np.int64),
        start_loc=start_loc.astype(np.int64),
        end_loc=end_loc.astype(np.int64),
        planned_time=times[s].astype(np.float64),
        waypoint=(s - firsts[act_robot]).astype(np.int64),
        part=part,
        start_headings=heads[firsts].astype(np.int64) if n else np.zeros(0, np.int64),
        goal_pos=goal_pos.astype(np.float64).reshape(n, 2),
        moves=np.bincount(robot[steps], weights=is_move, minlength=n).astype(np.int64),
        wait_time=wait_time.astype(np.float64),
        costs=costs.astype(np.float64),
    )
