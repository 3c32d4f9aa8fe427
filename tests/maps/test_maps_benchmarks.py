import shutil
import warnings
from pathlib import Path

import numpy as np
import pytest

from mapf_gym.errors import (
    ConfigError,
    DataNotFoundError,
    MapFormatError,
    ScenarioFormatError,
)
from mapf_gym.maps import (
    ALIASES,
    BENCHMARK_MAPS,
    GeneratedMapWarning,
    MapSource,
    canonical_name,
    data_dir,
    find_scen,
    generate_map,
    list_scens,
    load_map,
    locate_map,
    read_map,
    resolve_instance,
)


@pytest.fixture
def no_data(tmp_path, monkeypatch):
    """An empty data folder selected through MAPF_GYM_DATA."""
    empty = tmp_path / "empty-data"
    monkeypatch.setenv("MAPF_GYM_DATA", str(empty))
    return empty


@pytest.fixture
def archive_layout(tmp_path, movingai):
    """A data folder laid out like the unpacked MovingAI archives (a few files)."""
    root = tmp_path / "official"
    (root / "mapf-map").mkdir(parents=True)
    (root / "scen-random").mkdir()
    (root / "scen-even").mkdir()
    for name in ("maze-32-32-4", "den312d"):
        shutil.copy(movingai / "maps" / f"{name}.map", root / "mapf-map")
        shutil.copy(movingai / "scens" / f"{name}-random-1.scen", root / "scen-random")
        shutil.copy(movingai / "scens" / f"{name}-even-2.scen", root / "scen-even")
    return root


def test_data_dir_precedence(tmp_path, monkeypatch):
    monkeypatch.delenv("MAPF_GYM_DATA", raising=False)
    monkeypatch.delenv("XDG_CACHE_HOME", raising=False)
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert data_dir() == tmp_path / "home" / ".cache" / "mapf-gym"
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert data_dir() == tmp_path / "xdg" / "mapf-gym"
    monkeypatch.setenv("MAPF_GYM_DATA", str(tmp_path / "env"))
    assert data_dir() == tmp_path / "env"
    assert data_dir(tmp_path / "arg") == tmp_path / "arg"
    assert data_dir(str(tmp_path / "arg2")) == tmp_path / "arg2"


def test_aliases():
    assert set(ALIASES.values()) == set(BENCHMARK_MAPS) and len(BENCHMARK_MAPS) == 6
    for alias, name in ALIASES.items():
        assert canonical_name(alias) == name and canonical_name(name) == name
    assert canonical_name("Warehouse") == "warehouse-10-20-10-2-1"
    assert canonical_name("maze-32-32-2.map") == "maze-32-32-2"


def test_shared_layout_by_name_and_alias(movingai):
    for alias, name in ALIASES.items():
        src = locate_map(alias, movingai)
        assert src.path == movingai / "maps" / f"{name}.map" and not src.generated
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            g = load_map(alias, movingai)
        assert g == read_map(src.path) and g.name == name
    assert find_scen("room", "even-3", movingai) == movingai / "scens" / "room-64-64-16-even-3.scen"
    assert find_scen("room-64-64-16", "random-25", movingai).name == "room-64-64-16-random-25.scen"


def test_archive_layout_and_recursive_search(archive_layout, tmp_path):
    assert (
        locate_map("maze", archive_layout).path == archive_layout / "mapf-map" / "maze-32-32-4.map"
    )
    assert find_scen("maze", "even-2", archive_layout).parent.name == "scen-even"
    assert find_scen("den312d", "random-1", archive_layout).parent.name == "scen-random"
    nested = tmp_path / "nested"
    shutil.copytree(archive_layout, nested / "deep" / "er")
    assert locate_map("den312d", nested).path.name == "den312d.map"
    assert find_scen("maze", "random-1", nested).name == "maze-32-32-4-random-1.scen"
    bare = find_scen("maze", "maze-32-32-4-even-2.scen", archive_layout)
    assert bare.parent.name == "scen-even"


def test_paths_accepted_and_missing_paths_rejected(movingai, tmp_path):
    path = movingai / "maps" / "empty-32-32.map"
    assert locate_map(path).path == path and load_map(str(path)).name == "empty-32-32"
    with pytest.raises(DataNotFoundError, match="does not exist"):
        locate_map(tmp_path / "nope" / "x.map")
    with pytest.raises(DataNotFoundError, match="does not exist"):
        find_scen("maze", tmp_path / "x.scen")
    with pytest.raises(ConfigError, match="short name"):
        find_scen("maze", "random-one", movingai)


def test_fallback_generates_and_warns(no_data):
    src = locate_map("warehouse")
    assert src.generated and src.path is None and src.name == "warehouse-10-20-10-2-1"
    with pytest.warns(GeneratedMapWarning, match="warehouse-10-20-10-2-1.*mapf-gym data fetch"):
        g = load_map("warehouse")
    assert g == generate_map("warehouse-10-20-10-2-1") and g.name == "warehouse-10-20-10-2-1"
    with pytest.warns(GeneratedMapWarning, match="seed 5"):
        r = load_map("room", seed=5)
    assert r == generate_map("room-64-64-16", seed=5)
    with pytest.raises(DataNotFoundError, match="generation is disabled"):
        load_map("maze", allow_generated=False)


