"""The compiled (numba) delivery kernel of :class:`~mapf_gym.adg.ADGTracker`.

:func:`deliver_kernel` reports a batch of completed actions to the tracker's state arrays in
one compiled pass, O(batch + type-2 successors): numba kernels (the executor's control step)
call it directly, Python code through :meth:`ADGTracker.deliver`. The state is the tuple
:attr:`ADGTracker.kernel_state`; the ``K_*`` constants name its entries.

Switchable passing orders (:mod:`mapf_gym.adg.passing`) live in the same state: each
dependency has an on/off flag (``K_EDGE_ON``), and a pair whose order is still open gates
both robots' arrivals. When a robot's frontier reaches its gated arrival, nothing else
pending and the robot within ``K_LOOKAHEAD[side]`` actions of it (side 0: the plan's first
robot, 1: the second), the robot claims the pass: the
other direction is switched off, atomically inside this single-threaded pass, so the two
robots can never both be released into the shared location. If ``K_LOOKAHEAD[3]`` is
``m >= 0``, the second robot claims only while the plan's first robot is still more than
``m`` actions before its own arrival (a pass against the plan only when the first robot is
far behind; the first robot's claim never waits on the other, so this cannot deadlock).
If ``K_LOOKAHEAD[2]`` is
``h >= 0``, the first robot's arrival of each *fixed* pair is held the same way until the
robot is within ``h`` actions of it, so that the pair stays switchable until then (a hold
waits only on the robot's own progress, so it never deadlocks). A plain ADG has every flag
on and no gates; the kernel then behaves exactly as before.

Kept apart from :mod:`mapf_gym.adg.tracker` so that importing :mod:`mapf_gym.adg` does not
import numba.
"""

from __future__ import annotations

from numba import njit

from mapf_gym.adg.arrays import PAIR_OPEN

# kernel_state layout: mutable state first, then the graph's (read-only) arrays
K_PENDING, K_DELIVERED, K_NEXT, K_RELEASED_END, K_COUNT = range(5)
K_SUCC_PTR, K_SUCC, K_ROBOT, K_ENDS = range(5, 9)
# switchable passing orders: edge flags and pair states (mutable), gates and pairs (static)
K_EDGE_ON, K_PAIR_STATE, K_GATE, K_PAIR_ARRIVE, K_PAIR_EDGE, K_LOOKAHEAD = range(9, 15)
# the second pair an arrival gates (the "consecutive" structure's visits join two pairs)
K_GATE_ALT = 15


@njit(cache=True)
def _claimable(g, state):  # pragma: no cover - compiled
    """Side (0 or 1) of the open pair whose only pending dependency gates ``g``, or -1."""
    pending, nxt, robot_of = state[K_PENDING], state[K_NEXT], state[K_ROBOT]
    p = state[K_GATE][g]
    if p < 0 or pending[g] != 1 or state[K_PAIR_STATE][p] != PAIR_OPEN:
        return -1
    arrive, look = state[K_PAIR_ARRIVE], state[K_LOOKAHEAD]
    side = 0 if arrive[p, 0] == g else 1
    if nxt[robot_of[g]] < g - look[side]:
        return -1  # not near enough yet: the claim waits until the robot approaches
    a0 = arrive[p, 0]
    if side == 1 and look[3] >= 0 and nxt[robot_of[a0]] >= a0 - look[3]:
        return -1  # against the plan only when the plan's first robot is far behind
    return side


@njit(cache=True)
def _first_of_fixed(g, p, state):  # pragma: no cover - compiled
    """Whether ``g`` is the arrival of the robot passing first at fixed pair ``p`` (-1: no)."""
    if p < 0:
        return False
    side = state[K_PAIR_STATE][p]
    return side != PAIR_OPEN and state[K_PAIR_ARRIVE][p, side] == g


@njit(cache=True)
def _held(g, hold, state):  # pragma: no cover - compiled
    """Whether ``g`` is the first robot's arrival of a fixed pair, still held back.

    The release waits until the robot is within ``hold`` actions, which keeps the pair's
    order switchable (:meth:`~mapf_gym.adg.switching.PassingTracker.flip`) till then.
    """
    if state[K_GATE][g] < 0:
        return False
    if not (
        _first_of_fixed(g, state[K_GATE][g], state)
        or _first_of_fixed(g, state[K_GATE_ALT][g], state)
    ):
        return False
    return state[K_NEXT][state[K_ROBOT][g]] < g - hold


