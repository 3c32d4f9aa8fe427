"""The compiled control step of :class:`~mapf_gym.sim.control.MotionController`.

One numba loop over every robot: heading PID, speed/position loops and the pure-pursuit
cross-track correction (the loops are described in :mod:`mapf_gym.sim.control`). Angles in
rad, positions in m, speeds in m/s and rad/s, ``params[0]`` the control period in s.
"""

from __future__ import annotations

import math

from numba import njit

from mapf_gym.sim.modes import ControlMode

# plain ints for the compiled kernels (numba receives ints, as before)
HOLD, TURN, DRIVE = int(ControlMode.HOLD), int(ControlMode.TURN), int(ControlMode.DRIVE)

_TWO_PI = 2.0 * math.pi
_INV_TWO_PI = 1.0 / _TWO_PI


@njit(cache=True, inline="always")
def _wrap(a: float) -> float:  # pragma: no cover - compiled
    """Wrap an angle to (-pi, pi]."""
    return a + _TWO_PI * math.floor((math.pi - a) * _INV_TWO_PI)


@njit(cache=True, inline="always")
def _stop_speed(dist: float, decel: float, dt: float) -> float:  # pragma: no cover - compiled
    """Largest speed from which braking by ``decel * dt`` per step stops within ``dist``."""
    if dist <= 0.0:
        return 0.0
    half = 0.5 * decel * dt
    return math.sqrt(half * half + 2.0 * decel * dist) - half


