"""LaCAM* on the rotation model, and the schedule that turns standard plans into rotation ones."""

from __future__ import annotations

import numpy as np
import pytest

from mapf_gym.errors import InvalidPlanError
from mapf_gym.maps import GridMap, Instance, random_instance, warehouse_map
from mapf_gym.plan import validate
from mapf_gym.planners import get
from mapf_gym.planners.constraints import GridPath
from mapf_gym.planners.lacam import _Search
from mapf_gym.planners.lacam_pibt_rotation import successors
from mapf_gym.planners.models import StandardModel, get_model
from mapf_gym.planners.rotation_schedule import schedule_rotation

OPEN = GridMap.from_ascii(
    """
    ........
    .@@..@@.
    ........
    ..@..@..
    ........
    """
)


def _headed(inst: Instance, seed: int) -> Instance:
    """The instance with random start headings (rotation plans depend on them)."""
    heads = np.random.default_rng(seed).integers(0, 4, inst.num_robots)
    return Instance(inst.grid, inst.starts, inst.goals, start_headings=heads)


def _checked(res, inst):
    assert res.status == "solved" and res.plan.model == "rotation", res.status
    report = validate(res.plan, inst)
    assert report.valid, report.errors[:3]
    assert res.soc == report.soc and res.soc >= res.stats["lower_bound"]
    return res


def _standard_cells(inst, seed):
    search = _Search(StandardModel().solver(inst), inst.num_robots,
                     np.random.default_rng(seed), 100_000)  # fmt: skip
    while search.goal is None and search.step():
        pass
    return [p.cells for p in search.paths()]


@pytest.mark.parametrize("seed", range(6))
def test_schedule_keeps_cells_and_orders(seed):
    # dense: following and PIBT's rotations (3+ robots moving round a cycle) both occur
    inst = _headed(random_instance(OPEN, 18, np.random.default_rng(seed)), seed)
    cells = _standard_cells(inst, seed)
    nbr = get_model("rotation").solver(inst).nbr
    heads = np.array([inst.start_heading(i) for i in range(inst.num_robots)])
    states = schedule_rotation(cells, heads, nbr)
    for c, s in zip(cells, states):
        keep = np.concatenate([[True], c[1:] != c[:-1]])
        moved = s >> 2
        assert np.array_equal(c[keep], moved[np.concatenate([[True], moved[1:] != moved[:-1]])])
        steps = list(zip(s[:-1].tolist(), s[1:].tolist()))
        assert all(b in successors(a, nbr) for a, b in steps)  # one rotation action a step
    # the same plan, as a rotation plan, passes the validator (no vertex or swap conflict)
    model = get_model("rotation")
    plan = model.to_plan([GridPath(s, s >> 2) for s in states], inst)
    assert validate(plan, inst).valid


def test_schedule_rejects_an_invalid_plan():
    # two robots swap cells in one step: the schedule cannot order them and says so
    nbr = np.array([[-1, 1, -1, -1], [-1, -1, -1, 0]])
    with pytest.raises(InvalidPlanError, match="rotation schedule stuck at timestep 0"):
        schedule_rotation([np.array([0, 1]), np.array([1, 0])], np.array([1, 3]), nbr)


@pytest.mark.parametrize("schedule", [True, False])
@pytest.mark.parametrize("seed", range(3))
def test_valid_rotation_plans(schedule, seed):
    inst = _headed(random_instance(OPEN, 12, np.random.default_rng(seed)), seed)
    res = get("lacam", refine=False, schedule=schedule).solve(
        inst, model="rotation", time_limit=20, seed=seed
    )
    _checked(res, inst)
    assert (res.stats["scheduled_soc"] is not None) == schedule


@pytest.mark.parametrize("schedule", [True, False])
def test_anytime_rotation_ends_optimal(schedule):
    inst = _headed(random_instance(GridMap.from_ascii("...\n...\n..."), 3,
                                   np.random.default_rng(4)), 4)  # fmt: skip
    out = list(
        get("lacam", schedule=schedule).iter_solutions(
            inst, model="rotation", time_limit=30, seed=2
        )
    )
    assert out and all(a.soc > b.soc for a, b in zip(out, out[1:]))
    final = get("lacam", schedule=schedule).solve(inst, model="rotation", time_limit=30, seed=2)
    assert final.stats["optimal"] and final.soc == out[-1].soc
    best = get("cbs").solve(inst, model="rotation", time_limit=30)
    assert best.status == "solved"
    assert final.stats["loss"] <= best.soc <= final.soc  # loss is what LaCAM* minimises


def test_rotation_infeasible_and_seeds():
    inst = Instance(GridMap.from_ascii("..."), [[0, 0], [1, 0]], [[1, 0], [0, 0]])
    res = get("lacam").solve(inst, model="rotation", time_limit=10)
    assert res.status == "infeasible" and res.plan is None
    inst = _headed(random_instance(OPEN, 16, np.random.default_rng(7)), 7)
    runs = [get("lacam", max_nodes=3000).solve(inst, model="rotation", time_limit=20, seed=3)
            for _ in range(2)]  # fmt: skip
    assert runs[0].soc == runs[1].soc
    for pa, pb in zip(runs[0].plan.paths, runs[1].plan.paths):
        assert np.array_equal(pa.cells, pb.cells) and np.array_equal(pa.headings, pb.headings)


def test_many_robots_on_a_warehouse():
    # the seeded rotation search at scale: 300 robots on a generated warehouse map
    grid = warehouse_map(4, 5, 6, 2, 1)
    inst = _headed(random_instance(grid, 300, np.random.default_rng(0)), 0)
    res = get("lacam", refine=False).solve(inst, model="rotation", time_limit=60, seed=0)
    _checked(res, inst)
    assert res.soc == res.stats["scheduled_soc"]
