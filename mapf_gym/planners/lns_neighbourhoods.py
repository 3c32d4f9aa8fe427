"""Destroy heuristics of MAPF-LNS (Li et al. 2021) and their adaptive selection.

A neighbourhood is a small set of robots whose paths are removed and replanned. Three
heuristics choose it:

* **random**: robots drawn uniformly;
* **agent-based**: the most delayed robot (path cost minus its shortest distance), not
  recently chosen, plus the robots that block random walks of cost-improving moves along its
  path (robots found at the walked cells at the walked timesteps);
* **intersection** (map-based): robots that visit the intersections (cells with more than two
  free neighbours) found by a breadth-first search from a random intersection.

:class:`AdaptiveWeights` picks a heuristic with probability proportional to its weight and
moves the weight of the chosen one towards its recent improvement (ALNS, with a reaction
factor) or decays it when the iteration did not improve.

Paths are flat cell indices per timestep (``cells[t]`` for ``t = 0..cost``); a robot stays
at its last cell (its goal) after its path ends.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence

import numba as nb
import numpy as np

from mapf_gym.errors import ConfigError
from mapf_gym.planners.heuristics import moves_and_stay

#: Names of the destroy heuristics, in the order :class:`AdaptiveWeights` indexes them.
HEURISTICS = ("random", "agent", "intersection")


class PathTable:
    """Which robot occupies a cell at a timestep, for the current paths of every robot.

    Attributes:
        num_cells: cells of the map (flat indices ``0..num_cells-1``).
    """

    def __init__(self, num_cells: int, horizon: int = 64):
        self.num_cells = int(num_cells)
        self._table = np.full((max(horizon, 1), self.num_cells), -1, dtype=np.int32)
        self._goal_agent = np.full(self.num_cells, -1, dtype=np.int32)
        self._goal_time = np.zeros(self.num_cells, dtype=np.int64)
        self._paths: dict[int, np.ndarray] = {}

    def _grow(self, length: int) -> None:
        if length > len(self._table):
            new = np.full((max(length, 2 * len(self._table)), self.num_cells), -1, np.int32)
            new[: len(self._table)] = self._table
            self._table = new

    def add(self, agent: int, cells: np.ndarray) -> None:
        """Record a robot's path (flat cells per timestep); it then holds its last cell."""
        cells = np.asarray(cells, dtype=np.int64)
        self._grow(len(cells))
        self._table[np.arange(len(cells)), cells] = agent
        self._goal_agent[cells[-1]] = agent
        self._goal_time[cells[-1]] = len(cells) - 1
        self._paths[agent] = cells

    def remove(self, agent: int) -> None:
        """Forget a robot's path."""
        cells = self._paths.pop(agent)
        t = np.arange(len(cells))
        mine = self._table[t, cells] == agent
        self._table[t[mine], cells[mine]] = -1
        if self._goal_agent[cells[-1]] == agent:
            self._goal_agent[cells[-1]] = -1

    def agents_at(self, cell: int, t: int) -> list[int]:
        """Robots at ``cell`` at timestep ``t`` (moving through it or parked on their goal)."""
        out = []
        if t < len(self._table) and self._table[t, cell] >= 0:
            out.append(int(self._table[t, cell]))
        g = int(self._goal_agent[cell])
        if g >= 0 and self._goal_time[cell] <= t and g not in out:
            out.append(g)
        return out

    def agents_visiting(self, cell: int) -> set[int]:
        """Robots that are at ``cell`` at some timestep."""
        col = self._table[:, cell]
        out = {int(a) for a in np.unique(col[col >= 0])}
        if self._goal_agent[cell] >= 0:
            out.add(int(self._goal_agent[cell]))
        return out


class CellVisits:
    """Which robots visit a cell at some time (for paths without a timestep grid).

    The kinodynamic model's paths are timed waypoints, so the agent and intersection
    heuristics use this index of *cells* instead of :class:`PathTable`'s (cell, timestep).

    Attributes:
        num_cells: cells of the map.
    """

    def __init__(self, num_cells: int):
        self.num_cells = int(num_cells)
        self._cells: list[set[int]] = [set() for _ in range(self.num_cells)]
        self._paths: dict[int, np.ndarray] = {}

    def add(self, agent: int, cells: np.ndarray) -> None:
        """Record the cells a robot's path passes (in any order, with repeats)."""
        visited = np.unique(np.asarray(cells, dtype=np.int64))
        for c in visited.tolist():
            self._cells[c].add(agent)
        self._paths[agent] = visited

    def remove(self, agent: int) -> None:
        """Forget a robot's path."""
        for c in self._paths.pop(agent).tolist():
            self._cells[c].discard(agent)

    def agents_visiting(self, cell: int) -> set[int]:
        """Robots whose path passes ``cell``."""
        return set(self._cells[cell])

    def cells_of(self, agent: int) -> np.ndarray:
        """Sorted cells of a robot's recorded path."""
        return self._paths[agent]


