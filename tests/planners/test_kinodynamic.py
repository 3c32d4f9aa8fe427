"""Kinodynamic MAPF model: primitives, SIPP low level, PP/PBS plans, validation, execution."""

from __future__ import annotations

import time

import numpy as np
import pytest

from mapf_gym.errors import ConfigError
from mapf_gym.maps import GridMap, Instance, load_instance, random_instance
from mapf_gym.plan import Plan, RobotPath, validate
from mapf_gym.planners import get, get_model
from mapf_gym.planners.kino_intervals import KinoPath, find_kino_conflicts
from mapf_gym.planners.kinodynamic import KinodynamicModel
from mapf_gym.planners.search import FOUND, TIMEOUT
from mapf_gym.robot import RobotModel

SMALL = ("..........", ".@@..@@...", "..........", "...@@..@@.", "..........", ".@........")


def _grid(rows) -> GridMap:
    return GridMap.from_ascii("\n".join(rows))


def _solve_one(inst: Instance, model: KinodynamicModel | None = None, agent: int = 0):
    model = model or KinodynamicModel()
    solver = model.solver(inst)
    out = solver.plan(agent, solver.new_table())
    assert out.status == FOUND
    return out.path, model.to_robot_path(out.path, inst, agent)


def test_three_cell_move_is_one_primitive_of_7_25_s():
    inst = Instance(_grid(["...."]), [[0, 0]], [[3, 0]], start_headings=[1])
    path, rp = _solve_one(inst)
    assert path.cost == pytest.approx(7.25)
    # every passed cell is listed, timed at its centre (no stop at cells 1 and 2)
    assert rp.cells.tolist() == [[0, 0], [1, 0], [2, 0], [3, 0]]
    robot = RobotModel()
    expected = [robot.straight_time_at(s, 3.0) for s in (0.0, 1.0, 2.0, 3.0)]
    np.testing.assert_allclose(rp.times, expected)
    assert rp.headings.tolist() == [1, 1, 1, 1]


@pytest.mark.parametrize(("heading", "turn"), [(0, 3.0), (2, 3.0), (3, 6.0)])
def test_turn_durations(heading, turn):
    inst = Instance(_grid(["..."]), [[0, 0]], [[1, 0]], start_headings=[heading])
    path, rp = _solve_one(inst)
    assert path.cost == pytest.approx(turn + 3.25)
    assert rp.cells.tolist() == [[0, 0], [0, 0], [1, 0]]
    assert rp.headings.tolist() == [heading, 1, 1]
    np.testing.assert_allclose(rp.times, [0.0, turn, turn + 3.25])


def test_default_heading_is_north():
    inst = Instance(_grid(["...", "..."]), [[0, 1]], [[0, 0]])
    path, rp = _solve_one(inst)
    assert path.cost == pytest.approx(3.25) and rp.headings.tolist() == [0, 0]


def test_robot_model_sets_durations():
    inst = Instance(_grid([".....", "....."]), [[0, 0]], [[4, 1]], start_headings=[1])
    slow = KinodynamicModel()
    fast = KinodynamicModel(RobotModel(max_speed=1.0, max_angular_speed=np.radians(60)))
    c_slow = _solve_one(inst, slow)[0].cost
    c_fast = _solve_one(inst, fast)[0].cost
    r = RobotModel()
    assert c_slow == pytest.approx(r.straight_time(4.0) + 3.0 + r.straight_time(1.0))
    rf = fast.robot
    assert c_fast == pytest.approx(rf.straight_time(4.0) + 1.5 + rf.straight_time(1.0))
    assert c_fast < c_slow
    assert get_model("kinodynamic", robot=fast.robot).robot is fast.robot


def test_max_cells_caps_moves():
    inst = Instance(_grid(["...."]), [[0, 0]], [[3, 0]], start_headings=[1])
    path, rp = _solve_one(inst, KinodynamicModel(max_cells=1))
    assert path.cost == pytest.approx(3 * 3.25)
    with pytest.raises(ConfigError):
        KinodynamicModel(max_cells=0)
    with pytest.raises(ConfigError):
        KinodynamicModel(k=-1)


