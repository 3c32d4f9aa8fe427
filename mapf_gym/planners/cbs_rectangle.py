"""Rectangle reasoning for CBS (after Li et al. 2019; k-robust after Chen et al. 2021).

Two robots that leave their starts on shortest Manhattan paths in the same x and y
directions and meet at a cell can usually swap the order in which they pass through a whole
rectangle of cells: plain CBS then splits once per cell. The rectangle split branches once,
on two **barriers**:

Flip the axes so both robots move towards larger ``x`` and ``y``. Let ``L`` be the robot
whose start has the smaller ``x`` (ties: the larger ``y``; it enters from the left) and
``T`` the other one (from the top). The split needs ``s_T.y <= s_L.y`` and start
anti-diagonals ``S = s.x + s.y`` that differ by at most ``k``: ``|S_L - S_T| <= k``.
``Rs = (s_T.x, s_L.y)``; ``e_L``, ``e_T`` are where their Manhattan-consistent path prefixes
end; if ``e_L.x >= e_T.x`` and ``e_T.y >= e_L.y`` let ``Rg = (e_T.x, e_L.y)`` (the
start-based rectangle). The **grown** rectangle (``grown=True``; CBS tries it after corridor
reasoning, which is stronger in aisles) instead grows ``Rg`` from the conflict cell, one
column or row at a time, while both current Manhattan prefixes still cross the far column
and row (any ``Rg >= Rs`` is sound; the larger, the longer the barriers). The branches:

* ``L`` may not be at any ``(Rg.x, y)``, ``Rs.y <= y <= Rg.y``, during ``[t, t + r]`` with
  ``t = |(Rg.x, y) - s_L|``;
* ``T`` may not be at any ``(x, Rg.y)``, ``Rs.x <= x <= Rg.x``, during ``[t, t + r]`` with
  ``t = |(x, Rg.y) - s_T|``;

with ``r = min(1, k - |S_L - S_T|)`` (0 for ``k = 0``: one time per cell).

**Sound** (no solution lost): a robot at cell ``v`` at time ``|v - s| + d``, ``d <= 1``, got
there on a monotone staircase from its start with ``d`` waits (a move away from ``v`` would
need a move back: two extra steps), so it was at each cell ``w`` of that staircase at a time
``(w.x + w.y) - S + d_w`` with ``0 <= d_w <= d``. If both robots break their barrier, ``L``'s
staircase runs from column ``s_L.x <= Rs.x`` to column ``Rg.x`` inside rows
``[Rs.y, Rg.y]``, crossing the rectangle from its left side to its right side, and ``T``'s
runs from row ``s_T.y <= Rs.y`` to row ``Rg.y`` inside columns ``[Rs.x, Rg.x]``, crossing it
from the top to the bottom; so they share a cell ``w``. ``L`` is there at
``(w.x + w.y) - S_L + d_L`` and ``T`` at ``(w.x + w.y) - S_T + d_T``: at most
``|S_L - S_T| + r <= k`` apart, a (``k``-robust) vertex conflict. So
every conflict-free pair of paths obeys one branch. With ``k = 0`` both starts lie on one
anti-diagonal (Li et al.'s rectangle); with ``k >= 1`` the split also takes **following**
conflicts, where one robot crosses the other's path up to ``k`` steps behind it (Chen et
al.'s k-robust rectangles): plain CBS moves such a conflict one cell along the rectangle per
split. This holds for any model (a rotation robot's turn in place counts as a wait, so it
reaches ``v`` by ``|v - s| + 1`` only with at most one turn: the split rarely applies
there). It needs both current paths to be Manhattan-consistent from the start up to the
conflict; otherwise the caller splits plainly.
"""

from __future__ import annotations

import numpy as np

from mapf_gym.planners.cbs_reasoning import VERTEX, Branch, Branches
from mapf_gym.planners.conflicts import Conflict


def manhattan_prefix(cells: np.ndarray, width: int) -> int:
    """Last time ``t`` such that the path is at distance ``t`` from its start at every ``t' <= t``.

    Args:
        cells: the robot's flat cell path, times ``0..arrival``.
        width: map width (flat cell ``y * width + x``).
    """
    x, y = cells % width, cells // width
    d = np.abs(x - x[0]) + np.abs(y - y[0])
    off = np.flatnonzero(d != np.arange(len(cells)))
    return int(off[0]) - 1 if len(off) else len(cells) - 1


def _sign(*values: int) -> int:
    """The common direction of several coordinate changes (0 if none move, None if they clash)."""
    signs = {int(np.sign(v)) for v in values} - {0}
    if len(signs) > 1:
        raise ValueError
    return signs.pop() if signs else 0


