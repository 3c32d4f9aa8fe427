"""The binary min-heap of the compiled grid searches (space-time A* and SIPP).

Keys are int64 (the searches pack ``f``, conflicts and a tie-break into one key); values are
node indices. Both functions work in place on arrays the caller sizes; the caller keeps the
size (push before incrementing it, pop before decrementing it).
"""

from __future__ import annotations

import numba as nb


@nb.njit(cache=True)
def heap_push(hkey, hnode, size, key, node):
    """Insert ``node`` with ``key`` into the heap of ``size`` entries (room for one more)."""
    i = size
    hkey[i] = key
    hnode[i] = node
    while i > 0:
        p = (i - 1) >> 1
        if hkey[p] <= hkey[i]:
            break
        hkey[p], hkey[i] = hkey[i], hkey[p]
        hnode[p], hnode[i] = hnode[i], hnode[p]
        i = p


@nb.njit(cache=True)
def heap_pop(hkey, hnode, size):
    """Remove and return the node of least key from the heap of ``size > 0`` entries."""
    node = hnode[0]
    size -= 1
    hkey[0] = hkey[size]
    hnode[0] = hnode[size]
    i = 0
    while True:
        lc = 2 * i + 1
        if lc >= size:
            break
        m = lc
        if lc + 1 < size and hkey[lc + 1] < hkey[lc]:
            m = lc + 1
        if hkey[i] <= hkey[m]:
            break
        hkey[m], hkey[i] = hkey[i], hkey[m]
        hnode[m], hnode[i] = hnode[i], hnode[m]
        i = m
    return node
