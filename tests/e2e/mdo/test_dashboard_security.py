"""``railmdo serve`` refuses what it must (issue 24): paths outside its routes (``../``,
encoded traversal), unknown routes, writing methods, foreign Host names on loopback, and a
folder that is not a run folder; a wider ``--host`` is warned about.

No browser and no study here: a run folder with only its study file and vehicle (what
:class:`~railmdo.mdo.rail.reader.StudyReader` needs) and raw HTTP requests.
"""

import hashlib
import http.client
import json
import threading
from pathlib import Path

import pytest
from railmdo.mdo.rail.cli import main
from railmdo.mdo.rail.dashboard import make_server
from railmdo.mdo.rail.dashboard.server import DashboardServer, plotly_js
from railmdo.mdo.rail.rail_study import RailStudy

SECRET = "secret-marker-7f3a"


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A run folder of a study that has not evaluated anything yet, next to a secret file."""
    base = tmp_path_factory.mktemp("sec")
    (base / "secret.txt").write_text(SECRET)
    study = RailStudy.from_arguments(
        folder=base / "run", disciplines=["stability"], description=SECRET
    )
    study.folder.mkdir()
    study.write_study_file()
    study.write_vehicle()
    return study.folder


@pytest.fixture(scope="module")
def server(folder):
    s = make_server(folder, port=0)
    threading.Thread(target=s.serve_forever, daemon=True).start()
    yield s
    s.shutdown()
    s.server_close()


def request(server, method: str, path: str, host: str | None = None):
    """A raw request: the path goes out exactly as written (no normalization)."""
    conn = http.client.HTTPConnection(*server.server_address[:2], timeout=10)
    conn.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
    conn.putheader("Host", host or f"127.0.0.1:{server.server_address[1]}")
    conn.endheaders()
    r = conn.getresponse()
    body = r.read()
    conn.close()
    return r.status, dict(r.getheaders()), body


def files(folder: Path) -> dict[str, str]:
    return {
        str(p.relative_to(folder.parent)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.parent.rglob("*"))
        if p.is_file() and not p.name.endswith(("-wal", "-shm"))
    }


@pytest.mark.parametrize(
    "path",
    [
        "/../secret.txt",
        "/../../../../etc/passwd",
        "/static/../study.toml",
        "/static/../../secret.txt",
        "/%2e%2e/secret.txt",
        "/%2e%2e%2f%2e%2e%2fsecret.txt",
        "/static/%2e%2e%2fstudy.toml",
        "/static/..%2f..%2fsecret.txt",
        "/%252e%252e/secret.txt",
        "//etc/passwd",
        "/study.toml",
        "/store.sqlite",
        "/vehicle.toml",
        "/static/",
        "/static/index.html/../app.js",
        "/api/design/../../study.toml",
        "/api/design/%2e%2e%2fstudy.toml",
        "/static/plotly.min.js/../../../secret.txt",
        "/api/state/../../secret.txt",
        "/\\..\\secret.txt",
    ],
)
def test_no_path_outside_the_routes_is_served(server, path):
    status, _, body = request(server, "GET", path)
    assert status == 404, (path, status)
    assert SECRET.encode() not in body
    assert json.loads(body)["status"] == 404


@pytest.mark.parametrize(
    "path", ["/api", "/api/", "/api/nope", "/api/design/", "/api/design/xyz", "/index.html"]
)
def test_unknown_routes_are_404(server, path):
    status, headers, body = request(server, "GET", path)
    assert status == 404 and headers["Content-Type"] == "application/json"
    assert "no such page" in json.loads(body)["error"]


def test_an_unknown_design_is_404_and_a_bad_since_is_400(server):
    status, _, body = request(server, "GET", "/api/design/" + "0" * 32)
    assert status == 404 and "no design" in json.loads(body)["error"]
    assert request(server, "GET", "/api/designs?since=-1")[0] == 400
    assert request(server, "GET", "/api/designs?since=1;drop")[0] == 400


@pytest.mark.parametrize("method", ["POST", "PUT", "DELETE", "PATCH", "OPTIONS"])
def test_writing_methods_are_refused_and_nothing_changes(server, folder, method):
    before = files(folder)
    for path in ("/", "/api/state", "/api/designs", "/study.toml"):
        status, headers, _ = request(server, method, path)
        assert status == 405 and headers["Allow"] == "GET, HEAD"
    assert files(folder) == before


def test_the_routes_answer_and_send_a_content_security_policy(server, folder):
    status, headers, body = request(server, "GET", "/")
    assert status == 200 and b"/static/plotly.min.js" in body
    assert "script-src 'self'" in headers["Content-Security-Policy"]
    assert headers["X-Content-Type-Options"] == "nosniff"
    status, _, body = request(server, "GET", "/api/state")
    state = json.loads(body)
    assert status == 200 and state["study"]["description"] == SECRET  # the data is served
    assert state["counts"]["designs"] == 0 and state["runs"][0]["status"] == "pending"
    # the page's only script besides its own: plotly.min.js of the installed plotly wheel
    status, _, body = request(server, "GET", "/static/plotly.min.js")
    assert status == 200 and body == plotly_js().read_bytes()
    for name in ("/", "/static/app.js", "/static/app.css"):
        text = request(server, "GET", name)[2].decode()
        assert "http://" not in text and "https://" not in text, name  # nothing external


@pytest.mark.parametrize("host", ["evil.example", "evil.example:8765", "127.0.0.1.evil.example"])
def test_a_foreign_host_name_on_loopback_is_refused(server, host):
    """A page elsewhere that rebinds its DNS name to 127.0.0.1 cannot read the study."""
    status, _, body = request(server, "GET", "/api/state", host=host)
    assert status == 403 and SECRET.encode() not in body


@pytest.mark.parametrize("host", ["localhost", "127.0.0.1", "[::1]"])
def test_loopback_host_names_are_served(server, host):
    port = server.server_address[1]
    assert request(server, "GET", "/api/state", host=f"{host}:{port}")[0] == 200


def one_line_error(capsys, code, *words):
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith("railmdo: error: ") and "Traceback" not in err[0]
    for w in words:
        assert w in err[0], (w, err[0])


def test_serve_refuses_a_folder_that_is_not_a_run_folder(tmp_path, capsys):
    one_line_error(capsys, main(["serve", str(tmp_path)]), "not a run folder", "study.toml")
    one_line_error(capsys, main(["serve", str(tmp_path / "none")]), "does not exist")
    (tmp_path / "f.txt").write_text("x")
    one_line_error(capsys, main(["serve", str(tmp_path / "f.txt")]), "not a folder")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]  # nothing written


def test_serve_refuses_a_bad_port(folder, capsys):
    one_line_error(capsys, main(["serve", str(folder), "--port", "70000"]), "--port", "65535")


@pytest.mark.parametrize("host, warned", [("127.0.0.1", False), ("0.0.0.0", True)])
def test_serve_prints_the_address_and_warns_for_a_wider_host(
    folder, capsys, monkeypatch, host, warned
):
    def stop(self, poll_interval=0.5):
        raise KeyboardInterrupt  # Ctrl-C at once

    monkeypatch.setattr(DashboardServer, "serve_forever", stop)
    assert main(["serve", str(folder), "--port", "0", "--host", host]) == 0
    out = capsys.readouterr()
    assert out.out.startswith(f"railmdo: dashboard of {folder.resolve()} at http://{host}:")
    warning = [line for line in out.err.splitlines() if "warning" in line]
    assert bool(warning) == warned
    if warned:
        assert warning[0].startswith("railmdo: warning: --host 0.0.0.0:")


def test_serve_without_plotly_says_what_to_install(folder, capsys, monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "plotly", None)  # as if plotly were not installed
    code = main(["serve", str(folder), "--port", "0"])
    one_line_error(capsys, code, "needs plotly", "pip install 'railmdo[dashboard]'")
