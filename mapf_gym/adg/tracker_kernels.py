"""The compiled (numba) delivery kernel of :class:`~mapf_gym.adg.ADGTracker`.

:func:`deliver_kernel` reports a batch of completed actions to the tracker's state arrays in
one compiled pass, O(batch + type-2 successors): numba kernels (the executor's control step)
call it directly, Python code through :meth:`ADGTracker.deliver`. The state is the tuple
:attr:`ADGTracker.kernel_state`; the ``K_*`` constants name its entries.

Kept apart from :mod:`mapf_gym.adg.tracker` so that importing :mod:`mapf_gym.adg` does not
import numba.
"""

from __future__ import annotations

from numba import njit

# kernel_state layout: mutable state first, then the graph's (read-only) arrays
K_PENDING, K_DELIVERED, K_NEXT, K_RELEASED_END, K_COUNT = range(5)
K_SUCC_PTR, K_SUCC, K_ROBOT, K_ENDS = range(5, 9)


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
    pending, delivered, nxt, front, counter, succ_ptr, succ, robot_of, ends = state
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
        for e in range(succ_ptr[a], succ_ptr[a + 1]):
            d = succ[e]
            pending[d] -= 1
            if pending[d] == 0:
                q = robot_of[d]
                if front[q] == d:
                    g = d + 1
                    end = ends[q]
                    while g < end and pending[g] == 0:
                        g += 1
                    front[q] = g
                    changed[q] = True
    return -1
