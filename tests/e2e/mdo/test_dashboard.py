"""``railmdo serve`` in a real browser (issue 24): headless Chromium (the Debian package
``chromium``, driven by Playwright) on the page of a small real study while it runs, then on
its finished run folder.

The study: stability and ride over the default design space (29 variables), two weight sets,
GA 8 x 1 island x 6 generations, one worker, no polish (about 100 designs; 10-20 s). One study
process serves both tests (a module fixture); the first test watches it run, the second waits
for it to finish. Numbers on the page are checked against the store and the report's files,
read here by other routes (SQLite, ``ep_optimal.csv``, ``results/*.json``).

Set ``RAILMDO_DOCS_SCREENSHOT=1`` to write the screenshot of docs/study.md
(``docs/dashboard.png``) instead of a temporary file.
"""

import hashlib
import json
import os
import re
import shutil
import sqlite3
import subprocess
import sys
import threading
import time
from contextlib import closing
from pathlib import Path

import pytest

STUDY = """\
name = "dashboard"
description = "two weight sets over the 29 variables, for the dashboard's browser test"
seed = 5
disciplines = ["stability", "ride"]
[utility]
weight_sets = [[1, 1, 1], [1, 1, 4]]
[optimizer]
generations = 6
population = 8
islands = 1
polish = false
[execution]
workers = 1
"""
DOCS = Path(__file__).resolve().parents[3] / "docs"
ADDRESS = re.compile(r"^railmdo: dashboard of .+ at (http://127\.0\.0\.1:\d+/)$")