def test_cost_to_go_is_exact_free_space_cost():
    """The SIPP heuristic equals a brute-force Dijkstra over the primitives."""
    import heapq

    grid = _grid(SMALL)
    model = KinodynamicModel()
    inst = Instance(grid, [[0, 0]], [[7, 4]])
    prims = model.primitives(inst)
    w, goal = grid.width, 4 * grid.width + 7
    assert np.isinf(prims.cost_to_go(1 * w + 1)).all()  # a blocked goal is never reached
    dist = prims.cost_to_go(goal)
    # forward Dijkstra from every state is expensive; do it from a few
    for start in (0 * 4 + 0, (2 * w + 3) * 4 + 2, (4 * w + 0) * 4 + 1):
        best = {start: 0.0}
        heap = [(0.0, start)]
        found = np.inf
        while heap:
            d, s = heapq.heappop(heap)
            if d > best[s]:
                continue
            c, h = divmod(s, 4)
            if c == goal:
                found = d
                break
            succ = [(c * 4 + (h + q) % 4, prims.turn_time(q)) for q in (1, 2, 3)]
            step = (-w, 1, w, -1)[h]
            for n in range(1, int(prims.run[s]) + 1):
                succ.append(((c + n * step) * 4 + h, prims.move_time(n)))
            for s2, cost in succ:
                if d + cost < best.get(s2, np.inf):
                    best[s2] = d + cost
                    heapq.heappush(heap, (d + cost, s2))
        assert dist[start] == pytest.approx(found)


def test_sipp_waits_inside_a_safe_interval():
    grid = _grid(["@.@", "...", "@.@"])
    inst = Instance(grid, [[0, 1], [1, 0]], [[2, 1], [1, 2]], start_headings=[1, 2])
    model = KinodynamicModel()
    solver = model.solver(inst)
    table = solver.new_table()
    first = solver.plan(0, table).path
    assert first.cost == pytest.approx(5.25)  # two cells east in one move
    table.reserve(first)
    centre = 1 * 3 + 1
    assert table.safe_intervals(centre) == [(-np.inf, 0.0), (5.25, np.inf)]
    second = solver.plan(1, table).path
    rp = model.to_robot_path(second, inst, 1)
    # waits at rest in its start cell until the crossing robot has reached its goal's centre
    assert rp.cells[:2].tolist() == [[1, 0], [1, 0]] and rp.headings[:2].tolist() == [2, 2]
    assert rp.times[1] == pytest.approx(5.25, abs=1e-5) and rp.times[1] > 5.25
    assert second.cost == pytest.approx(10.5, abs=1e-5)
    plan = model.to_plan([first, second], inst)
    assert plan.model == "kinodynamic" and validate(plan, inst, robot=RobotModel()).valid
    assert model.find_conflicts([first, second]) == []
    # a safety margin of k seconds delays it by k more
    robust = KinodynamicModel(k=1.0)
    solver = robust.solver(inst)
    table = solver.new_table()
    table.reserve(solver.plan(0, table).path)
    assert table.safe_intervals(centre) == [(-np.inf, -1.0), (6.25, np.inf)]
    assert solver.plan(1, table).path.cost == pytest.approx(11.5, abs=1e-5)


def test_goal_must_stay_safe_forever():
    inst = Instance(_grid(["....", "...."]), [[0, 0]], [[1, 0]], start_headings=[1])
    model = KinodynamicModel()
    solver = model.solver(inst)
    table = solver.new_table()
    # another robot drives through the goal cell (1, 0) between 22.625 s and 31.5 s
    other = KinoPath([3, 3, 2, 1, 1, 5], [3, 3, 3, 3, 2, 2], [0, 20, 22.625, 25.25, 28.25, 31.5])
    table.reserve(other)
    path = solver.plan(0, table).path
    # it may only enter its goal once the other robot has left it for good (31.5 s); the
    # fastest way in is the last cell of a longer move (2.625 s from entering to rest)
    assert path.occ_start[-1] >= 31.5 and path.occ_cell[-1] == 1
    assert path.cost == pytest.approx(31.5 + 2.625, abs=1e-5)
    table.release(other)
    assert solver.plan(0, table).path.cost == pytest.approx(3.25)


