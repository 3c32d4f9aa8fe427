import functools
import http.server
import io
import json
import socket
import threading
import zipfile
from pathlib import Path

import pytest

from mapf_gym.errors import ConfigError, DataFormatError, DataNotFoundError
from mapf_gym.maps import find_scen, load_map, locate_map, read_map, resolve_instance
from mapf_gym.maps.fetch import ARCHIVES, DEFAULT_BASE_URL, base_url, fetch_data, safe_extract

MAPS = ("maze-32-32-4", "den312d")


def _zip(path: Path, members: dict[str, bytes]) -> None:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)


@pytest.fixture(scope="module")
def archives(movingai, tmp_path_factory):
    """A folder serving small stand-ins of the three official archives (same layout)."""
    root = tmp_path_factory.mktemp("served")
    maps = {f"mapf-map/{m}.map": (movingai / "maps" / f"{m}.map").read_bytes() for m in MAPS}
    rnd, even = {}, {}
    for m in MAPS:
        for n in (1, 2):
            rnd[f"scen-random/{m}-random-{n}.scen"] = (
                movingai / "scens" / f"{m}-random-{n}.scen"
            ).read_bytes()
            even[f"scen-even/{m}-even-{n}.scen"] = (
                movingai / "scens" / f"{m}-even-{n}.scen"
            ).read_bytes()
    _zip(root / "mapf-map.zip", maps)
    _zip(root / "mapf-scen-random.zip", rnd)
    _zip(root / "mapf-scen-even.zip", even)
    (root / "broken.zip").write_bytes(b"this is not a zip file")
    _zip(root / "evil.zip", {"ok.txt": b"fine", "../escaped.txt": b"gotcha"})
    return root


class _Handler(http.server.SimpleHTTPRequestHandler):
    hits: list[str] = []

    def do_GET(self):  # noqa: N802 - http.server API
        type(self).hits.append(self.path)
        super().do_GET()

    def log_message(self, *args):
        pass


@pytest.fixture(scope="module")
def server(archives):
    handler = functools.partial(_Handler, directory=str(archives))
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=httpd.serve_forever, daemon=True)
    thread.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/"
    httpd.shutdown()
    httpd.server_close()
    thread.join(5)


def test_fetch_then_load(server, tmp_path):
    dest = tmp_path / "data"
    lines = []
    report = fetch_data(dest, server, timeout=10, log=lines.append)
    assert [a.archive for a in report.archives] == list(ARCHIVES)
    assert all(a.status == "downloaded" and a.bytes > 0 for a in report.archives)
    assert [a.files for a in report.archives] == [2, 4, 4] and len(lines) == 3
    assert not list(dest.glob("*.part")) and not list(dest.rglob("*.part"))
    src = locate_map("maze", dest)
    assert src.path == dest / "mapf-map" / "maze-32-32-4.map" and not src.generated
    assert load_map("den312d", dest).num_free == 2445
    assert find_scen("maze", "even-2", dest) == dest / "scen-even" / "maze-32-32-4-even-2.scen"
    inst = resolve_instance("den312d", "random-2", 25, data_dir=dest)
    assert inst.num_robots == 25
    data = report.to_dict()
    assert data["dest"] == str(dest) and json.dumps(data)


def test_fetch_is_idempotent(server, tmp_path):
    dest = tmp_path / "d"
    fetch_data(dest, server, timeout=10)
    _Handler.hits.clear()
    again = fetch_data(dest, server, timeout=10)
    assert all(a.status == "present" for a in again.archives) and _Handler.hits == []
    # A deleted file makes that archive download again; force redoes all.
    (dest / "scen-even" / "den312d-even-1.scen").unlink()
    third = fetch_data(dest, server, timeout=10)
    assert [a.status for a in third.archives] == ["present", "present", "downloaded"]
    forced = fetch_data(dest, server, timeout=10, force=True)
    assert all(a.status == "downloaded" for a in forced.archives)


def test_url_from_env(server, tmp_path, monkeypatch):
    monkeypatch.setenv("MAPF_GYM_DATA_URL", server.rstrip("/"))
    monkeypatch.setenv("MAPF_GYM_DATA", str(tmp_path / "envdata"))
    report = fetch_data(archives=["mapf-map.zip"], timeout=10)
    assert report.dest == tmp_path / "envdata"
    assert report.archives[0].url == server + "mapf-map.zip"
    assert read_map(tmp_path / "envdata" / "mapf-map" / "maze-32-32-4.map").name == "maze-32-32-4"
    monkeypatch.delenv("MAPF_GYM_DATA_URL")
    assert base_url() == DEFAULT_BASE_URL and base_url("http://x/y") == "http://x/y/"
    with pytest.raises(ConfigError, match="http"):
        base_url("ftp://example.org/")


def test_network_failures_name_the_url(server, tmp_path):
    with pytest.raises(DataNotFoundError, match=r"nothere\.zip: HTTP 404") as info:
        fetch_data(tmp_path / "x", server, archives=["nothere.zip"], timeout=10)
    assert server in str(info.value) and info.value.__cause__ is None
    # A port nobody listens on (bind, read the port, close).
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    url = f"http://127.0.0.1:{port}/"
    with pytest.raises(DataNotFoundError, match=f"cannot download {url}mapf-map.zip"):
        fetch_data(tmp_path / "y", url, archives=["mapf-map.zip"], timeout=5)
    assert not list((tmp_path / "y").iterdir())  # no partial files left
    with pytest.raises(ConfigError):
        fetch_data(tmp_path / "z", server, timeout=0)
    with pytest.raises(ConfigError, match="plain file name"):
        fetch_data(tmp_path / "z", server, archives=["../x.zip"])


def test_bad_archives(server, tmp_path):
    with pytest.raises(DataFormatError, match="not a valid zip") as info:
        fetch_data(tmp_path / "a", server, archives=["broken.zip"], timeout=10)
    assert info.value.path == server + "broken.zip"
    with pytest.raises(DataFormatError, match="outside the folder"):
        fetch_data(tmp_path / "b" / "inner", server, archives=["evil.zip"], timeout=10)
    assert not (tmp_path / "b" / "escaped.txt").exists()
    assert not (tmp_path / "b" / "inner" / "ok.txt").exists()  # checked before writing


@pytest.mark.parametrize("name", ["/abs/path.txt", "a/../../up.txt", "..\\win.txt", "C:/drive.txt"])
def test_safe_extract_refuses_unsafe_names(tmp_path, name):
    z = tmp_path / "bad.zip"
    _zip(z, {name: b"x"})
    with pytest.raises(DataFormatError):
        safe_extract(z, tmp_path / "out")
    assert not any(p.is_file() for p in tmp_path.rglob("*.txt"))


def test_safe_extract_refuses_symlinks(tmp_path):
    z = tmp_path / "link.zip"
    info = zipfile.ZipInfo("link")
    info.external_attr = (0o120777) << 16
    with zipfile.ZipFile(z, "w") as zf:
        zf.writestr(info, "/etc/passwd")
    with pytest.raises(DataFormatError, match="symbolic link"):
        safe_extract(z, tmp_path / "out")


def test_safe_extract_nested_dirs(tmp_path):
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        zf.writestr("top/", b"")
        zf.writestr("top/sub/file.map", b"data")
    (tmp_path / "n.zip").write_bytes(buf.getvalue())
    files = safe_extract(tmp_path / "n.zip", tmp_path / "out")
    assert files == ["top/sub/file.map"]
    assert (tmp_path / "out" / "top" / "sub" / "file.map").read_bytes() == b"data"
