"""Compiled (numba) per-control-step update of :class:`~mapf_gym.execution.ADGExecutor`.

One pass over the robots confirms passed moves and finished turns, one over the completions
delivers them to the releases, one re-plans only the robots whose state changed, and one
checks who has finished. A control step for 1000 robots costs a few microseconds here.

State arrays (``[N]`` per robot unless noted), shared with the executor:
    cur: next action (global index); seg_end: last action of the drive segment, ``-1`` when
    not driving one; dirs ``[N, 2]``: unit drive direction; mode: controller mode (int8);
    tpos ``[N, 2]``: drive target (m); tang: turn target (rad); settle: waits to come to rest
    before a turn; finished; finish_t (s); changed: scratch flags; known: one past the last
    action each robot knows to be released (the releases themselves, or what it fetched).

Profile options (``params``): ``P_CONFIRM`` confirms the last move of a drive segment only at
rest on its end, and a robot that knows of nothing after it then holds there; ``P_MERGE``
executes consecutive known turns as one turn.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from mapf_gym.adg.tracker_kernels import deliver_kernel
from mapf_gym.aliases import HEADING_ANGLES
from mapf_gym.execution.segments import HEADING_UNITS, MOVE, advance_passed

_ANGLES = HEADING_ANGLES.astype(np.float64)
_UNITS = HEADING_UNITS.astype(np.float64)

# params layout
P_TOL, P_REST, P_HTOL, P_ALPHA, P_HOLD, P_TURN, P_DRIVE, P_STALL_D, P_OVER = range(9)
P_CONFIRM, P_MERGE = 9, 10
NUM_PARAMS = 11


@njit(cache=True, inline="always")
def _turn_run_end(c, rel, kind, merge) -> int:  # pragma: no cover - compiled
    """Last action of the turn that starts at action ``c``.

    That is ``c`` itself, or with ``merge`` the last of the consecutive turns before ``rel``.
    """
    te = c
    if merge:
        while te + 1 < rel and kind[te + 1] != MOVE:
            te += 1
    return te


@njit(cache=True, inline="always")
def _wrap(a: float) -> float:  # pragma: no cover - compiled
    return a + 2.0 * math.pi * math.floor((math.pi - a) / (2.0 * math.pi))


@njit(cache=True)
def arrived(i, pos, spd, tx, ty, dirs, params) -> bool:  # pragma: no cover - compiled
    """Robot ``i`` is at rest on the point ``(tx, ty)``.

    On it means within the position tolerance, or past it along the drive direction
    ``dirs[i]`` (an overshoot, e.g. from speed noise: robots never reverse) by at most the
    overshoot tolerance.
    """
    if spd[i] > params[P_REST]:
        return False
    dx = tx - pos[i, 0]
    dy = ty - pos[i, 1]
    d2 = dx * dx + dy * dy
    tol = params[P_TOL]
    if d2 <= tol * tol:
        return True
    over = params[P_OVER]
    return dx * dirs[i, 0] + dy * dirs[i, 1] <= tol and d2 <= over * over


@njit(cache=True)
def replan_robot(  # pragma: no cover - compiled
    i, pos, spd, cur, seg_end, dirs, mode, tpos, tang, settle, finished,
    kind, heading, end_pos, run_end, goal_pos, last_is_move, last, released_end, params,
):  # fmt: skip
    """Choose mode and target of robot ``i`` from its next action and its releases."""
    hold, turn, drive = np.int8(params[P_HOLD]), np.int8(params[P_TURN]), np.int8(params[P_DRIVE])
    c = cur[i]
    rel = max(released_end[i], c)  # own completions may run ahead of late deliveries
    seg_end[i] = -1
    settle[i] = False
    if c >= last[i]:  # all actions done: settle onto the goal after a move, else hold
        if finished[i] or not last_is_move[i]:
            mode[i] = hold
        else:
            mode[i] = drive
            tpos[i, 0] = goal_pos[i, 0]
            tpos[i, 1] = goal_pos[i, 1]
        return
    if c >= rel:  # waiting for a release: keep settling onto the last drive target, or hold
        # (with P_CONFIRM the last move was confirmed at rest on its target: stop there, as
        # SMART's robot does with nothing queued, instead of settling on by the speed loop)
        if mode[i] != drive or params[P_CONFIRM] != 0.0:
            mode[i] = hold
        return
    if kind[c] == MOVE:  # one drive segment up to the run's end or the end of the release
        se = min(run_end[c], rel - 1)
        seg_end[i] = se
        h = heading[c]
        dirs[i, 0] = _UNITS[h, 0]
        dirs[i, 1] = _UNITS[h, 1]
        tpos[i, 0] = end_pos[se, 0]
        tpos[i, 1] = end_pos[se, 1]
        mode[i] = drive
        return
    if mode[i] == drive:  # a turn: come to rest on the drive target first
        if not arrived(i, pos, spd, tpos[i, 0], tpos[i, 1], dirs, params):
            settle[i] = True
            return
    mode[i] = turn
    tang[i] = _ANGLES[heading[_turn_run_end(c, rel, kind, params[P_MERGE] != 0.0)]]


@njit(cache=True)
def step_kernel(  # noqa: D417  # pragma: no cover - compiled
    pos, ang, spd, angspd, time, anchor,
    cur, seg_end, dirs, mode, tpos, tang, settle, finished, finish_t, changed,
    kind, heading, end_pos, run_end, goal_pos, last_is_move, last, releases, known,
    late, n_late, deliver_now, completed, nxt, nxt_idx, params,
):  # fmt: skip
    """One executor update after a physics step.

    The world state (``pos``, ``ang``, ``spd``, ``angspd``, ``time``), the executor's state
    arrays (see the module docstring), the ADG arrays (``kind`` ... ``last``) and the release
    bookkeeping ``releases`` (:attr:`mapf_gym.adg.ADGTracker.kernel_state`) are passed as
    arrays and updated in place. Besides those (see the module docstring): ``late`` holds
    the actions whose (delayed) completion reaches the releases now, ``n_late`` of them;
    ``deliver_now`` delivers this step's completions at once (no communication latency);
    ``known`` ``[N]`` is what each robot knows to be released (``releases``' own row of
    released ends, or a copy the executor refreshes when robots fetch releases);
    ``completed`` is an ``[A]`` buffer receiving this step's
    completed actions (global indices); ``nxt`` ``[N, 2]`` / ``nxt_idx`` ``[N]`` cache each
    robot's next action end point (refreshed when its next action changes); ``params`` the
    tolerances and mode codes (``P_*``).

    Returns:
        ``(completions, newly_finished, moved, bad)``: number of actions completed, robots
        that finished, whether a robot that is being driven (commanded speed above the rest
        speed) is farther than the stall distance from ``anchor``, and ``-1`` or an action
        the releases refused (not released, or reported twice: a bookkeeping bug; nothing
        after it was delivered).
    """
    n = cur.shape[0]
    tol = params[P_TOL]
    htol = params[P_HTOL]
    alpha = params[P_ALPHA]
    turn = np.int8(params[P_TURN])
    hold = np.int8(params[P_HOLD])
    nc = 0
    moved = False
    sd2 = params[P_STALL_D] * params[P_STALL_D]
    rest = params[P_REST]
    confirm = params[P_CONFIRM] != 0.0
    merge = params[P_MERGE] != 0.0
    for i in range(n):
        changed[i] = settle[i]
        dx = pos[i, 0] - anchor[i, 0]
        dy = pos[i, 1] - anchor[i, 1]
        if dx * dx + dy * dy > sd2 and spd[i] > rest:  # driven, not just pushed around
            moved = True
        if finished[i]:
            continue
        if seg_end[i] >= 0:
            c0 = cur[i]
            if nxt_idx[i] != c0:  # per-robot copy of the next end point: no random access
                nxt[i, 0] = end_pos[c0, 0]
                nxt[i, 1] = end_pos[c0, 1]
                nxt_idx[i] = c0
            remaining = (nxt[i, 0] - pos[i, 0]) * dirs[i, 0] + (nxt[i, 1] - pos[i, 1]) * dirs[i, 1]
            if remaining > tol:
                continue
            se = seg_end[i]
            c = advance_passed(pos[i, 0], pos[i, 1], c0, se, end_pos, dirs[i, 0], dirs[i, 1], tol)
            if c > se and confirm:  # the segment's last move is confirmed only at rest on it
                if not arrived(i, pos, spd, tpos[i, 0], tpos[i, 1], dirs, params):
                    c = se
            if c != c0:
                for a in range(c0, c):
                    completed[nc] = a
                    nc += 1
                cur[i] = c
                changed[i] = True
        elif mode[i] == turn:
            err = abs(_wrap(tang[i] - ang[i]))
            if alpha < math.inf:
                err += angspd[i] * angspd[i] / (2.0 * alpha)
            if err <= htol:
                te = _turn_run_end(cur[i], max(known[i], cur[i]), kind, merge)
                for a in range(cur[i], te + 1):
                    completed[nc] = a
                    nc += 1
                cur[i] = te + 1
                mode[i] = hold
                changed[i] = True
    bad = deliver_kernel(late, n_late, releases, changed)
    if bad >= 0:
        bad = late[bad]
    elif deliver_now:
        bad = deliver_kernel(completed, nc, releases, changed)
        if bad >= 0:
            bad = completed[bad]
    for i in range(n):
        if changed[i] and not finished[i]:
            replan_robot(
                i,
                pos,
                spd,
                cur,
                seg_end,
                dirs,
                mode,
                tpos,
                tang,
                settle,
                finished,
                kind,
                heading,
                end_pos,
                run_end,
                goal_pos,
                last_is_move,
                last,
                known,
                params,
            )
    return (
        nc,
        finish_check(
            pos, spd, time, cur, last, goal_pos, dirs, finished, finish_t, mode, seg_end, params
        ),
        moved,
        bad,
    )


@njit(cache=True)
def finish_check(  # pragma: no cover - compiled
    pos, spd, time, cur, last, goal_pos, dirs, finished, finish_t, mode, seg_end, params,
):  # fmt: skip
    """Mark robots finished once their last action is done and they rest on their goal."""
    hold = np.int8(params[P_HOLD])
    count = 0
    for i in range(cur.shape[0]):
        if finished[i] or cur[i] < last[i]:
            continue
        if arrived(i, pos, spd, goal_pos[i, 0], goal_pos[i, 1], dirs, params):
            finished[i] = True
            finish_t[i] = time
            mode[i] = hold
            seg_end[i] = -1
            count += 1
    return count


@njit(cache=True)
def fetch_releases(  # pragma: no cover - compiled
    pos, spd, cur, seg_end, dirs, mode, tpos, tang, settle, finished,
    kind, heading, end_pos, run_end, goal_pos, last_is_move, last, released_end, known, params,
):  # fmt: skip
    """Robots fetch their releases: ``known`` catches up with ``released_end``.

    Every unfinished robot that learns of new actions is re-planned (:func:`replan_robot`).

    Returns:
        The number of robots that learned of new actions.
    """
    count = 0
    for i in range(cur.shape[0]):
        if known[i] == released_end[i]:
            continue
        known[i] = released_end[i]
        if finished[i]:
            continue
        count += 1
        replan_robot(
            i, pos, spd, cur, seg_end, dirs, mode, tpos, tang, settle, finished,
            kind, heading, end_pos, run_end, goal_pos, last_is_move, last, known, params,
        )  # fmt: skip
    return count