def test_validate_rejects_colliding_kinodynamic_plans():
    grid = _grid(["@.@", "...", "@.@"])
    inst = Instance(grid, [[0, 1], [1, 0]], [[2, 1], [1, 2]], start_headings=[1, 2])
    t2 = RobotModel().straight_time_at(1.0, 2.0)
    a = RobotPath([[0, 1], [1, 1], [2, 1]], [0.0, t2, 5.25], [1, 1, 1])

    def b(depart: float) -> RobotPath:
        return RobotPath([[1, 0], [1, 0], [1, 1], [1, 2]],
                         [0.0, depart, depart + t2, depart + 5.25], [2, 2, 2, 2])  # fmt: skip

    crash = Plan((a, b(2.0)), model="kinodynamic")
    report = validate(crash, inst)
    assert not report.valid and "robots 0 and 1" in report.errors[0]
    model = KinodynamicModel()
    paths = [KinoPath(p.cells[:, 1] * 3 + p.cells[:, 0], p.headings, p.times) for p in crash]
    found = model.find_conflicts(paths)
    assert found and found[0].cell == 4 and {found[0].a, found[0].b} == {0, 1}
    assert validate(Plan((a, b(5.25)), model="kinodynamic"), inst).valid
    # a 1 s margin rejects the near miss and the k-model sees the conflict too
    assert not validate(Plan((a, b(5.5)), model="kinodynamic"), inst, k=1.0).valid
    assert validate(Plan((a, b(6.25)), model="kinodynamic"), inst, k=1.0).valid
    late = [paths[0], KinoPath(paths[1].cells, paths[1].headings, paths[1].times + 3.5)]
    assert KinodynamicModel(k=1.0).find_conflicts(late) and not model.find_conflicts(late)


def _instances(movingai=None):
    grid = _grid(SMALL)
    out = [random_instance(grid, 6, np.random.default_rng(s), random_headings=True) for s in (0, 3)]
    if movingai is not None:
        out.append(
            load_instance(
                movingai / "maps" / "random-64-64-10.map",
                movingai / "scens" / "random-64-64-10-random-1.scen",
                15,
            )
        )
        out.append(load_instance(movingai / "maps" / "warehouse-10-20-10-2-1.map",
                                 movingai / "scens" / "warehouse-10-20-10-2-1-random-1.scen",
                                 12))  # fmt: skip
    return out


PLANNERS = [("pp", {}), ("pp-restarts", {"max_restarts": 3}), ("pbs", {})]


@pytest.mark.parametrize(("name", "options"), PLANNERS)
@pytest.mark.parametrize("k", [0.0, 1.5])
def test_planners_return_valid_kinodynamic_plans(name, options, k):
    for inst in _instances():
        result = get(name, **options).solve(inst, model="kinodynamic", k=k, time_limit=20, seed=1)
        assert result.status == "solved", (name, k, result.status)
        plan = result.plan
        assert plan.model == "kinodynamic" and plan.has_headings
        assert result.k == k and plan.metadata["k"] == k
        report = validate(plan, inst, k=k, robot=RobotModel())
        assert report.valid, report.errors[:3]
        assert result.soc == pytest.approx(plan.soc)


@pytest.mark.parametrize("name", ["pp", "pbs"])
def test_movingai_kinodynamic_plans_valid(movingai, name):
    for inst in _instances(movingai)[2:]:
        result = get(name).solve(inst, model="kinodynamic", k=0.5, time_limit=30, seed=0)
        assert result.status == "solved"
        assert validate(result.plan, inst, k=0.5, robot=RobotModel()).valid
        # every robot's cost is at least its free-space cost
        solver = KinodynamicModel().solver(inst)
        lower = np.array([solver.shortest_cost(i) for i in range(inst.num_robots)])
        assert np.all(result.plan.costs() >= lower - 1e-9)


def test_conflict_index_matches_find_conflicts():
    inst = random_instance(_grid(SMALL), 8, np.random.default_rng(3))
    model = KinodynamicModel(k=0.5)
    solver = model.solver(inst)
    empty = solver.new_table()
    paths = [solver.plan(i, empty).path for i in range(inst.num_robots)]  # independent: clash
    pairs = {(c.a, c.b) for c in model.find_conflicts(paths)}
    pairs = {(min(p), max(p)) for p in pairs}
    assert pairs
    index = model.conflict_index(inst)
    index.sync(paths)
    got = set()
    for i in range(inst.num_robots):
        robots, times = index.conflicting(i)
        assert np.all(times >= 0)
        got |= {(min(i, j), max(i, j)) for j in robots.tolist()}
    assert got == pairs
    first = model.find_conflicts(paths, first_only=True)
    assert len(first) == 1 and first[0].time == min(c.time for c in model.find_conflicts(paths))
    assert find_kino_conflicts([paths[0], None]) == []


