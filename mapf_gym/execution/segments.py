"""Pure, vectorised helpers for the executor: straight drive segments and passed actions.

Which released actions form one straight drive, and which action end points a driving robot
has passed.

Actions are indexed globally as in :class:`mapf_gym.adg.ADG` (robot ``i`` owns the global
indices ``offsets[i]:offsets[i + 1]``, in execution order). Every function here works on
whole arrays of actions or robots, so the executor's per-step cost does not grow with Python
work per robot.
"""

from __future__ import annotations

import numpy as np

from mapf_gym.aliases import HEADING_STEPS
from mapf_gym.errors import ExecutionError

#: ADG action kinds (``adg.kind``).
MOVE, TURN = 0, 1

#: Unit direction vectors (world frame, metres) of the four headings. Shape [4, 2].
HEADING_UNITS = HEADING_STEPS.astype(np.float64)


def straight_runs(kind: np.ndarray, heading: np.ndarray, robot: np.ndarray) -> np.ndarray:
    """For each action, the last action of the straight run it belongs to.

    A straight run is a maximal sequence of consecutive MOVE actions of one robot with one
    heading; a robot can drive through it without stopping. A TURN is a run of its own.

    Args:
        kind: int array ``[A]`` of action kinds (MOVE = 0, TURN = 1).
        heading: int array ``[A]`` of headings (0..3).
        robot: int array ``[A]`` of owning robots, non-decreasing.

    Returns:
        int array ``[A]``: ``run_end[a]`` is the global index of the run's last action (>= a).

    >>> straight_runs(np.array([0, 0, 1, 0, 0, 0]), np.array([1, 1, 2, 2, 2, 2]),
    ...               np.array([0, 0, 0, 0, 0, 1]))
    array([1, 1, 2, 4, 4, 5])
    """
    kind = np.asarray(kind)
    n = len(kind)
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    cont = np.zeros(n, dtype=bool)
    cont[:-1] = (
        (kind[:-1] == MOVE)
        & (kind[1:] == MOVE)
        & (heading[:-1] == heading[1:])
        & (robot[:-1] == robot[1:])
    )
    stops = np.where(cont, n, np.arange(n))
    return np.minimum.accumulate(stops[::-1])[::-1].astype(np.int64)


def segment_ends(current: np.ndarray, released_end: np.ndarray, run_end: np.ndarray) -> np.ndarray:
    """Last action of the drive segment each robot can execute now.

    Args:
        current: int array ``[n]``: each robot's next action to execute (global index).
        released_end: int array ``[n]``: one past the robot's last released action (global).
        run_end: the :func:`straight_runs` array of the ADG.

    Returns:
        int array ``[n]``: the global index of the segment's last action, or ``-1`` where the
        robot's next action is not released (or it has none left).

    >>> run_end = np.array([2, 2, 2, 3])
    >>> segment_ends(np.array([0, 1, 3]), np.array([2, 4, 3]), run_end)
    array([ 1,  2, -1])
    """
    current = np.asarray(current, dtype=np.int64)
    released_end = np.asarray(released_end, dtype=np.int64)
    out = np.full(len(current), -1, dtype=np.int64)
    ok = current < released_end
    if ok.any():
        out[ok] = np.minimum(run_end[current[ok]], released_end[ok] - 1)
    return out


def remaining_along(
    positions: np.ndarray, targets: np.ndarray, directions: np.ndarray
) -> np.ndarray:
    """Signed distance (m) still to drive along each direction to reach each target point.

    Negative once the robot's centre has passed the target (its projection onto the drive
    direction lies beyond it).

    >>> remaining_along(np.array([[0.5, 0.5]]), np.array([[2.5, 0.5]]), np.array([[1.0, 0.0]]))
    array([2.])
    """
    d = targets - positions
    return d[:, 0] * directions[:, 0] + d[:, 1] * directions[:, 1]


