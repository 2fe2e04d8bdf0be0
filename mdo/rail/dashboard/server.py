"""The dashboard's HTTP server: the standard library's ``ThreadingHTTPServer``.

Why the standard library: the dashboard serves one page, two static files, plotly's script and
three JSON routes, to one user on their own machine; ``http.server`` does that with no
dependency, no event loop to share with the study's process pool, and nothing to configure.
An ASGI stack (starlette/fastapi + uvicorn) would add three packages for routing this module
does in a table. ``http.server`` is not meant to face the internet, which is why the default
address is the loopback one and opening it wider is the user's explicit choice (``--host``),
warned.

Security, by construction:

- routes are a fixed table of exact paths; no part of a URL ever becomes a file path, so no
  file of the run folder or elsewhere is reachable (``../``, ``%2e%2e``, ``//``: 404);
- every route only reads (GET and HEAD; any other method: 405); the store is opened
  read-only by the reader;
- on a loopback address, requests must name a loopback host (``Host`` header), which keeps a
  web page elsewhere from reading the study through DNS rebinding;
- the page sets its text with ``textContent`` (no HTML from the data) under a Content
  Security Policy that allows scripts from this server only.
"""

from __future__ import annotations

import ipaddress
import json
import math
import re
import sys
import time
import traceback
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from railmdo.mdo.rail import report
from railmdo.mdo.rail.disciplines import UNITS
from railmdo.mdo.rail.reader import StudyReader

_HASH = re.compile(r"/api/design/([0-9a-f]{32})")
_STATIC = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/static/app.js": ("app.js", "text/javascript; charset=utf-8"),
    "/static/app.css": ("app.css", "text/css; charset=utf-8"),
}
_CSP = (
    "default-src 'none'; script-src 'self'; style-src 'self' 'unsafe-inline'; "
    "img-src 'self' data:; connect-src 'self'; font-src 'self' data:; base-uri 'none'; "
    "form-action 'none'; frame-ancestors 'none'"
)
_LOOPBACK_NAMES = ("localhost", "127.0.0.1", "::1")


def is_loopback(host: str) -> bool:
    """Whether a host name or address is the loopback interface only."""
    if host.lower() in ("localhost", "localhost.localdomain"):
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def plotly_js() -> Path:
    """plotly's bundled ``plotly.min.js`` (shipped inside the plotly wheel)."""
    try:
        path = Path(str(resources.files("plotly") / "package_data" / "plotly.min.js"))
    except ModuleNotFoundError as exc:
        raise ImportError(
            "railmdo serve needs plotly (its plotly.min.js): pip install 'railmdo[dashboard]'"
        ) from exc
    if not path.is_file():
        raise ImportError(f"plotly is installed without its plotly.min.js ({path})")
    return path