def delayed_agent(delays: np.ndarray, tabu: set[int], rng: np.random.Generator) -> int:
    """The most delayed robot outside ``tabu`` (ties at random), or -1 if none is delayed.

    ``tabu`` gets the chosen robot; it is cleared once it holds half of the robots or every
    delayed robot was tried.
    """
    delays = np.asarray(delays, dtype=np.float64)
    if len(tabu) * 2 > len(delays):
        tabu.clear()
    masked = delays.copy()
    if tabu:
        masked[np.fromiter(tabu, dtype=np.int64)] = -1
    if masked.max(initial=-1) <= 0:
        tabu.clear()
        masked = delays.copy()
    best = float(masked.max(initial=0))
    if best <= 0:
        return -1
    ties = np.flatnonzero(masked == best)
    agent = int(ties[int(rng.integers(len(ties)))])
    tabu.add(agent)
    return agent


def shared_cell_neighbourhood(
    visits: CellVisits, delays: np.ndarray, size: int, rng: np.random.Generator, tabu: set[int]
) -> list[int]:
    """The most delayed robot plus robots that pass the cells of its path (random subset).

    The agent-based heuristic for continuous-time paths: the robots sharing cells with the
    delayed robot's path are the ones that may have made it wait.
    """
    agent = delayed_agent(delays, tabu, rng)
    if agent < 0:
        return []
    met: set[int] = set()
    for c in visits.cells_of(agent).tolist():
        met |= visits.agents_visiting(c)
    met.discard(agent)
    others = sorted(met)
    if len(others) > size - 1:
        others = rng.choice(others, size=size - 1, replace=False).tolist()
    return sorted([agent, *(int(a) for a in others)])


def random_neighbourhood(num_agents: int, size: int, rng: np.random.Generator) -> list[int]:
    """``min(size, num_agents)`` distinct robots drawn uniformly, sorted."""
    size = min(size, num_agents)
    return sorted(int(a) for a in rng.choice(num_agents, size=size, replace=False))


@nb.njit(cache=True)
def _walk_kernel(table, goal_agent, goal_time, nbr, dist, agent, loc, start_t, upper, rand,
                 found, nfound, size):  # fmt: skip
    """Random walk (see :func:`agent_neighbourhood`); appends met robots to ``found``."""
    horizon = table.shape[0]
    opts = np.empty(5, np.int64)
    r = 0
    for t in range(start_t, upper):
        n = moves_and_stay(nbr, loc, opts)
        moved = False
        while n > 0:
            j = int(rand[r % len(rand)] * n)
            r += 1
            nxt = opts[j]
            if t + 1 + dist[nxt] < upper:
                met = np.full(3, -1, np.int64)
                if t + 1 < horizon:
                    met[0] = table[t + 1, nxt]
                    x = table[t, nxt]  # the reverse move nxt -> loc (a swap)
                    if x >= 0 and table[t + 1, loc] == x:
                        met[1] = x
                if goal_agent[nxt] >= 0 and goal_time[nxt] <= t + 1:
                    met[2] = goal_agent[nxt]
                for m in range(3):
                    x = met[m]
                    if x < 0 or x == agent:
                        continue
                    dup = False
                    for i in range(nfound):
                        if found[i] == x:
                            dup = True
                            break
                    if not dup and nfound < size:
                        found[nfound] = x
                        nfound += 1
                loc = nxt
                moved = True
                break
            opts[j] = opts[n - 1]
            n -= 1
        if not moved or nfound >= size:
            break
    return nfound


def _random_walk(
    agent: int,
    path: np.ndarray,
    start_t: int,
    dist: np.ndarray,
    nbr: np.ndarray,
    table: PathTable,
    found: np.ndarray,
    nfound: int,
    size: int,
    rng: np.random.Generator,
) -> int:
    """Walk from ``path[start_t]`` on steps that could still beat the robot's path cost.

    At each timestep a random neighbour (or the wait) is tried among those from which the goal
    can be reached before the path's current arrival; robots at the walked cell at the next
    timestep (or swapping with the step, or parked there) join ``found``. Stops when no step
    qualifies or ``size`` robots are found. Returns the new count.
    """
    upper = len(path) - 1
    rand = rng.random(4 * max(upper - start_t, 1))
    return int(
        _walk_kernel(
            table._table, table._goal_agent, table._goal_time, nbr, dist, int(agent),
            int(path[start_t]), int(start_t), int(upper), rand, found, int(nfound), int(size),
        )
    )  # fmt: skip