def chromium() -> str:
    """The Debian chromium; a missing one fails the test (never a silent skip in CI)."""
    path = shutil.which("chromium")
    if path is None:
        pytest.fail(
            "chromium is not installed: the dashboard's browser tests drive the Debian package "
            "chromium through Playwright (apt-get install chromium; .ci/run installs it)"
        )
    return path


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.fail("playwright is not installed: pip install '.[test]'")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium())
        yield b
        b.close()


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """A real ``railmdo run`` in the background: (run folder, process)."""
    cwd = tmp_path_factory.mktemp("dash")
    (cwd / "study.toml").write_text(STUDY)
    log = (cwd / "run.log").open("w")
    proc = subprocess.Popen(
        [sys.executable, "-m", "railmdo.mdo.rail.cli", "run", "study.toml", "--out", "run"],
        cwd=cwd,
        stdout=log,
        stderr=subprocess.STDOUT,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    folder = cwd / "run"
    deadline = time.monotonic() + 120
    while not ((folder / "study.toml").is_file() and (folder / "vehicle.toml").is_file()):
        assert proc.poll() is None, (cwd / "run.log").read_text()
        assert time.monotonic() < deadline, "the study did not start"
        time.sleep(0.05)
    yield folder, proc
    if proc.poll() is None:
        proc.kill()
    proc.wait()
    log.close()


def serve_cli(folder: Path):
    """``railmdo serve FOLDER --port 0`` as a user starts it; returns (process, address)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "railmdo.mdo.rail.cli", "serve", str(folder), "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    line = proc.stdout.readline().strip()
    m = ADDRESS.match(line)
    if m is None:
        proc.kill()
        pytest.fail(f"serve printed {line!r}; stderr {proc.stderr.read()}")
    return proc, m.group(1)


def stored(folder: Path) -> dict[str, dict]:
    """The store's rows (hash -> design and outputs), read here with SQLite itself."""
    uri = (folder / "store.sqlite").as_uri() + "?mode=ro"
    with closing(sqlite3.connect(uri, uri=True)) as db:
        rows = db.execute("SELECT design_hash, design, outputs FROM evaluations").fetchall()
    return {h: {"design": json.loads(d), "outputs": json.loads(o or "null")} for h, d, o in rows}


def wait_for(page, js: str, arg=None, timeout: float = 60.0) -> None:
    """Poll a JavaScript function of ``arg`` until it is true (page.wait_for_function
    compiles its predicate with eval, which the page's Content Security Policy refuses)."""
    deadline = time.monotonic() + timeout
    while not page.evaluate(js, arg):
        assert time.monotonic() < deadline, f"timed out after {timeout} s waiting for {js}"
        time.sleep(0.1)


def count(page) -> int:
    return int(page.locator("#design-count").text_content())


def points(page) -> int:
    """Markers plotly drew in the first criteria plot (the DOM, not the page's data)."""
    return page.locator("#scatter-0 .scatterlayer .point").count()


def isolated_design(page, trace: str = "EP-optimal") -> str | None:
    """A design of ``trace`` in the first criteria plot with no other design's marker within
    25 px (plotly gives a click to the nearest marker, larger ones first)."""
    return page.evaluate(
        """(trace) => {
        const gd = document.getElementById('scatter-0'), fl = gd._fullLayout;
        const pts = [];
        for (const t of gd.data) (t.customdata || []).forEach((h, i) => pts.push(
          {h, name: t.name, x: fl.xaxis.d2p(t.x[i]), y: fl.yaxis.d2p(t.y[i])}));
        const ok = pts.filter((p) => p.name === trace && pts.every((q) => q.h === p.h ||
          Math.hypot(q.x - p.x, q.y - p.y) > 25));
        return ok.length ? ok[0].h : null; }""",
        trace,
    )


def click_design(page, design_hash: str) -> None:
    """A real mouse click on the design's marker in the first criteria plot."""
    xy = page.evaluate(
        """(hash) => {
        const gd = document.getElementById('scatter-0'), fl = gd._fullLayout;
        const r = gd.getBoundingClientRect();
        for (const t of gd.data) {
          const i = (t.customdata || []).indexOf(hash);
          if (i >= 0) return {x: r.left + fl._size.l + fl.xaxis.d2p(t.x[i]),
                              y: r.top + fl._size.t + fl.yaxis.d2p(t.y[i])};
        }
        return null; }""",
        design_hash,
    )
    assert xy is not None, f"design {design_hash} is not plotted"
    page.mouse.move(xy["x"], xy["y"])
    page.mouse.click(xy["x"], xy["y"])


def click_until_shown(page, design_hash: str, panel: str = "a", tries: int = 3) -> None:
    """Click the design's marker until the panel shows it: while the study runs, new rows
    move the plot's axes between locating a marker and clicking it (a user clicks again)."""
    shown = "([p, h]) => document.querySelector(`#design-${p} code.hash`)?.textContent === h"
    for _ in range(tries):
        click_design(page, design_hash)
        deadline = time.monotonic() + 5
        while time.monotonic() < deadline:
            if page.evaluate(shown, [panel, design_hash]):
                return
            time.sleep(0.1)
    now = page.locator(f"#design-{panel} code.hash").all_text_contents()
    error = page.locator("#error").text_content()
    pytest.fail(f"{tries} clicks on {design_hash}: panel {panel} shows {now} ({error})")


def cell(page, panel: str, kind: str, name: str, column: int) -> float:
    text = page.locator(f"#design-{panel} tr[data-{kind}='{name}'] td").nth(column).text_content()
    return float(text)


def check_panel(page, panel: str, design_hash: str, row: dict) -> None:
    """The panel shows this design's variables and criteria as the store holds them."""
    wait_for(
        page,
        "([p, h]) => document.querySelector(`#design-${p} code.hash`)?.textContent === h",
        [panel, design_hash],
    )
    for name in ("k1x", "c2y", "m_carbody", "h_bogie"):
        assert cell(page, panel, "variable", name, 2) == pytest.approx(
            row["design"][name], rel=1e-4
        )
    for name in ("critical_speed", "ride_index"):
        assert cell(page, panel, "criterion", name, 1) == pytest.approx(
            row["outputs"][name], rel=1e-4
        )
        assert cell(page, panel, "output", name, 2) == pytest.approx(row["outputs"][name], rel=1e-5)


def test_the_page_follows_a_running_study(study, browser):
    folder, run = study
    serve, url = serve_cli(folder)
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    errors, requests = [], []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: requests.append(r.url))
    try:
        page.goto(url + "?interval=300")
        wait_for(page, "() => Number(document.getElementById('design-count').textContent) > 0")
        page.wait_for_selector("#scatter-0 .scatterlayer .point")
        first, first_points = count(page), points(page)
        assert run.poll() is None, "the study ended before the page showed it running"
        assert page.locator("#study-status").text_content() == "running"
        # a run still to finish (running, or starting: before its first generation)
        assert page.locator("#runs td.status-running, #runs td.status-starting").count() > 0
        # the design count and the scatter grow while the study runs
        grown = "(n) => Number(document.getElementById('design-count').textContent) > n"
        wait_for(page, grown, first + 5)
        wait_for(
            page,
            "(n) => document.querySelectorAll('#scatter-0 .scatterlayer .point').length > n",
            first_points + 5,
        )
        assert run.poll() is None or count(page) > first  # grew while it ran
        # the running run's row: generation k/N, designs, ETA
        running = page.locator("#runs tr:has(td.status-running)")
        if running.count():
            gen = running.locator("td").nth(3).text_content()
            assert re.fullmatch(r"\d+/6", gen), gen
        # click a design in the scatter and read its values
        rows = stored(folder)
        target = isolated_design(page) or isolated_design(page, "evaluated")
        assert target is not None, "every marker has a neighbour within 25 px"
        click_until_shown(page, target)
        check_panel(page, "a", target, rows[target])
        assert errors == []
        # offline: every request went to the dashboard itself (plotly.min.js included)
        assert "/static/plotly.min.js" in {u[len(url) - 1 :] for u in requests}
        assert [u for u in requests if not u.startswith(url)] == []
    finally:
        page.close()
        serve.terminate()
        serve.wait(10)


