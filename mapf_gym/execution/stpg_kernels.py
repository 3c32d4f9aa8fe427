"""Compiled (numba) helper of :class:`~mapf_gym.execution.passing.STPGExecutor`.

:func:`observe_stops` advances the robots' stop clocks once per control step in one pass
(the executor's delay detection), instead of a dozen array operations.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def observe_stops(
    speeds, angular_speeds, rest_speed, finished, cur, known, held, stopped, dt, detect
):  # pragma: no cover - compiled
    """Advance each robot's stop clock (s, in place) by one control step ``dt`` (s).

    A robot's clock runs while it stands still (``|speed| <= rest_speed`` m/s and
    ``|angular speed| < 1e-3`` rad/s) with work released (not ``finished``, ``cur <
    known``) and not ``held`` by the policy; otherwise it is reset to 0.

    Returns:
        Whether some robot's clock reached ``detect`` s in this step.
    """
    seen = False
    for r in range(len(stopped)):
        was = stopped[r]
        still = abs(speeds[r]) <= rest_speed and abs(angular_speeds[r]) < 1e-3
        busy = not finished[r] and cur[r] < known[r] and not held[r]
        stopped[r] = was + dt if still and busy else 0.0
        if stopped[r] >= detect and was < detect:
            seen = True
    return seen
