"""Compiled (numba) inner loops of :class:`mapf_gym.sim.World`.

Each kernel makes one pass over the robots, so a control step costs a few microseconds for
1000 robots, well below the cost of the physics step itself.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def limit_and_pack(  # pragma: no cover - compiled
    v_cmd, w_cmd, v_prev, w_prev, theta, params, dist_v, dist_w, order, rec, vel_off, ang_off,
    v_out, w_out, trig, ceil,
):  # fmt: skip
    """Enforce the ceilings and limits on the commands and write body velocities into ``rec``.

    Args:
        v_cmd: ``[N]`` requested forward speeds, m/s.
        w_cmd: ``[N]`` requested turn rates, rad/s.
        v_prev: ``[N]`` forward speeds of the previous control step, m/s.
        w_prev: ``[N]`` turn rates of the previous control step, rad/s.
        theta: ``[N]`` headings at the start of the step, radians.
        params: ``[dt, v_max, dv_up, dv_down, w_max, dw_max]`` (dv/dw per step).
        dist_v: ``[N, 2]`` extra body velocity for this step (disturbance), m/s.
        dist_w: ``[N]`` extra angular velocity for this step, rad/s.
        order: ``[N]`` record row of robot ``i`` in pymunk's native body order.
        rec: ``[bodies, stride]`` batch records, written in place.
        vel_off: column of the velocity (x, y) in ``rec``.
        ang_off: column of the angular velocity in ``rec``.
        v_out: ``[N]`` receives the limited forward speeds, m/s.
        w_out: ``[N]`` receives the limited turn rates, rad/s.
        trig: ``[N, 3]`` cache of (angle, cos, sin) of each robot's last direction of motion:
            a robot driving straight on needs no new cos/sin.
        ceil: ``[N]`` forward-speed ceilings, m/s, applied before the limits (the
            deceleration limit wins: a robot cannot brake harder), or ``[0]`` for none.

    Returns:
        The index of the first robot with a non-finite command or a nan ceiling, or -1.
    """
    dt = params[0]
    v_max = params[1]
    dv_up = params[2]
    dv_down = params[3]
    w_max = params[4]
    dw_max = params[5]
    has_ceil = ceil.shape[0] > 0
    for i in range(v_cmd.shape[0]):
        v = v_cmd[i]
        w = w_cmd[i]
        if not (math.isfinite(v) and math.isfinite(w)):
            return i
        if has_ceil:
            c = ceil[i]
            if c != c:
                return i
            v = min(v, c)
        lo = max(v_prev[i] - dv_down, 0.0)
        hi = min(v_prev[i] + dv_up, v_max)
        v = min(max(v, lo), hi)
        w = min(max(w, w_prev[i] - dw_max), w_prev[i] + dw_max)
        w = min(max(w, -w_max), w_max)
        v_out[i] = v
        w_out[i] = w
        r = order[i]
        if v != 0.0:
            mid = theta[i] + 0.5 * w * dt  # heading at mid-step: the chord of the arc
            if mid != trig[i, 0]:
                trig[i, 0] = mid
                trig[i, 1] = math.cos(mid)
                trig[i, 2] = math.sin(mid)
            rec[r, vel_off] = v * trig[i, 1] + dist_v[i, 0]
            rec[r, vel_off + 1] = v * trig[i, 2] + dist_v[i, 1]
        else:
            rec[r, vel_off] = dist_v[i, 0]
            rec[r, vel_off + 1] = dist_v[i, 1]
        rec[r, ang_off] = w + dist_w[i]
    return -1


@njit(cache=True)
def add_motion_error(  # noqa: D417  # pragma: no cover - compiled
    d_vel, d_ang, theta, v_out, w_out, dt, order, rec, vel_off, ang_off, trig, ceil,
):  # fmt: skip
    """Add execution errors to the body velocities in ``rec`` (after :func:`limit_and_pack`).

    With ceilings, the component of ``d_vel`` along the direction of motion (the chord of the
    step's arc) is cut so that the forward speed stays within ``max(ceil, v_out)``; the
    sideways component is kept.

    Args:
        d_vel: ``[N, 2]`` velocity errors, m/s (world frame).
        d_ang: ``[N]`` turn-rate errors, rad/s.
        theta: ``[N]`` headings at the start of the step, radians.
        v_out: ``[N]`` limited forward speeds of the step, m/s.
        w_out: ``[N]`` limited turn rates of the step, rad/s.
        dt: step length, seconds.
        order, rec, vel_off, ang_off, trig: as for :func:`limit_and_pack`.
        ceil: ``[N]`` forward-speed ceilings, m/s, or ``[0]`` for none.

    Returns:
        The index of the first robot with a non-finite error, or -1.
    """
    has_ceil = ceil.shape[0] > 0
    for i in range(d_vel.shape[0]):
        dx = d_vel[i, 0]
        dy = d_vel[i, 1]
        da = d_ang[i]
        if not (math.isfinite(dx) and math.isfinite(dy) and math.isfinite(da)):
            return i
        if has_ceil and (dx != 0.0 or dy != 0.0):
            mid = theta[i] + 0.5 * w_out[i] * dt
            if mid != trig[i, 0]:
                trig[i, 0] = mid
                trig[i, 1] = math.cos(mid)
                trig[i, 2] = math.sin(mid)
            ux = trig[i, 1]
            uy = trig[i, 2]
            excess = dx * ux + dy * uy - max(ceil[i] - v_out[i], 0.0)
            if excess > 0.0:
                dx -= excess * ux
                dy -= excess * uy
        r = order[i]
        rec[r, vel_off] += dx
        rec[r, vel_off + 1] += dy
        rec[r, ang_off] += da
    return -1


@njit(cache=True)
def unpack_and_separation(  # pragma: no cover - compiled
    rec, order, ang_off, pos_off, pos, ang, ref, pairs, npairs, half_skin,
):  # fmt: skip
    """Copy body state from batch records, then the smallest distance over the listed pairs.

    Angles are wrapped to (-pi, pi]. ``rec`` is ``[bodies, stride]`` with the angle at column
    ``ang_off`` and the position at ``pos_off``; ``order`` maps robots to record rows.

    ``pairs[:npairs]`` is a Verlet neighbour list built by :func:`neighbour_pairs` at the
    positions ``ref``: every pair closer than ``horizon + 2 half_skin`` then. While no robot
    has moved more than ``half_skin`` since, it contains every pair closer than ``horizon``
    now, so the minimum over it is exact below the horizon.

    Returns:
        The smallest centre distance over the listed pairs (``inf`` if none), or -1 when a
        robot moved more than ``half_skin`` and the list must be rebuilt.
    """
    two_pi = 2.0 * math.pi
    limit = half_skin * half_skin
    stale = False
    for i in range(pos.shape[0]):
        r = order[i]
        a = rec[r, ang_off]
        ang[i] = a + two_pi * math.floor((math.pi - a) / two_pi)
        x = rec[r, pos_off]
        y = rec[r, pos_off + 1]
        pos[i, 0] = x
        pos[i, 1] = y
        dx = x - ref[i, 0]
        dy = y - ref[i, 1]
        if dx * dx + dy * dy > limit:
            stale = True
    if stale:
        return -1.0
    best = math.inf
    for k in range(npairs):
        i = pairs[k, 0]
        j = pairs[k, 1]
        dx = pos[j, 0] - pos[i, 0]
        dy = pos[j, 1] - pos[i, 1]
        best = min(best, dx * dx + dy * dy)
    return math.sqrt(best)


@njit(cache=True)
def neighbour_pairs(pos, reach, nbx, nby, head, nxt, pairs):  # pragma: no cover - compiled
    """List every robot pair closer than ``reach`` (a cell list with bins of side ``reach``).

    Args:
        pos: ``[N, 2]`` positions, metres (bins start at -reach, so slightly negative
            coordinates are fine; out-of-range positions are clamped to the border bins).
        reach: pair distance and bin side, metres.
        nbx: number of bins along x.
        nby: number of bins along y.
        head: ``[nbx * nby]`` int64 work array, all -1 on entry and on return.
        nxt: ``[N]`` int64 work array.
        pairs: ``[capacity, 2]`` int64 output.

    Returns:
        ``(count, smallest)``: the number of pairs closer than ``reach`` (when it exceeds the
        capacity only the first ``capacity`` were stored: grow and call again) and the
        smallest centre distance among all pairs in the same or adjacent bins, metres (exact
        when below ``reach``; ``inf`` if there are none).
    """
    n = pos.shape[0]
    cap = pairs.shape[0]
    bins = np.empty(n, dtype=np.int64)
    for i in range(n):
        bx = min(max(int(math.floor(pos[i, 0] / reach)) + 1, 0), nbx - 1)
        by = min(max(int(math.floor(pos[i, 1] / reach)) + 1, 0), nby - 1)
        b = by * nbx + bx
        bins[i] = b
        nxt[i] = head[b]
        head[b] = i
    best = math.inf
    reach2 = reach * reach
    count = 0
    for i in range(n):
        b = bins[i]
        bx = b % nbx
        by = b // nbx
        px = pos[i, 0]
        py = pos[i, 1]
        # same bin: the robots after i in the bin's list; then the half stencil E, SW, S, SE
        for k in range(5):
            if k == 0:
                j = nxt[i]
            else:
                x = bx + (1, -1, 0, 1)[k - 1]
                y = by + (0, 1, 1, 1)[k - 1]
                if x < 0 or x >= nbx or y >= nby:
                    continue
                j = head[y * nbx + x]
            while j >= 0:
                dx = pos[j, 0] - px
                dy = pos[j, 1] - py
                d = dx * dx + dy * dy
                best = min(best, d)
                if d < reach2:
                    if count < cap:
                        pairs[count, 0] = i
                        pairs[count, 1] = j
                    count += 1
                j = nxt[j]
    for i in range(n):
        head[bins[i]] = -1
    return count, math.sqrt(best)


@njit(cache=True, inline="always")
def _row_of(body, sorted_ids, rows):  # pragma: no cover - compiled
    """Record row of the body with id ``body`` (binary search), -1 if not a robot."""
    lo = 0
    hi = sorted_ids.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if sorted_ids[mid] < body:
            lo = mid + 1
        else:
            hi = mid
    if lo < sorted_ids.shape[0] and sorted_ids[lo] == body:
        return rows[lo]
    return -1


@njit(cache=True)
def block_contacts(  # pragma: no cover - compiled
    rec, vel_off, arb_int, int_cols, arb_float, nrm_off, sorted_ids, rows, passes
):
    """Remove velocity components that drive bodies into the obstacles they touch.

    pymunk integrates positions *before* it solves contacts, so a velocity set from outside
    every control step would push a body a little further into whatever it touches each step.
    For every touching pair (from pymunk's arbiters) the part of each robot's velocity along
    the contact normal towards the other shape is removed (``passes`` Gauss-Seidel sweeps, for
    robots touching several things). pymunk's own position bias still separates overlaps.

    Args:
        rec: ``[bodies, stride]`` batch records of the velocities about to be set (in place).
        vel_off: column of the velocity (x, y) in ``rec``.
        arb_int: ``[K, stride]`` arbiter ints.
        int_cols: columns of body A id, body B id and contact count in ``arb_int``.
        arb_float: ``[K, stride]`` arbiter floats.
        nrm_off: column of the contact normal (x, y), pointing from A to B, in ``arb_float``.
        sorted_ids: ``[bodies]`` native body ids, sorted.
        rows: ``[bodies]`` record row of each id in ``sorted_ids``; -1 for non-robots.
        passes: number of sweeps.
    """
    k_n = arb_int.shape[0]
    row_a = np.empty(k_n, dtype=np.int64)
    row_b = np.empty(k_n, dtype=np.int64)
    for k in range(k_n):
        if arb_int[k, int_cols[2]] == 0:
            row_a[k] = -1
            row_b[k] = -1
        else:
            row_a[k] = _row_of(arb_int[k, int_cols[0]], sorted_ids, rows)
            row_b[k] = _row_of(arb_int[k, int_cols[1]], sorted_ids, rows)
    for _ in range(passes):
        for k in range(k_n):
            nx = arb_float[k, nrm_off]
            ny = arb_float[k, nrm_off + 1]
            for side in range(2):
                r = row_a[k] if side == 0 else row_b[k]
                if r < 0:
                    continue
                sx = nx if side == 0 else -nx  # direction from this body to the other
                sy = ny if side == 0 else -ny
                into = rec[r, vel_off] * sx + rec[r, vel_off + 1] * sy
                if into > 0.0:
                    rec[r, vel_off] -= into * sx
                    rec[r, vel_off + 1] -= into * sy
