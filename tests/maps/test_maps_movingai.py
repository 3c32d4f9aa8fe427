from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mapf_gym.errors import MapFormatError, ScenarioFormatError
from mapf_gym.maps import (
    GridMap,
    Instance,
    format_map,
    load_instance,
    parse_map,
    parse_scen,
    read_map,
    read_scen,
    write_map,
    write_scen,
)
from mapf_gym.maps.movingai import instance_from_entries

SMALL = "type octile\nheight 3\nwidth 4\nmap\n..@.\n.T..\n....\n"


def test_parse_small_map():
    g = parse_map(SMALL, name="small")
    assert (g.width, g.height, g.num_free, g.name) == (4, 3, 10, "small")
    assert parse_map(SMALL.replace("\n", "\r\n")) == g  # CRLF files


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("type octile\nheight 3\nwidth 4\n..@.\n", 4, "expected a header line"),
        ("type octile\nheight 3\nwidth 4\n", None, "no 'map' line"),
        ("type octile\nwidth 4\nmap\n....\n", None, "no 'height'"),
        ("type octile\nheight x\nwidth 4\nmap\n....\n", None, "height must be an integer"),
        ("type octile\nheight 0\nwidth 4\nmap\n", None, "height must be positive"),
        ("type octile\nheight 2\nwidth 4\nmap\n....\n", None, "height 2 but 1 rows"),
        ("type octile\nheight 2\nwidth 4\nmap\n....\n...\n", 6, "row 1 has 3 characters"),
        ("type octile\nheight 2\nwidth 4\nmap\n....\n..x.\n", 6, "unknown map character 'x'"),
        ("height 1\nwidth 100000000000000\nmap\n.\n", 4, "row 0 has 1 characters"),
    ],
)
def test_malformed_maps_name_the_line(text, line, words):
    with pytest.raises(MapFormatError, match=words) as info:
        parse_map(text, path="bad.map")
    assert info.value.line == line and info.value.path == "bad.map"
    assert str(info.value).startswith("bad.map")


def test_read_map_errors_name_the_file(tmp_path):
    bad = tmp_path / "bad.map"
    bad.write_text("type octile\nheight 1\nwidth 2\nmap\n.?\n")
    with pytest.raises(MapFormatError) as info:
        read_map(bad)
    assert info.value.path == str(bad) and info.value.line == 5
    bad.write_bytes(b"type octile\n\xff\xfe")
    with pytest.raises(MapFormatError, match="not UTF-8"):
        read_map(bad)
    with pytest.raises(MapFormatError, match="cannot read"):
        read_map(tmp_path / "missing.map")


def test_map_write_read_round_trip(tmp_path):
    g = GridMap.from_ascii("..@\n@..\n...", name="x")
    write_map(g, tmp_path / "rt.map")
    back = read_map(tmp_path / "rt.map")
    assert back == g and back.name == "rt"
    assert format_map(back) == (tmp_path / "rt.map").read_text()


def test_real_maps_round_trip(movingai, tmp_path):
    for path in sorted((movingai / "maps").glob("*.map")):
        g = read_map(path)
        write_map(g, tmp_path / path.name)
        assert read_map(tmp_path / path.name) == g
    assert read_map(movingai / "maps" / "den312d.map").num_free == 2445


SCEN = "version 1\n0\tsmall.map\t4\t3\t0\t0\t3\t2\t5.0\n1\tsmall.map\t4\t3\t3\t0\t0\t2\t5.41\n"


def test_parse_scen_and_instance():
    entries = parse_scen(SCEN)
    assert len(entries) == 2 and entries[1].start == (3, 0) and entries[1].goal == (0, 2)
    assert entries[1].optimal_length == pytest.approx(5.41) and entries[0].map_file == "small.map"
    inst = instance_from_entries(parse_map(SMALL), entries, 1)
    assert inst.num_robots == 1 and inst.goal(0) == (3, 2)


@pytest.mark.parametrize(
    ("text", "line", "words"),
    [
        ("", None, "empty scenario"),
        ("version 2\n", 1, "expected 'version 1'"),
        ("version 1\n0\ta.map\t4\t3\t0\t0\t3\n", 2, "expected 9"),
        ("version 1\n\n0\ta.map\t4\t3\tx\t0\t3\t2\t5\n", 3, "must be integers"),
    ],
)
def test_malformed_scens_name_the_line(text, line, words):
    with pytest.raises(ScenarioFormatError, match=words) as info:
        parse_scen(text, path="bad.scen")
    assert info.value.line == line and info.value.path == "bad.scen"


@pytest.mark.parametrize(
    ("row", "line_words"),
    [
        ("0\ts.map\t5\t3\t0\t0\t3\t2\t5", "entry is for a 5x3 map"),
        ("0\ts.map\t4\t3\t2\t0\t3\t2\t5", "start (2, 0) is a blocked cell"),
        ("0\ts.map\t4\t3\t0\t0\t4\t2\t5", "goal (4, 2) is outside the map"),
    ],
)
def test_scen_not_fitting_map_names_line(tmp_path, row, line_words):
    (tmp_path / "s.map").write_text(SMALL)
    scen = tmp_path / "s.scen"
    scen.write_text(f"version 1\n0\ts.map\t4\t3\t0\t1\t1\t0\t2\n{row}\n")
    with pytest.raises(
        ScenarioFormatError, match=line_words.replace("(", r"\(").replace(")", r"\)")
    ) as info:
        load_instance(tmp_path / "s.map", scen)
    assert info.value.line == 3 and info.value.path == str(scen)