@njit(cache=True)
def advance_front(r, state):  # pragma: no cover - compiled
    """Move robot ``r``'s frontier over satisfied actions, claiming open passes on the way.

    Returns:
        Whether the frontier moved.
    """
    pending, front, ends = state[K_PENDING], state[K_RELEASED_END], state[K_ENDS]
    g = front[r]
    start = g
    end = ends[r]
    hold = state[K_LOOKAHEAD][2]
    while g < end:
        if pending[g] == 0:
            if hold >= 0 and _held(g, hold, state):
                break
            g += 1
            continue
        side = _claimable(g, state)
        if side < 0:
            break
        p = state[K_GATE][g]
        state[K_PAIR_STATE][p] = side  # 0 = FORWARD, 1 = REVERSED: fixed from now on
        state[K_EDGE_ON][state[K_PAIR_EDGE][p, 1 - side]] = False
        pending[g] -= 1
    front[r] = g
    return g != start


@njit(cache=True)
def deliver_kernel(actions, count, state, changed):  # pragma: no cover - compiled
    """Report ``actions[:count]`` (global indices) complete, in order.

    Each action must exist, not have been reported before and be released when its turn in
    the batch comes (an action released by an earlier one of the same batch is fine). A
    robot's actions may arrive out of order (e.g. with latency jitter): its next action is
    the first one not reported yet.

    Args:
        actions: int64 array of global action indices.
        count: how many of them to deliver.
        state: :attr:`ADGTracker.kernel_state` (updated in place).
        changed: bool array ``[N]``; set for each robot whose released actions grew.

    Returns:
        ``-1``, or the position in ``actions`` of the first invalid action (those before it
        are delivered, it and those after it are not).
    """
    pending, delivered, nxt, front, counter = state[0], state[1], state[2], state[3], state[4]
    succ_ptr, succ, robot_of, ends, edge_on = state[5], state[6], state[7], state[8], state[9]
    gated = state[K_PAIR_STATE].shape[0] > 0
    num_actions = pending.shape[0]
    for k in range(count):
        a = actions[k]
        if a < 0 or a >= num_actions:
            return k
        r = robot_of[a]
        if delivered[a] or a >= front[r]:
            return k
        delivered[a] = True
        counter[0] += 1
        if nxt[r] == a:
            g = a + 1
            end = ends[r]
            while g < end and delivered[g]:
                g += 1
            nxt[r] = g
            if gated and front[r] < end and advance_front(r, state):
                changed[r] = True  # came near an open pass and claimed it
        for e in range(succ_ptr[a], succ_ptr[a + 1]):
            if not edge_on[e]:
                continue
            d = succ[e]
            pending[d] -= 1
            if pending[d] <= 1:
                q = robot_of[d]
                if front[q] == d and (pending[d] == 0 or gated) and advance_front(q, state):
                    changed[q] = True
    return -1


@njit(cache=True)
def settle_gates(state, changed):  # pragma: no cover - compiled
    """Let every robot whose frontier waits only on an open pass claim it (robot order)."""
    for r in range(state[K_RELEASED_END].shape[0]):
        if advance_front(r, state):
            changed[r] = True


@njit(cache=True)
def flip_kernel(p, state, changed):  # pragma: no cover - compiled
    """Reverse the fixed order of pair ``p`` if neither robot has been released into it.

    Returns:
        Whether the pair was flipped (False when it is open or already decided by
        execution: the robot passing first has its arrival released).
    """
    pstate = state[K_PAIR_STATE]
    if pstate[p] == PAIR_OPEN:
        return False
    first = pstate[p]  # side passing first now: 0 (FORWARD) or 1 (REVERSED)
    arrive = state[K_PAIR_ARRIVE]
    pending, front, robot_of = state[K_PENDING], state[K_RELEASED_END], state[K_ROBOT]
    a_first, a_second = arrive[p, first], arrive[p, 1 - first]
    if a_first < front[robot_of[a_first]] or state[K_DELIVERED][a_first]:
        return False
    edges, edge_on = state[K_PAIR_EDGE], state[K_EDGE_ON]
    edge_on[edges[p, first]] = False  # first's departure -> second's arrival: off
    edge_on[edges[p, 1 - first]] = True  # second's departure -> first's arrival: on
    pending[a_second] -= 1
    pending[a_first] += 1
    pstate[p] = 1 - first
    q = robot_of[a_second]
    if pending[a_second] == 0 and front[q] == a_second and advance_front(q, state):
        changed[q] = True
    return True