def count_passed(
    positions: np.ndarray,
    current: np.ndarray,
    seg_end: np.ndarray,
    end_pos: np.ndarray,
    directions: np.ndarray,
    tolerance: float,
) -> np.ndarray:
    """How many actions of its drive segment each driving robot has passed.

    The action ``a`` is passed once the robot's centre, projected onto the drive direction, is
    within ``tolerance`` metres of ``end_pos[a]`` or beyond it. Actions are passed in order,
    so the count is the number of consecutive passed actions from ``current``.

    Args:
        positions: float array ``[n, 2]`` of robot centres, metres.
        current: int array ``[n]``: next action of each robot (global index).
        seg_end: int array ``[n]``: last action of each robot's drive segment.
        end_pos: float array ``[A, 2]``: end point of every action, metres.
        directions: float array ``[n, 2]``: unit drive direction of each robot.
        tolerance: metres.

    Returns:
        int array ``[n]`` in ``0 .. seg_end - current + 1``.

    >>> count_passed(np.array([[1.51, 0.5]]), np.array([0]), np.array([2]),
    ...              np.array([[1.0, 0.5], [1.5, 0.5], [2.0, 0.5]]), np.array([[1.0, 0.0]]),
    ...              0.02)
    array([2])
    """
    n = len(current)
    passed = np.zeros(n, dtype=np.int64)
    if n == 0:
        return passed
    idx = np.arange(n)
    cur = np.asarray(current, dtype=np.int64).copy()
    while len(idx):
        rem = remaining_along(positions[idx], end_pos[cur], directions[idx])
        hit = rem <= tolerance
        if not hit.any():
            break
        idx, cur = idx[hit], cur[hit]
        passed[idx] += 1
        more = cur < seg_end[idx]
        idx, cur = idx[more], cur[more] + 1
    return passed


def heading_before(
    heading: np.ndarray, offsets: np.ndarray, start_headings: np.ndarray
) -> np.ndarray:
    """Heading (0..3) each robot has when it starts each action.

    That is the heading after the robot's previous action, or its start heading for its
    first action.
    """
    num = len(heading)
    before = np.empty(num, dtype=np.int64)
    if num:
        before[1:] = heading[:-1]
    counts = np.diff(offsets)
    firsts = offsets[:-1][counts > 0]
    before[firsts] = np.asarray(start_headings)[counts > 0]
    return before


def check_actions(
    kind: np.ndarray,
    heading: np.ndarray,
    quarter_turns: np.ndarray,
    start_pos: np.ndarray,
    end_pos: np.ndarray,
    offsets: np.ndarray,
    start_headings: np.ndarray,
) -> None:
    """Check that every action is executable by a differential-drive robot in order.

    A MOVE must drive straight ahead along the robot's heading at that point; a TURN must
    turn in place from that heading to its own by its number of quarter turns.

    Raises:
        ExecutionError: naming the robot and action at fault.
    """
    kind = np.asarray(kind)
    heading = np.asarray(heading, dtype=np.int64)
    before = heading_before(heading, np.asarray(offsets), start_headings)
    robot_of = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
    step = end_pos - start_pos
    ahead = (step * HEADING_UNITS[heading]).sum(axis=1)
    side = np.abs(
        step[:, 0] * HEADING_UNITS[heading][:, 1] - step[:, 1] * HEADING_UNITS[heading][:, 0]
    )
    is_move = kind == MOVE
    bad_move = is_move & ((heading != before) | (ahead <= 0) | (side > 1e-6))
    bad_turn = (~is_move) & (
        ((before + np.asarray(quarter_turns)) % 4 != heading)
        | (np.abs(step).max(axis=1, initial=0.0) > 1e-6)
    )
    bad = np.flatnonzero(bad_move | bad_turn)
    if len(bad):
        a = int(bad[0])
        r = int(robot_of[a])
        what = "move" if is_move[a] else "turn"
        raise ExecutionError(
            f"robot {r}, action {a - int(offsets[r])}: a {what} with heading {int(heading[a])} "
            f"from {start_pos[a].tolist()} to {end_pos[a].tolist()} cannot follow heading "
            f"{int(before[a])}; the ADG must turn in place before driving straight ahead"
            + (f" ({len(bad)} such actions)" if len(bad) > 1 else "")
        )
