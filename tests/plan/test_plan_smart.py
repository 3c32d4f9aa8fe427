"""Every third-party plan in ../shared/smart-plans reads, validates and has its published SoC."""

import re

import pytest

from mapf_gym.maps import load_instance
from mapf_gym.plan import validate
from mapf_gym.plan.io import format_plan, read_plan


def published(readme: str) -> dict[tuple[str, int], tuple[int, int]]:
    """(map, agents) -> (sum of costs, makespan), from the README's markdown table."""
    out = {}
    for line in readme.splitlines():
        cols = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cols) != 4 or not re.fullmatch(r"[\d /]+", cols[1]):
            continue
        agents, socs, spans = (re.findall(r"\d+", c) for c in cols[1:])
        assert len(agents) == len(socs) == len(spans), line
        for a, s, m in zip(agents, socs, spans):
            out[(cols[0], int(a))] = (int(s), int(m))
    return out


@pytest.fixture(scope="module")
def table(smart_plans):
    t = published((smart_plans / "README.md").read_text())
    assert len(t) >= 20
    return t


def plan_files(smart_plans):
    files = sorted(smart_plans.glob("*.paths.txt"))
    assert files, f"no plans in {smart_plans}"
    return files


def test_every_file_is_in_the_table(smart_plans, table):
    names = {f"{m}-random-1-{a}.paths.txt" for m, a in table}
    assert {f.name for f in plan_files(smart_plans)} == names


@pytest.mark.slow
def test_smart_plans_read_validate_and_match_published_soc(smart_plans, movingai, table):
    for f in plan_files(smart_plans):
        m = re.fullmatch(r"(.+)-random-1-(\d+)\.paths\.txt", f.name)
        assert m, f.name
        name, agents = m.group(1), int(m.group(2))
        plan = read_plan(f)
        assert plan.metadata["format"] == "timed" and plan.num_robots == agents
        instance = load_instance(
            movingai / "maps" / f"{name}.map", movingai / "scens" / f"{name}-random-1.scen", agents
        )
        report = validate(plan, instance)
        assert report.valid, (f.name, report.errors[:3])
        assert (report.soc, report.makespan) == table[(name, agents)], f.name


def test_smart_plan_text_is_reproduced_byte_for_byte(smart_plans):
    for f in plan_files(smart_plans)[:3]:
        assert format_plan(read_plan(f), "timed") == f.read_text()