def rectangle_split(
    c: Conflict,
    cells: tuple[np.ndarray, np.ndarray],
    width: int,
    height: int,
    k: int = 0,
    grown: bool = False,
) -> Branches | None:
    """The rectangle split of vertex conflict ``c`` (see the module docstring), or ``None``.

    Args:
        c: the conflict; only vertex conflicts qualify (robots up to ``k`` steps apart).
        cells: the two robots' flat cell paths (``c.a``'s first).
        width: map width (cells).
        height: map height (cells).
        k: robustness (timesteps): the starts' anti-diagonals may differ by up to ``k``.
        grown: build the rectangle grown from the conflict cell instead of the start-based one.
    """
    if c.kind != "vertex" or abs(c.t_a - c.t_b) > k:
        return None
    ends = [manhattan_prefix(p, width) for p in cells]
    if ends[0] < c.t_a or ends[1] < c.t_b:
        return None
    s = [(int(p[0]) % width, int(p[0]) // width) for p in cells]
    e = [(int(p[t]) % width, int(p[t]) // width) for p, t in zip(cells, ends)]
    try:
        fx = _sign(e[0][0] - s[0][0], e[1][0] - s[1][0]) or 1
        fy = _sign(e[0][1] - s[0][1], e[1][1] - s[1][1]) or 1
    except ValueError:
        return None
    s = [(fx * x, fy * y) for x, y in s]
    e = [(fx * x, fy * y) for x, y in e]
    delta = abs(s[0][0] + s[0][1] - s[1][0] - s[1][1])
    if s[0] == s[1] or delta > k:
        return None
    left = 0 if (s[0][0], -s[0][1]) < (s[1][0], -s[1][1]) else 1
    top = 1 - left
    (sl, st), (el, et) = (s[left], s[top]), (e[left], e[top])
    if st[1] > sl[1]:
        return None
    flip = (fx, fy, width, height, min(1, k - delta))
    rs = (st[0], sl[1])
    if not grown:
        if el[0] >= et[0] and et[1] >= el[1]:
            return _branches(c, cells, left, rs, (et[0], el[1]), (sl, st), flip)
        return None
    # the largest rectangle from the conflict cell that both paths cross
    lo = [_first_entries(cells[who][: ends[who] + 1], fx, fy, width, axis)
          for who, axis in ((left, 0), (top, 1))]  # fmt: skip
    w = (fx * (c.cell % width), fy * (c.cell // width))
    return _branches(c, cells, left, rs, _grow(w, *lo), (sl, st), flip)


def _first_entries(cells: np.ndarray, fx: int, fy: int, width: int, axis: int) -> dict[int, int]:
    """Per flipped column (``axis=0``; per row: ``1``), the least other coordinate on the path."""
    xy = np.stack([fx * (cells % width), fy * (cells // width)], axis=1)
    out: dict[int, int] = {}
    for key, other in zip(xy[:, axis].tolist(), xy[:, 1 - axis].tolist()):
        out[key] = min(out.get(key, other), other)
    return out


def _grow(w: tuple[int, int], lo_l: dict[int, int], lo_t: dict[int, int]) -> tuple[int, int]:
    """Grow ``Rg`` from cell ``w`` while ``L`` still crosses its column and ``T`` its row.

    ``lo_l[x]``: the least row of ``L``'s Manhattan prefix in column ``x``; ``lo_t[y]``: the
    least column of ``T``'s in row ``y``. Both grow monotonically, so this stops.
    """
    gx, gy = w
    while True:
        if lo_l.get(gx + 1, gy + 1) <= gy:
            gx += 1
        elif lo_t.get(gy + 1, gx + 1) <= gx:
            gy += 1
        else:
            return gx, gy


def _branches(
    c: Conflict,
    cells: tuple[np.ndarray, np.ndarray],
    left: int,
    rs: tuple[int, int],
    rg: tuple[int, int],
    starts: tuple[tuple[int, int], tuple[int, int]],
    flip: tuple[int, int, int, int, int],
) -> Branches | None:
    """The two barrier branches of rectangle ``rs..rg`` (flipped coordinates), or ``None``.

    ``None`` when the rectangle is empty or a current path already obeys its barrier.
    """
    if rg[0] < rs[0] or rg[1] < rs[1]:
        return None
    bar_l = [(rg[0], y) for y in range(rs[1], rg[1] + 1)]
    bar_t = [(x, rg[1]) for x in range(rs[0], rg[0] + 1)]
    out = []
    for who, bar, start in ((left, bar_l, starts[0]), (1 - left, bar_t, starts[1])):
        cons = _barrier(bar, start, *flip)
        path = cells[who]
        if not any(t < len(path) and path[t] == cell for _, cell, t, _ in cons):
            return None  # the current path obeys the barrier: no progress
        out.append(Branch((c.a, c.b)[who], tuple(cons)))
    return out


def _barrier(
    bar: list[tuple[int, int]],
    start: tuple[int, int],
    fx: int,
    fy: int,
    width: int,
    height: int,
    late: int,
) -> list[tuple[int, int, int, int]]:
    """Vertex constraints of a barrier: each flipped cell on the map during ``[t, t + late]``.

    ``t`` is the cell's Manhattan distance from ``start`` (timesteps); ``late`` is 0 or 1.
    """
    cons = []
    for x, y in bar:
        t = abs(x - start[0]) + abs(y - start[1])
        gx, gy = fx * x, fy * y
        if 0 <= gx < width and 0 <= gy < height:
            cons.append((VERTEX, gy * width + gx, t, t + late))
    return cons