@njit(cache=True)
def command_kernel(  # noqa: PLR0913  # pragma: no cover - compiled
    pos, ang, spd, mode, tpos, tang, prev_mode, hold, line, unit, last_t,
    h_int, h_prev, s_int, s_prev, w_last, v_mem, params, v_out, w_out, ceil_out,
):  # fmt: skip
    """One control step for every robot (see the module docstring).

    Returns:
        The index of the first robot with an unknown mode, or -1.
    """
    dt = params[0]
    v_max = params[1]
    decel = params[2]
    w_max = params[3]
    alpha = params[4]
    hkp, hki, hkd = params[5], params[6], params[7]
    skp, ski, skd = params[8], params[9], params[10]
    pkp = params[11]
    lkp = params[12]
    tol = params[13]
    rest = params[14]
    align = params[15]
    tkp, tki, tkd = params[16], params[17], params[18]  # TURN-mode gains (control law)
    guard = params[19] != 0.0
    lag = params[20]
    margin = params[21]
    speed_pd = params[22] != 0.0
    dv_up = params[23] * dt  # the law's own speed-change limits per step (speed_pd)
    dv_down = decel * dt
    inv_dt = 1.0 / dt
    fade_k = 5.0 / v_max  # cross-track steering fully on from a fifth of top speed
    steer_max = 0.8 * align
    half = 0.5 * decel * dt  # _stop_speed(d) >= v_max and pkp * d >= v_max beyond this:
    cruise_from = ((v_max + half) ** 2 - half * half) / (2.0 * decel)
    if margin > 0.0:  # the law's curve margin * sqrt(2 b d), no final-approach cap
        cruise_from = v_max * v_max / (2.0 * decel * margin * margin)
        pkp = math.inf
    elif pkp > 0.0:
        cruise_from = max(cruise_from, v_max / pkp)
    else:
        pkp = math.inf  # position_kp = 0: no final-approach cap
    for i in range(pos.shape[0]):
        m = mode[i]
        if m < HOLD or m > DRIVE:
            return i
        theta = ang[i]
        v = spd[i]
        fresh = m != prev_mode[i]
        v_ref = 0.0
        if m == DRIVE:
            dx = tpos[i, 0] - pos[i, 0]
            dy = tpos[i, 1] - pos[i, 1]
            moved = False
            if not fresh:
                mx = tpos[i, 0] - last_t[i, 0]
                my = tpos[i, 1] - last_t[i, 1]
                if mx != 0.0 or my != 0.0:
                    # a new target off the current line (by more than the tolerance) starts a
                    # new line; one further along the same line keeps it
                    off = -math.sin(line[i]) * mx + math.cos(line[i]) * my
                    moved = abs(off) > tol
            far = dx * dx + dy * dy > tol * tol
            if not (fresh or moved) and far and v <= rest:
                # at rest, not at the target, and no progress possible along the line (pushed
                # off it, or past the target): start a new line from here, never get stuck
                moved = (dx * unit[i, 0] + dy * unit[i, 1]) <= tol
            if fresh or moved:
                line[i] = math.atan2(dy, dx) if far else theta
                unit[i, 0] = math.cos(line[i])
                unit[i, 1] = math.sin(line[i])
            last_t[i, 0] = tpos[i, 0]
            last_t[i, 1] = tpos[i, 1]
            ux = unit[i, 0]
            uy = unit[i, 1]
            along = dx * ux + dy * uy
            lateral = uy * dx - ux * dy  # n . (pos - target), n = u rotated by +90 deg
            ref = line[i]
            if lkp > 0.0 and lateral != 0.0:
                # aim at the line a look-ahead 1 / lateral_kp ahead, shrinking to the target
                # itself on the final approach (so lateral errors are gone on arrival);
                # faded in with speed, and kept inside the alignment cone (no stop to turn)
                look = min(1.0 / lkp, max(along, tol))
                steer = math.atan(lateral / look) * min(max(v * fade_k, 0.0), 1.0)
                if abs(steer) > 1e-12:  # float noise off axis-aligned lines: no effect
                    ref -= min(max(steer, -steer_max), steer_max)
            if along <= 0.0:
                v_ref = 0.0
            elif along >= cruise_from:  # far away: the stopping curve is above top speed
                v_ref = v_max
            elif margin > 0.0:
                v_ref = min(v_max, margin * math.sqrt(2.0 * decel * along))
            else:
                v_ref = min(v_max, _stop_speed(along, decel, dt), pkp * along)
            e = _wrap(ref - theta)
            off = abs(e)
            if off > align:  # facing away: turn in place first
                v_ref = 0.0
            elif off > 1e-3:
                v_ref *= math.cos(off)
        elif m == TURN:
            e = _wrap(tang[i] - theta)
        else:
            if fresh:
                hold[i] = theta
            e = _wrap(hold[i] - theta)
        # ---- heading PID with no-overshoot clamp (the law's turn loop in TURN mode) ----
        if fresh:
            h_int[i] = 0.0
            h_prev[i] = e
        if m == TURN:
            w = tkp * e + tki * h_int[i] + tkd * (e - h_prev[i]) * inv_dt
        else:
            w = hkp * e + hki * h_int[i] + hkd * (e - h_prev[i]) * inv_dt
        if m == TURN and not guard:
            w_c = min(max(w, -w_max), w_max)
        else:
            cap = abs(e) * inv_dt
            if alpha < math.inf:
                cap = min(cap, _stop_speed(abs(e), alpha, dt))
            cap = min(cap, w_max)
            if e >= 0.0:
                w_c = min(max(w, 0.0), cap)
            else:
                w_c = max(min(w, 0.0), -cap)
        if w_c == w:
            h_int[i] += e * dt  # conditional integration: no wind-up while clamped
        h_prev[i] = e
        if lag > 0.0:  # actuator lag: part of the last command is still being executed
            w_new = w_c
            w_c = (1.0 - lag) * w_c + lag * w_last[i]
            w_last[i] = w_new
        # ---- speed PID (acceleration command integrated into a speed command) ----
        if speed_pd:  # from the law's own last drive command, kept through turns and holds
            v = v_mem[i]
        es = v_ref - v
        if fresh:
            s_int[i] = 0.0
            s_prev[i] = es
        acc = skp * es + ski * s_int[i] + skd * (es - s_prev[i]) * inv_dt
        if speed_pd and m != DRIVE:  # turns and holds command no forward speed at all
            v_c = 0.0
            es = s_prev[i]
        elif speed_pd:  # the PID alone tracks the reference, within the law's own limits
            v_c = min(max(v + min(max(acc * dt, -dv_down), dv_up), 0.0), v_max)
            s_int[i] += es * dt
            v_mem[i] = v_c
        else:
            # The reference is a hard ceiling (it is the stopping curve): above it the robot
            # brakes straight to it (the World applies the deceleration limit); below it the
            # PID accelerates towards it without crossing it.
            v_c = v_ref if v >= v_ref else min(v + acc * dt, v_ref)
            v_c = min(max(v_c, 0.0), v_max)
            if v < v_ref and v_c == v + acc * dt:
                s_int[i] += es * dt
        s_prev[i] = es
        prev_mode[i] = m
        v_out[i] = v_c
        w_out[i] = w_c
        ceil_out[i] = max(v_ref, v_c)  # = v_ref unless the PID alone tracks it
    return -1