def digest(folder: Path) -> dict[str, str]:
    """Every file of a run folder by its SHA-256 (SQLite's -wal/-shm index files aside)."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and not p.name.endswith(("-wal", "-shm"))
    }


def test_a_finished_run_folder(study, browser, tmp_path):
    from railmdo.mdo.rail import StudyReader
    from railmdo.mdo.rail.dashboard import make_server

    folder, run = study
    assert run.wait(180) == 0, (folder.parent / "run.log").read_text()
    before = digest(folder)
    server = make_server(folder, port=0)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    page = browser.new_page(viewport={"width": 1500, "height": 1000})
    try:
        page.goto(server.url)
        page.wait_for_selector("#ep-table tbody tr")
        assert page.locator("#study-status").text_content() == "finished"
        results = {
            p.stem: json.loads(p.read_text())["result"]
            for p in sorted((folder / "results").glob("*.json"))
        }
        rows = stored(folder)
        assert count(page) == len(rows)
        for label, r in results.items():
            tr = page.locator(f"#runs tr[data-run='{label}'] td")
            assert tr.nth(2).text_content() == "finished"
            assert tr.nth(3).text_content() == "6/6"
            assert int(tr.nth(4).text_content()) == len(r["evaluations"])
            assert int(tr.nth(6).text_content()) == len(r["evaluations"]) - r["computed"]
        # the EP-optimal set is the report's (ep_optimal.csv, from the runs' results)
        shown = page.evaluate(
            "[...document.querySelectorAll('#ep-table tbody tr')].map(r => r.dataset.hash)"
        )
        with (folder / "ep_optimal.csv").open() as fh:
            report_ep = [line.split(",")[0] for line in fh.read().splitlines()[1:]]
        assert sorted(shown) == sorted(report_ep)
        # nominal and each run's best are marked in the scatter
        names = page.evaluate("document.getElementById('scatter-0').data.map(t => t.name)")
        assert {"nominal", "EP-optimal", "best w1-1-1", "best w1-1-4"} <= set(names)
        bests = page.evaluate(
            "Object.fromEntries(document.getElementById('scatter-0').data"
            ".filter(t => t.name.startsWith('best ')).map(t => [t.name, t.customdata[0]]))"
        )
        assert bests == {f"best {k}": r["best"] for k, r in results.items()}
        # two designs side by side: A by a click in the plot, B from the EP-optimal list
        a = results["w1-1-1"]["best"]
        b = next(h for h in reversed(shown) if h != a)
        click_until_shown(page, a)
        check_panel(page, "a", a, rows[a])
        page.check("input[name='slot'][value='b']")
        page.locator(f"#ep-table tbody tr[data-hash='{b}']").click()
        check_panel(page, "b", b, rows[b])
        diff = page.locator("#compare-table tr[data-variable='k1x'] td").nth(3).text_content()
        expected = rows[b]["design"]["k1x"] - rows[a]["design"]["k1x"]
        assert float(diff) == pytest.approx(expected, rel=1e-4)  # 5 digits shown
        assert "best of w1-1-1" in page.locator("#design-a .tags").text_content()
        docs = os.environ.get("RAILMDO_DOCS_SCREENSHOT")
        shot = DOCS / "dashboard.png" if docs else tmp_path / "dashboard.png"
        page.screenshot(path=str(shot), full_page=True)
        assert shot.stat().st_size > 20_000
    finally:
        page.close()
        server.shutdown()
        server.server_close()
    # the reader's DataFrames (the Python side of the same data)
    reader = StudyReader(folder)
    runs = reader.runs().set_index("label")
    assert list(runs["status"]) == ["finished", "finished"]
    assert list(runs["designs"]) == [len(r["evaluations"]) for r in results.values()]
    designs = reader.designs()
    assert len(designs) == len(rows) and set(designs["design_hash"]) == set(rows)
    assert sorted(reader.ep_optimal()["design_hash"]) == sorted(report_ep)
    history = reader.history()
    assert list(history.groupby("run")["designs"].max()) == list(runs["designs"])
    # nothing in the run folder changed (read-only)
    assert digest(folder) == before