def test_scen_too_few_entries_and_shared_cells(tmp_path):
    (tmp_path / "s.map").write_text(SMALL)
    scen = tmp_path / "s.scen"
    scen.write_text(SCEN)
    with pytest.raises(ScenarioFormatError, match="asked for 3 robots"):
        load_instance(tmp_path / "s.map", scen, 3)
    scen.write_text(SCEN.replace("3\t0\t0\t2", "0\t0\t0\t2"))
    with pytest.raises(ScenarioFormatError, match="share the start"):
        load_instance(tmp_path / "s.map", scen)


def test_scen_write_read_round_trip(tmp_path):
    g = parse_map(SMALL, name="small")
    inst = Instance(g, [(0, 0), (3, 0)], [(3, 2), (0, 2)])
    write_scen(inst, tmp_path / "rt.scen")
    write_map(g, tmp_path / "small.map")
    back = load_instance(tmp_path / "small.map", tmp_path / "rt.scen")
    assert np.array_equal(back.starts, inst.starts) and np.array_equal(back.goals, inst.goals)
    assert back.name == "rt:2"
    entries = read_scen(tmp_path / "rt.scen")
    assert entries[0].map_file == "small.map" and entries[0].optimal_length == 5


def test_real_scen_loads(movingai):
    inst = load_instance(
        movingai / "maps" / "warehouse-10-20-10-2-1.map",
        movingai / "scens" / "warehouse-10-20-10-2-1-random-1.scen",
        100,
    )
    assert inst.num_robots == 100 and inst.name == "warehouse-10-20-10-2-1-random-1:100"
    assert len(read_scen(movingai / "scens" / "empty-32-32-random-1.scen")) == 512


# ---------------------------------------------------------------- fuzzing
MAP_ALPHABET = st.sampled_from(list(".@TGSOW\n\r\t xmaphtweidyoc0123456789-"))


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=MAP_ALPHABET, max_size=120) | st.text(max_size=80))
def test_fuzz_parse_map_arbitrary_text(text):
    try:
        g = parse_map(text)
    except MapFormatError:
        return
    assert isinstance(g, GridMap)


DIMS = st.integers(0, 6) | st.integers(10**9, 10**20) | st.integers(-(10**20), -1)
ROW = st.text(alphabet=st.sampled_from(list(".@TGx \t")), min_size=1, max_size=8)


@st.composite
def map_texts(draw):
    """Headers whose sizes often, but not always, fit the rows that follow."""
    rows = draw(st.lists(ROW, max_size=6))
    h = draw(st.just(len(rows)) | DIMS)
    w = draw(st.just(len(rows[0]) if rows else 1) | DIMS)
    return h, w, f"type octile\nheight {h}\nwidth {w}\nmap\n" + "\n".join(rows)


@settings(max_examples=300, deadline=None)
@given(map_texts())
def test_fuzz_parse_map_headers(case):
    h, w, text = case
    try:
        g = parse_map(text)
    except MapFormatError:
        return
    assert (g.height, g.width) == (h, w)


def _mutate(data: str, ops: list[tuple[int, int, str]]) -> str:
    for kind, pos, s in ops:
        pos = pos % (len(data) + 1)
        if kind == 0:
            data = data[:pos] + s + data[pos:]
        elif kind == 1:
            data = data[:pos] + data[pos + 1 + len(s) :]
        else:
            data = data[:pos] + s + data[pos + len(s) :]
    return data


OPS = st.lists(
    st.tuples(st.integers(0, 2), st.integers(0, 10**6), st.text(max_size=4)), min_size=1, max_size=6
)


@pytest.fixture(scope="module")
def real_texts(movingai):
    m = (movingai / "maps" / "maze-32-32-4.map").read_text()
    s = (movingai / "scens" / "maze-32-32-4-even-1.scen").read_text()
    return m, "\n".join(s.splitlines()[:30]) + "\n"


@settings(
    max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(OPS)
def test_fuzz_mutated_real_files(real_texts, ops):
    map_text, scen_text = real_texts
    try:
        parse_map(_mutate(map_text, ops))
    except MapFormatError:
        pass
    try:
        entries = parse_scen(_mutate(scen_text, ops))
    except ScenarioFormatError:
        return
    try:
        instance_from_entries(parse_map(map_text), entries)
    except ScenarioFormatError:
        pass


SCEN_ALPHABET = st.sampled_from(list("version1 \t\n.-0123456789eEnaif+_xmp"))


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet=SCEN_ALPHABET, max_size=150) | st.text(max_size=80))
def test_fuzz_parse_scen_arbitrary_text(text):
    for candidate in (text, "version 1\n" + text):
        try:
            entries = parse_scen(candidate)
        except ScenarioFormatError:
            continue
        assert all(len(e.start) == 2 for e in entries)


def test_fuzz_paths_are_real_files(tmp_path: Path):
    # read_* wrap IO errors (directories, missing files) as format errors too.
    with pytest.raises(ScenarioFormatError):
        read_scen(tmp_path)