def test_den312d_without_data(no_data):
    with pytest.raises(DataNotFoundError) as info:
        load_map("den312d")
    assert "mapf-gym data fetch" in str(info.value) and "MAPF_GYM_DATA" in str(info.value)
    with pytest.raises(DataNotFoundError):
        resolve_instance("den312d", agents=5)


def test_fallback_matches_real_when_deterministic(movingai, no_data):
    with pytest.warns(GeneratedMapWarning):
        assert load_map("empty") == load_map("empty", movingai)


def test_resolve_instance_from_data(movingai):
    inst = resolve_instance("warehouse", "random-2", 50, data_dir=movingai)
    assert inst.num_robots == 50 and inst.name == "warehouse-10-20-10-2-1-random-2:50"
    full = resolve_instance("empty", data_dir=movingai)  # random-1, all entries
    assert full.num_robots == 512 and full.name == "empty-32-32-random-1:512"
    scen = movingai / "scens" / "maze-32-32-4-even-4.scen"
    by_path = resolve_instance(movingai / "maps" / "maze-32-32-4.map", scen, 10)
    assert by_path.num_robots == 10 and by_path.name == "maze-32-32-4-even-4:10"
    with pytest.raises(ScenarioFormatError, match="asked for 600 robots") as info:
        resolve_instance("empty", "random-1", 600, data_dir=movingai)
    assert info.value.path.endswith("empty-32-32-random-1.scen")
    with pytest.raises(ConfigError):
        resolve_instance("empty", agents=-1, data_dir=movingai)


def test_resolve_instance_scen_next_to_map_file(archive_layout, no_data):
    inst = resolve_instance(archive_layout / "mapf-map" / "maze-32-32-4.map", "even-2", 5)
    assert inst.name == "maze-32-32-4-even-2:5"
    with pytest.raises(DataNotFoundError, match="maze-32-32-4-even-9.scen"):
        resolve_instance(archive_layout / "mapf-map" / "maze-32-32-4.map", "even-9", 5)


def test_resolve_instance_scen_errors_name_file_and_line(movingai, tmp_path):
    bad = tmp_path / "bad.scen"
    text = (movingai / "scens" / "maze-32-32-4-even-1.scen").read_text().splitlines()
    text[3] = text[3].replace("\t", " ", 1) + "\textra"
    bad.write_text("\n".join(text) + "\n")
    with pytest.raises(ScenarioFormatError) as info:
        resolve_instance("maze", bad, 5, data_dir=movingai)
    assert info.value.path == str(bad) and info.value.line == 4


def test_resolve_instance_random_fallback(no_data):
    with pytest.warns(GeneratedMapWarning) as record:
        a = resolve_instance("random", None, 20, seed=3)
    messages = " ".join(str(w.message) for w in record)
    assert "random instance of 20 agents" in messages and "seed 3" in messages
    with pytest.warns(GeneratedMapWarning):
        b = resolve_instance("random", "even-1", 20, seed=3)
    with pytest.warns(GeneratedMapWarning):
        c = resolve_instance("random", None, 20, seed=4)
    assert a.num_robots == 20 and np.array_equal(a.starts, b.starts)
    assert not np.array_equal(a.starts, c.starts)
    assert a.name == "random-64-64-10-generated-3:20"
    with pytest.warns(GeneratedMapWarning), pytest.raises(ConfigError, match="number of agents"):
        resolve_instance("maze")
    with pytest.warns(GeneratedMapWarning), pytest.raises(DataNotFoundError):
        resolve_instance("maze", Path("missing") / "x.scen", 3)


def test_generated_map_with_real_scen_file(movingai, no_data):
    scen = movingai / "scens" / "warehouse-10-20-10-2-1-even-1.scen"
    with pytest.warns(GeneratedMapWarning):
        inst = resolve_instance("warehouse", scen, 30)
    assert inst.num_robots == 30 and inst.grid == read_map(
        movingai / "maps" / "warehouse-10-20-10-2-1.map"
    )


def test_list_scens_and_search_depth(movingai, archive_layout, tmp_path):
    scens = list_scens("room", "random", movingai)
    assert [p.name for p in scens[:3]] == [f"room-64-64-16-random-{n}.scen" for n in (1, 2, 3)]
    assert len(scens) == 25 and len(list_scens("room-64-64-16", "even", movingai)) == 25
    assert [p.name for p in list_scens("maze", "even", archive_layout)] == [
        "maze-32-32-4-even-2.scen"
    ]
    assert list_scens("maze", "even", tmp_path / "missing") == []
    deep = tmp_path / "deep"
    shutil.copytree(archive_layout, deep / "a" / "b" / "c" / "d" / "e")
    with pytest.raises(DataNotFoundError):  # five folders deep: beyond the search depth
        locate_map("den312d", deep)
    shutil.copytree(archive_layout, deep / ".hidden")
    with pytest.raises(DataNotFoundError):
        locate_map("den312d", deep)


