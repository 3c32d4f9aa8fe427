"""The ``mapf-gym adg`` command and the networkx export."""

from __future__ import annotations

import json

import networkx as nx

from mapf_gym.adg import build_adg
from mapf_gym.adg.features import FEATURES
from mapf_gym.cli import main
from mapf_gym.maps import GridMap, Instance, write_map, write_scen
from mapf_gym.plan import Plan


def _files(tmp_path, cells, ascii_map, starts, goals):
    grid = GridMap.from_ascii(ascii_map, name="tiny")
    inst = Instance(grid, starts, goals)
    write_map(grid, tmp_path / "tiny.map")
    write_scen(inst, tmp_path / "tiny.scen", map_file="tiny.map")
    lines = []
    for i, path in enumerate(cells):
        lines.append(f"Agent {i}:" + "".join(f"({x},{y},{t})->" for t, (x, y) in enumerate(path)))
    (tmp_path / "plan.txt").write_text("\n".join(lines) + "\n")
    return [
        "adg",
        "--map",
        str(tmp_path / "tiny.map"),
        "--scen",
        str(tmp_path / "tiny.scen"),
        "--plan",
        str(tmp_path / "plan.txt"),
    ]


def test_cli_json_prints_features(tmp_path, capsys):
    args = _files(
        tmp_path,
        [[(1, 0), (2, 0), (3, 0)], [(0, 0), (1, 0), (2, 0)]],
        "....",
        [(1, 0), (0, 0)],
        [(3, 0), (2, 0)],
    )
    assert main([*args, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(FEATURES) <= set(out)
    # default heading north: each robot turns right once before its first move
    assert out["robots"] == 2 and out["soc"] == 4 and out["rotations"] == 2
    assert out["type2_edges_dense"] >= out["type2_edges"] > 0 and out["split_moves"] is True
    assert main([*args, "--no-split", "--validate"]) == 0
    text = capsys.readouterr().out
    assert "split moves: no" in text and "conflict_pairs" in text


def test_cli_cycle_exits_1(tmp_path, capsys):
    cells = [[(0, 0), (1, 0)], [(1, 0), (1, 1)], [(1, 1), (0, 1)], [(0, 1), (0, 0)]]
    args = _files(tmp_path, cells, "..\n..", [c[0] for c in cells], [c[1] for c in cells])
    assert main([*args, "--json"]) == 0  # split moves: no cycle
    capsys.readouterr()
    assert main([*args, "--json", "--no-split"]) == 1
    out = json.loads(capsys.readouterr().out)
    assert out["error"] == "ADGCycleError" and out["robots"] == [0, 1, 2, 3]


def test_cli_bad_plan_file_exits_2(tmp_path, capsys):
    args = _files(tmp_path, [[(0, 0), (1, 0)]], "..", [(0, 0)], [(1, 0)])
    (tmp_path / "plan.txt").write_text("Agent 0:(0,0,0)->(1,0\n")
    assert main([*args, "--json"]) == 2
    assert json.loads(capsys.readouterr().out)["error"] == "PlanFormatError"


def test_to_networkx():
    plan = Plan.from_cell_paths([[(1, 0), (2, 0), (3, 0)], [(0, 0), (1, 0), (2, 0)]])
    inst = Instance(GridMap.from_ascii("...."), [(1, 0), (0, 0)], [(3, 0), (2, 0)], [1, 1])
    adg = build_adg(plan, inst)
    g = adg.to_networkx()
    assert g.number_of_nodes() == adg.num_actions
    types = nx.get_edge_attributes(g, "type")
    assert sum(t == 1 for t in types.values()) == adg.num_type1_edges
    assert sorted(e for e, t in types.items() if t == 2) == [(0, 5), (1, 6), (2, 7)]
    assert nx.is_directed_acyclic_graph(g)
    node = g.nodes[5]
    assert (node["robot"], node["index"], node["kind"]) == (1, 1, "move")
    assert node["start"] == (1.0, 0.5) and node["end"] == (1.5, 0.5) and node["pos"] == (1.25, 0.5)
    longest = nx.dag_longest_path_length(g)
    assert longest + 1 == adg.features()["critical_path_actions"]