def _clean(x):
    """JSON-safe data: non-finite floats become null (JSON has no NaN)."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    return x


class DashboardServer(ThreadingHTTPServer):
    """A threading HTTP server bound to one :class:`StudyReader`."""

    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, reader: StudyReader, host: str = "127.0.0.1", port: int = 8765):
        self.reader = reader
        self.loopback = is_loopback(host)
        self.plotly = plotly_js()
        if ":" in host.strip("[]"):
            self.address_family = __import__("socket").AF_INET6
        super().__init__((host.strip("[]"), port), Handler)

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{f'[{host}]' if ':' in host else host}:{port}/"

    # -- the JSON of the routes ------------------------------------------------------------
    def state(self) -> dict:
        r = self.reader
        stored = r.stored()
        ok = sum(1 for d in stored if d.evaluation.ok)
        feasible = sum(1 for d in stored if r.feasible(d.evaluation))
        ep = r.ep_hashes()
        nominal = r.nominal()
        c = r.study.config
        pairs = [[x, y] for x, y, _ in report.PAIRS if x in r.criteria and y in r.criteria]
        if not pairs:  # one criterion: against the order the designs were stored in
            pairs = [["id", r.criteria[0]]]
        return {
            "study": {
                "name": c.name,
                "description": c.description,
                "folder": str(r.folder),
                "disciplines": list(c.disciplines),
                "optimizer": c.optimizer.name,
                "criteria": [
                    {
                        "name": k,
                        "label": report.LABELS.get(k, k),
                        "short": report.SHORT.get(k, k),
                        "unit": UNITS.get(k, ""),
                        "sense": r.senses[k],
                    }
                    for k in r.criteria
                ],
                "pairs": pairs,
                "variables": len(r.variables),
            },
            "owner": r.owner(),
            "runs": r.runs_list(),
            "history": r.history_list(),
            "counts": {
                "designs": len(stored),
                "ok": ok,
                "failed": len(stored) - ok,
                "feasible": feasible,
                "ep": len(ep),
            },
            "failures": dict(report.failure_reasons([d.evaluation for d in stored])),
            "ep": ep,
            "bests": r.bests(),
            "nominal": None if nominal is None else nominal.evaluation.design_hash,
            "nominal_criteria": r.nominal_criteria(),
            "last_id": stored[-1].id if stored else 0,
            "time": time.time(),
        }

    def designs(self, since: int) -> dict:
        r = self.reader
        rows = []
        for d in r.stored():
            e = d.evaluation
            if d.id <= since and not (e.status == "failed" and "timeout after" in e.error):
                continue
            o = e.outputs or {}
            rows.append(
                [d.id, e.design_hash, e.status, r.feasible(e)] + [o.get(k) for k in r.criteria]
            )
        last = max((row[0] for row in rows), default=since)
        return {
            "columns": ["id", "hash", "status", "feasible", *r.criteria],
            "rows": rows,
            "last_id": last,
        }


class Handler(BaseHTTPRequestHandler):
    """GET and HEAD of the fixed routes; everything else is refused."""

    server: DashboardServer
    server_version = "railmdo-dashboard"
    sys_version = ""

    def log_message(self, format, *args):  # noqa: A002 - the base class's name
        pass  # a page polling every second would fill the terminal; errors are answered

    def _send(self, status: int, body: bytes, ctype: str, cache: str = "no-store") -> None:
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", cache)
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Referrer-Policy", "no-referrer")
        self.send_header("Content-Security-Policy", _CSP)
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _json(self, data, status: int = 200) -> None:
        body = json.dumps(_clean(data), allow_nan=False).encode()
        self._send(status, body, "application/json")

    def _error(self, status: HTTPStatus, text: str) -> None:
        self._json({"error": text, "status": int(status)}, int(status))

    def _host_ok(self) -> bool:
        if not self.server.loopback:
            return True
        host = self.headers.get("Host", "")
        name = host.rsplit(":", 1)[0] if not host.endswith("]") else host
        return name.strip("[]").lower() in _LOOPBACK_NAMES

    def do_GET(self) -> None:  # noqa: N802 - http.server's name
        if not self._host_ok():
            self._error(HTTPStatus.FORBIDDEN, "this dashboard answers on its loopback name only")
            return
        url = urlsplit(self.path)
        path = url.path
        try:
            if path in _STATIC:
                name, ctype = _STATIC[path]
                body = (resources.files(__package__) / name).read_bytes()
                self._send(200, body, ctype)
            elif path == "/static/plotly.min.js":
                self._send(
                    200,
                    self.server.plotly.read_bytes(),
                    "text/javascript; charset=utf-8",
                    "max-age=86400",
                )
            elif path == "/api/state":
                self._json(self.server.state())
            elif path == "/api/designs":
                since = parse_qs(url.query).get("since", ["0"])[0]
                if not since.isdigit():
                    self._error(HTTPStatus.BAD_REQUEST, "since: must be a row id >= 0")
                    return
                self._json(self.server.designs(int(since)))
            elif m := _HASH.fullmatch(path):
                found = self.server.reader.design(m.group(1))
                if found is None:
                    self._error(HTTPStatus.NOT_FOUND, f"no design {m.group(1)} in the store")
                else:
                    self._json(found)
            else:
                self._error(HTTPStatus.NOT_FOUND, f"no such page: {path[:200]}")
        except (BrokenPipeError, ConnectionResetError):
            pass  # the browser left
        except Exception as exc:  # noqa: BLE001 - a bad file in the folder: say it, keep serving
            traceback.print_exc(file=sys.stderr)
            self._error(HTTPStatus.INTERNAL_SERVER_ERROR, f"{type(exc).__name__}: {exc}")

    do_HEAD = do_GET

    def _refuse(self) -> None:
        self.send_response(HTTPStatus.METHOD_NOT_ALLOWED)
        self.send_header("Allow", "GET, HEAD")
        self.send_header("Content-Length", "0")
        self.end_headers()

    do_POST = do_PUT = do_DELETE = do_PATCH = do_OPTIONS = _refuse


def make_server(folder: str | Path, host: str = "127.0.0.1", port: int = 8765) -> DashboardServer:
    """A dashboard server over a run folder (not started: call ``serve_forever()``).

    Raises :class:`~railmdo.mdo.rail.rail_study.RunFolderError` for a folder that is not a
    run folder, ``ImportError`` without plotly, ``OSError`` for an address in use.
    """
    return DashboardServer(StudyReader(folder), host, port)
