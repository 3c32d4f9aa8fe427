"""Admissible high-level heuristics for CBS: vertex covers of conflict graphs.

CG (Felner et al. 2018): the robots are vertices and every cardinal conflict an edge; each
edge needs at least one of its robots to get one timestep longer, so the size of a minimum
vertex cover is a lower bound on the extra sum of costs. DG uses "dependent" pairs (their
joint MDD has no conflict-free path) as edges, and WDG (Li et al. 2019) weights each edge by
the exact extra cost ``w_ij`` of the pair, needing an edge-weighted vertex cover: integers
``x_i >= 0`` with ``x_i + x_j >= w_ij`` of least sum.

The covers are solved exactly per connected component by branch and bound; a component
larger than ``max_exact`` robots, or one that needs more than :data:`EXACT_BUDGET` search
nodes, falls back to a maximal-matching bound (still admissible).
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Mapping

#: Components above this many robots use the matching bound instead of an exact cover.
MAX_EXACT = 16
#: Branch-and-bound nodes per component before falling back to the matching bound.
EXACT_BUDGET = 5000
#: Component covers memoised before the memo is emptied.
COVER_MEMO_SIZE = 65536


def _components(edges: Mapping[tuple[int, int], int]) -> list[list[int]]:
    adj: dict[int, set[int]] = {}
    for (a, b), w in edges.items():
        if w > 0:
            adj.setdefault(a, set()).add(b)
            adj.setdefault(b, set()).add(a)
    seen: set[int] = set()
    comps = []
    for v in sorted(adj):
        if v in seen:
            continue
        stack, comp = [v], []
        seen.add(v)
        while stack:
            u = stack.pop()
            comp.append(u)
            for x in adj[u]:
                if x not in seen:
                    seen.add(x)
                    stack.append(x)
        comps.append(sorted(comp))
    return comps


def _matching_bound(edges: dict[tuple[int, int], int]) -> int:
    """Sum of weights over a greedy maximal matching (heaviest first): a lower bound."""
    used: set[int] = set()
    total = 0
    for (a, b), w in sorted(edges.items(), key=lambda e: (-e[1], e[0])):
        if a not in used and b not in used:
            used.update((a, b))
            total += w
    return total


def _greedy_cover(nodes: list[int], edges: dict[tuple[int, int], int]) -> int:
    """A feasible cover's weight: a greedy vertex cover, each at its heaviest edge's weight."""
    left = dict(edges)
    total = 0
    while left:
        degree: dict[int, int] = {}
        for a, b in left:
            degree[a] = degree.get(a, 0) + 1
            degree[b] = degree.get(b, 0) + 1
        v = max(sorted(degree), key=lambda u: degree[u])
        total += max(w for e, w in left.items() if v in e)
        left = {e: w for e, w in left.items() if v not in e}
    return total


def _exact_weighted(nodes: list[int], edges: dict[tuple[int, int], int], budget: int) -> int | None:
    """Least ``sum x`` with ``x_a + x_b >= w_ab`` by branch and bound.

    Returns ``None`` when more than ``budget`` search nodes would be needed.
    """
    nbrs: dict[int, list[tuple[int, int]]] = {v: [] for v in nodes}
    for (a, b), w in edges.items():
        nbrs[a].append((b, w))
        nbrs[b].append((a, w))
    order = sorted(nodes, key=lambda v: -len(nbrs[v]))
    pos = {v: i for i, v in enumerate(order)}
    later = [
        {e: w for e, w in edges.items() if pos[e[0]] >= i and pos[e[1]] >= i}
        for i in range(len(order) + 1)
    ]
    rest = [_matching_bound(sub) for sub in later]  # bound on edges among unassigned robots
    x: dict[int, int] = {}
    best = [_greedy_cover(nodes, edges)]
    calls = [0]

    def dfs(i: int, total: int) -> bool:
        calls[0] += 1
        if calls[0] > budget:
            return False
        if total + rest[i] >= best[0]:
            return True
        if i == len(order):
            best[0] = total
            return True
        v = order[i]
        need = 0  # least value satisfying the edges to assigned neighbours
        top = 0
        for u, w in nbrs[v]:
            top = max(top, w)
            if u in x:
                need = max(need, w - x[u])
        for val in range(need, top + 1):
            x[v] = val
            if not dfs(i + 1, total + val):
                return False
        del x[v]
        return True

    return best[0] if dfs(0, 0) else None


def weighted_vertex_cover(
    edges: Mapping[tuple[int, int], int],
    max_exact: int = MAX_EXACT,
    deadline: float | None = None,
    memo: dict[tuple, int] | None = None,
) -> int:
    """Least total weight of an edge-weighted vertex cover (see module doc).

    Args:
        edges: ``(robot a, robot b) -> w_ab >= 0`` (timesteps); edges with ``w = 0`` are ignored.
        max_exact: components with more robots use the matching bound.
        deadline: ``time.perf_counter()`` time after which the remaining components use the
            matching bound.
        memo: a dict the caller keeps across calls: component edges -> cover weight (a CBS
            search passes one, since its nodes share most components with their parents).

    Returns:
        A lower bound on the extra sum of costs (exact cover size when every component is small).

    Example:
        >>> weighted_vertex_cover({(0, 1): 1, (1, 2): 1, (0, 2): 1})
        2
        >>> weighted_vertex_cover({(0, 1): 2, (1, 2): 1})
        2
    """
    clean: dict[tuple[int, int], int] = {}
    for (a, b), w in edges.items():
        if w > 0 and a != b:
            key = (min(a, b), max(a, b))
            clean[key] = max(clean.get(key, 0), int(w))
    total = 0
    for comp in _components(clean):
        members = set(comp)
        sub = {e: w for e, w in clean.items() if e[0] in members}
        late = deadline is not None and time.perf_counter() >= deadline
        if len(comp) > max_exact or late:
            total += _matching_bound(sub)
            continue
        total += _component_cover(comp, sub, memo)
    return total


def _component_cover(
    comp: list[int], sub: dict[tuple[int, int], int], memo: dict[tuple, int] | None
) -> int:
    """Exact cover weight of one component (matching bound past the budget), memoised.

    CBS children share most components with their parent, so most calls are memo hits.
    """
    key = tuple(sorted(sub.items())) if memo is not None else ()
    found = memo.get(key) if memo is not None else None
    if found is None:
        exact = _exact_weighted(comp, sub, EXACT_BUDGET)
        found = _matching_bound(sub) if exact is None else exact
        if memo is not None:
            if len(memo) >= COVER_MEMO_SIZE:
                memo.clear()
            memo[key] = found
    return found


def vertex_cover(edges: Iterable[tuple[int, int]], max_exact: int = MAX_EXACT) -> int:
    """Size of a minimum vertex cover of an unweighted graph (CG and DG heuristics).

    Example:
        >>> vertex_cover([(0, 1), (1, 2), (2, 3)])
        2
    """
    return weighted_vertex_cover({e: 1 for e in edges}, max_exact)