def agent_neighbourhood(
    paths: Sequence[np.ndarray],
    delays: np.ndarray,
    dists: Sequence[np.ndarray],
    nbr: np.ndarray,
    table: PathTable,
    size: int,
    rng: np.random.Generator,
    tabu: set[int],
) -> list[int]:
    """The agent-based neighbourhood around the most delayed robot outside ``tabu``.

    Args:
        paths: per robot, flat cells per timestep.
        delays: per robot, path cost minus shortest distance (timesteps).
        dists: per robot, distance (timesteps) from every cell to its goal, ``[num_cells]``.
        nbr: int ``[cells, 4]`` neighbour per heading or ``-1``
            (:meth:`~mapf_gym.maps.GridMap.neighbour_array`).
        table: the :class:`PathTable` of ``paths``.
        size: wanted neighbourhood size.
        rng: randomness.
        tabu: robots chosen recently as the delayed robot; updated in place (cleared once every
            delayed robot was tried or it holds half of the robots).

    Returns:
        Sorted robots (at most ``size``); may be smaller when few robots block the walks.
    """
    agent = delayed_agent(delays, tabu, rng)
    if agent < 0:
        return []
    found = np.full(size, -1, np.int64)
    found[0] = agent
    nfound = _random_walk(agent, paths[agent], 0, dists[agent], nbr, table, found, 1, size, rng)
    for _ in range(10):
        if nfound >= size:
            break
        a = int(found[int(rng.integers(nfound))])
        p = paths[a]
        t0 = int(rng.integers(len(p)))
        nfound = _random_walk(a, p, t0, dists[a], nbr, table, found, nfound, size, rng)
    return sorted(int(x) for x in found[:nfound])


def intersection_neighbourhood(
    neighbours: Sequence[Sequence[int]],
    table: PathTable,
    size: int,
    rng: np.random.Generator,
    degree: np.ndarray | None = None,
) -> list[int]:
    """Robots visiting the intersections reached by a BFS from a random intersection.

    Falls back to every free cell when the map has no intersection. ``degree`` (free
    neighbours per cell) may be passed to save recomputing it.
    """
    if degree is None:
        degree = np.array([len(n) for n in neighbours])
    is_inter = degree > 2
    if not is_inter.any():
        is_inter = degree > 0
    inter = np.flatnonzero(is_inter)
    if len(inter) == 0:
        return []
    root = int(inter[int(rng.integers(len(inter)))])
    out: set[int] = set()
    seen = {root}
    queue = deque([root])
    while queue and len(out) < size:
        v = queue.popleft()
        if is_inter[v]:
            out |= table.agents_visiting(v)
        for u in neighbours[v]:
            if u not in seen:
                seen.add(u)
                queue.append(u)
    if len(out) > size:
        chosen = rng.choice(sorted(out), size=size, replace=False)
        return sorted(int(a) for a in chosen)
    return sorted(out)


class AdaptiveWeights:
    """ALNS roulette over destroy heuristics.

    After each iteration the chosen heuristic's weight becomes
    ``w = r * max(0, gain) / size + (1 - r) * w`` when the plan improved by ``gain``
    timesteps, and ``w = (1 - d) * w`` otherwise (``r`` the reaction factor, ``d`` the decay).

    Attributes:
        weights: current weights, one per heuristic.
    """

    def __init__(self, count: int = len(HEURISTICS), reaction: float = 0.01, decay: float = 0.01):
        if not 0 < reaction <= 1 or not 0 <= decay < 1:
            raise ConfigError(
                f"reaction must be in (0, 1] and decay in [0, 1), got {reaction}, {decay}"
            )
        self.weights = np.ones(count, dtype=np.float64)
        self.reaction = float(reaction)
        self.decay = float(decay)

    def choose(self, rng: np.random.Generator) -> int:
        """Index of a heuristic drawn with probability proportional to its weight."""
        total = self.weights.sum()
        if total <= 0:
            return int(rng.integers(len(self.weights)))
        return int(rng.choice(len(self.weights), p=self.weights / total))

    def update(self, index: int, gain: float, size: int) -> None:
        """Reward (``gain > 0``) or decay heuristic ``index`` after replanning ``size`` robots."""
        if gain > 0:
            r = self.reaction
            self.weights[index] = r * gain / max(size, 1) + (1 - r) * self.weights[index]
        else:
            self.weights[index] *= 1 - self.decay