def test_seeds_reproduce():
    inst = random_instance(_grid(SMALL), 7, np.random.default_rng(0))
    runs = [get("pp").solve(inst, model="kinodynamic", seed=s, time_limit=10) for s in (4, 4, 5)]
    assert all(r.solved for r in runs)
    a, b = runs[0].plan, runs[1].plan
    assert runs[0].soc == runs[1].soc != runs[2].soc  # another seed, another order
    assert all(
        np.array_equal(p.cells, q.cells) and np.array_equal(p.times, q.times) for p, q in zip(a, b)
    )


def test_timeouts_and_infeasible_are_clean():
    inst = random_instance(_grid(SMALL), 9, np.random.default_rng(6))
    model = KinodynamicModel()
    solver = model.solver(inst)
    out = solver.plan(0, solver.new_table(), max_expansions=1)
    assert out.status == TIMEOUT and out.path is None
    out = solver.plan(0, solver.new_table(), deadline=time.perf_counter() - 1)
    assert out.status == TIMEOUT
    t = time.perf_counter()
    result = get("pbs").solve(inst, model=model, time_limit=1e-4)
    assert result.status == "timeout" and result.plan is None
    assert time.perf_counter() - t < 1.0
    walled = Instance(_grid([".@."]), [[0, 0]], [[2, 0]])
    assert get("pp").solve(walled, model="kinodynamic").status == "infeasible"


def test_plans_build_adgs():
    from mapf_gym.adg import build_adg

    inst = random_instance(_grid(SMALL), 8, np.random.default_rng(2), random_headings=True)
    plan = get("pbs").solve(inst, model="kinodynamic", time_limit=10).plan
    adg = build_adg(plan, inst)
    assert adg.continuous and adg.num_robots == inst.num_robots


def _reference_cost(prims, table, start, heading, goal, dt=0.25, horizon=60.0):
    """Best arrival found by a time-discretised search (waits of ``dt`` s) checked exactly.

    Every path it finds is valid under the table, so the (optimal) SIPP cost can only be
    lower or equal; ``inf`` when it finds nothing within ``horizon``.
    """
    import heapq

    w = prims.width

    def clear(cell, lo, hi):
        return all(not (s < hi and lo < e) for s, e in table.blocked_intervals(cell))

    heap = [(0.0, start, heading, -np.inf)]  # time, cell, heading, entry time of the cell
    seen = set()
    while heap:
        t, c, h, entry = heapq.heappop(heap)
        key = (c, h, int(t / dt), entry == -np.inf)
        if key in seen or t > horizon:
            continue
        seen.add(key)
        if c == goal and clear(c, entry, np.inf):
            return t
        heapq.heappush(heap, (t + dt, c, h, entry))  # wait
        for q in (1, 2, 3):
            heapq.heappush(heap, (t + prims.turn_time(q), c, (h + q) % 4, entry))
        step = (-w, 1, w, -1)[h]
        for n in range(1, int(prims.run[c * 4 + h]) + 1):
            tau = prims.tau[n]
            cells = [c + j * step for j in range(n + 1)]
            ok = clear(c, entry, t + tau[1]) and all(
                clear(cells[j], t + tau[j - 1], t + tau[j + 1]) for j in range(1, n)
            )
            if ok and clear(cells[n], t + tau[n - 1], t + tau[n]):
                heapq.heappush(heap, (t + tau[n], cells[n], h, t + tau[n - 1]))
    return np.inf