def test_scen_for_another_map_warns(movingai):
    scen = movingai / "scens" / "room-64-64-16-random-1.scen"
    with pytest.warns(UserWarning, match="for map 'room-64-64-16', used on map 'random-64-64-10'"):
        try:
            resolve_instance("random", scen, 3, data_dir=movingai)
        except ScenarioFormatError:
            pass  # room starts may fall on random obstacles; the warning comes first


def test_bare_names_are_names_even_if_a_file_exists(movingai, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "maze").write_text("not a map")
    (tmp_path / "random-1").write_text("not a scenario")
    assert locate_map("maze", movingai).path == movingai / "maps" / "maze-32-32-4.map"
    assert find_scen("maze", "random-1", movingai).parent == movingai / "scens"
    shutil.copy(movingai / "maps" / "empty-32-32.map", tmp_path / "mine.map")
    assert locate_map("mine.map", movingai).path == Path("mine.map")


TINY_MAP = "type octile\nheight 2\nwidth 3\nmap\n...\n...\n"
TINY_SCEN = "version 1\n0\ttiny.map\t3\t2\t0\t0\t2\t1\t3\n0\ttiny.map\t3\t2\t2\t0\t0\t1\t3\n"


@pytest.fixture
def workdir(tmp_path, monkeypatch, no_data):
    """A working folder with a small map and scenario, and an empty data folder."""
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    (work / "tiny.map").write_text(TINY_MAP)
    (work / "tiny.scen").write_text(TINY_SCEN)
    return work


@pytest.mark.parametrize("text", ["d.map", "./d.map", "sub/d.map", "adir"])
def test_a_directory_given_as_map_says_so(workdir, text):
    (workdir / text).mkdir(parents=True)
    with pytest.raises(MapFormatError, match="is a directory, not a .map file") as info:
        locate_map(text)
    assert info.value.path == text.removeprefix("./")
    with pytest.raises(MapFormatError, match="is a directory"):
        resolve_instance(text, "tiny.scen", 2)


@pytest.mark.parametrize("text", ["d.scen", "sub/d.scen", "adir"])
def test_a_directory_given_as_scen_says_so(workdir, text):
    (workdir / text).mkdir(parents=True)
    with pytest.raises(ScenarioFormatError, match="is a directory, not a .scen file"):
        find_scen("tiny", text)
    with pytest.raises(ScenarioFormatError, match="is a directory"):
        resolve_instance("tiny.map", text, 2)


def test_an_existing_file_with_another_suffix_is_read_as_a_map(workdir):
    (workdir / "grid.txt").write_text(TINY_MAP)
    assert locate_map("grid.txt") == MapSource("grid.txt", Path("grid.txt"), False)
    assert load_map("grid.txt").width == 3
    with pytest.warns(UserWarning, match="scenario is for map 'tiny', used on map 'grid.txt'"):
        assert resolve_instance("grid.txt", "tiny.scen", 2).num_robots == 2
    (workdir / "empty.txt").write_text("hello\n")
    with pytest.raises(MapFormatError) as info:
        load_map("empty.txt")
    assert info.value.path == "empty.txt" and info.value.line == 1
    assert "exists but is not a .map file; it was read as a MovingAI map" in str(info.value)
    # a malformed real .map file gets no such hint
    (workdir / "bad.map").write_text("hello\n")
    with pytest.raises(MapFormatError) as info:
        load_map("bad.map")
    assert "read as" not in str(info.value)


def test_an_existing_file_with_another_suffix_is_read_as_a_scen(workdir):
    (workdir / "pairs.txt").write_text(TINY_SCEN)
    assert find_scen("tiny", "pairs.txt") == Path("pairs.txt")
    inst = resolve_instance("tiny.map", "pairs.txt", 2)
    assert inst.starts.tolist() == [[0, 0], [2, 0]] and inst.name == "pairs.txt:2"
    (workdir / "e.txt").write_text("version 1\nbad\n")
    with pytest.raises(ScenarioFormatError) as info:
        resolve_instance("tiny.map", "e.txt", 1)
    assert info.value.path == "e.txt" and info.value.line == 2
    assert "exists but is not a .scen file" in str(info.value)
    with pytest.raises(ConfigError, match="neither an existing file nor a short name"):
        find_scen("tiny", "missing.txt")


def test_benchmark_names_and_short_names_still_win_over_files(workdir):
    # bare words that are benchmark / short names stay names (see the test above)
    (workdir / "random-1").mkdir()
    (workdir / "empty").mkdir()
    with pytest.warns(GeneratedMapWarning):
        assert load_map("empty").name == "empty-32-32"
    with pytest.raises(DataNotFoundError, match="tiny-random-1.scen is not in"):
        find_scen("tiny", "random-1")