@pytest.mark.parametrize("seed", range(6))
def test_sipp_is_optimal_against_a_discretised_search(seed):
    rng = np.random.default_rng(seed)
    grid = _grid(["....", ".@..", "...."])
    full = random_instance(grid, 3, rng, random_headings=True)
    model = KinodynamicModel()
    solver = model.solver(full)
    table = solver.new_table()
    for agent in (1, 2):
        out = solver.plan(agent, table)
        if out.status == FOUND:
            table.reserve(out.path)
    alone = Instance(grid, full.starts[:1], full.goals[:1], start_headings=full.start_headings[:1])
    single = model.solver(alone)
    out = single.plan(0, table)
    prims = model.primitives(alone)
    ref = _reference_cost(prims, table, int(single._starts[0]), int(single._heads[0]),
                          int(single._goals[0]))  # fmt: skip
    if out.status == FOUND:
        assert out.path.cost <= ref + 1e-4
        # and the SIPP path itself is clear of every reservation
        for c, s, e in zip(out.path.occ_cell, out.path.occ_start, out.path.occ_end):
            assert all(not (bs < e and s < be) for bs, be in table.blocked_intervals(int(c)))
    else:
        assert ref == np.inf


def _never_waits(path: RobotPath) -> bool:
    """Whether the plan has no wait waypoint (same cell and heading, later time).

    The ADG executor drops planned waits (a robot goes as soon as the ADG releases its next
    action), so a robot that waits in its plan may finish earlier than planned.
    """
    moved = np.any(path.cells[1:] != path.cells[:-1], axis=1)
    return not np.any(~moved & (path.headings[1:] == path.headings[:-1]))


#: Execution tolerance: with no uncertainty a robot finishes at most 1 % + 0.25 s after its
#: planned arrival (the 10 Hz controller confirms each primitive up to a control step late:
#: measured <= 0.033 s per primitive, <= 0.75 % on 30-100 agent movingai plans); a robot that
#: never waits finishes within that tolerance on both sides of its planned arrival.
REL_TOL, ABS_TOL = 0.01, 0.25


def _check_execution(plan: Plan, inst: Instance) -> None:
    from mapf_gym.execution import execute

    result = execute(plan, inst)
    assert result.status == "completed" and result.contacts == 0
    cost = plan.costs()
    late = np.asarray(result.finish_times) - cost
    tol = REL_TOL * cost + ABS_TOL
    assert np.all(late <= tol), (late.max(), tol[late.argmax()])
    on_time = np.array([_never_waits(p) for p in plan])
    assert on_time.any()
    assert np.all(np.abs(late[on_time]) <= tol[on_time])
    assert result.aet == pytest.approx(cost.mean(), rel=0.03)


def test_single_robot_execution_matches_plan_time():
    inst = Instance(_grid(["......", "......", "......"]), [[0, 0]], [[5, 2]], start_headings=[3])
    result = get("pp").solve(inst, model="kinodynamic")
    plan = result.plan
    # turn to south, 2 cells south in one move, turn to east, 5 cells east in one move
    robot = RobotModel()
    expected = 3.0 + robot.straight_time(2.0) + 3.0 + robot.straight_time(5.0)
    assert len(plan[0]) == 1 + 1 + 2 + 1 + 5
    assert result.soc == pytest.approx(expected)
    _check_execution(plan, inst)


def test_kinodynamic_plans_execute_close_to_planned_times():
    for seed in (0, 3):
        inst = random_instance(_grid(SMALL), 6, np.random.default_rng(seed), random_headings=True)
        _check_execution(get("pbs").solve(inst, model="kinodynamic", time_limit=20).plan, inst)


def test_movingai_kinodynamic_plans_execute_close_to_planned_times(movingai):
    inst = load_instance(movingai / "maps" / "random-64-64-10.map",
                         movingai / "scens" / "random-64-64-10-random-1.scen", 20)  # fmt: skip
    for name in ("pp", "pbs"):
        plan = get(name).solve(inst, model="kinodynamic", time_limit=30).plan
        _check_execution(plan, inst)


def test_pp_restarts_yields_improving_valid_kinodynamic_plans():
    inst = random_instance(_grid(SMALL), 7, np.random.default_rng(0))
    planner = get("pp-restarts", max_restarts=12)
    sols = list(planner.iter_solutions(inst, model="kinodynamic", k=0.5, time_limit=20, seed=2))
    assert sols
    socs = [s.soc for s in sols]
    assert all(b < a for a, b in zip(socs, socs[1:]))
    assert all(validate(s.plan, inst, k=0.5, robot=RobotModel()).valid for s in sols)
    assert all(s.elapsed is not None for s in sols)
