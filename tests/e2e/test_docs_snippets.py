"""Every code block and command of README.md and docs/*.md runs as printed, in order, in a
neutral temporary folder (not the clone), as a new user types them.

What counts as a snippet:

- a fenced ```python block: exec'd in the document's namespace (later blocks use what earlier
  ones define, as a reader does; ``__name__`` is ``"__main__"`` so the documented guards work
  with spawned workers);
- a fenced ```toml block: a vehicle file (``base = ...``): loaded with ``load_vehicle``;
- an indented block whose every line starts with ``railmdo``, ``python``, ``pip``, ``dask``
  or ``openssl``: one command per line, in the document's folder (so ``railmdo init >
  study.toml`` feeds the next line); its exit status must be 0;
- anything else (a diagram, a formula, printed output) is not code.

A document's snippets run in order in one interpreter (:data:`_DRIVER`): a plain ``railmdo
...`` line through the console script's own ``main`` (no interpreter start per command), any
other line through bash. A snippet is skipped, with its reason printed, when it holds a
placeholder (an upper-case word such as ``HOST`` or ``RUN_FOLDER``, the cluster addresses of
docs/cluster.md's set-up) or is marked in :data:`MARKS`; optional parts written ``[...]`` are
left out. Snippets that take minutes (the full default study, the benchmarks) are marked slow:
the default suite runs the short ones (about 34 s of CPU), ``pytest -m slow
tests/e2e/test_docs_snippets.py`` all of them in the same order. Every ``railmdo`` line, slow
and skipped ones and those in the prose included, is also parsed against the command line.
docs/backends.md's python blocks run with assertions on their output in
tests/unit/adapters/test_backends_doc.py and are skipped here.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^( *)```(\w*)\n(.*?)^\1```", re.S | re.M)
COMMAND_WORDS = ("railmdo", "python", "pip", "dask", "openssl")
#: an argument that is a placeholder: HOST, RUN_FOLDER, FILE, NAME (not S1002, not an option)
PLACEHOLDER = re.compile(r"(?<![\w-])[A-Z][A-Z_]+(?![\w=-])")
#: the private addresses of docs/cluster.md's two-machine set-up
CLUSTER = re.compile(r"10\.0\.0\.\d")

_SELLAR = "~20 s; tests/e2e/mdo/test_example_sellar.py runs it from a neutral folder"
_PLUGIN = "installed in a throwaway folder by tests/e2e/adapters/test_example_backend_plugin.py"

#: (document, start of the command or block, "slow" | "skip", reason): every entry must match a
#: snippet (a test checks it), so a mark cannot outlive the text it was written for.
_SERVE = "serves until Ctrl-C; tests/e2e/mdo/test_dashboard.py runs it on a real study"
_FRAGMENT = (
    "a study file's keys, not a vehicle file; tests/unit/mdo/rail/test_study_constraints.py "
    "and test_robust.py read them"
)
MARKS: tuple[tuple[str, str, str, str], ...] = (
    ("README.md", "pip install . && railmdo run", "slow", "the full default study (~3.5 min)"),
    ("README.md", "python -m pip install", "skip", "installs the package and runs this suite"),
    ("README.md", "railmdo check ", "slow", "every conformance case on Exudyn (~1.5 min)"),
    ("README.md", "railmdo validate   ", "slow", "the whole catalogue on Exudyn (minutes)"),
    ("README.md", "railmdo validate --backend my_engine", "skip", "my_engine: a placeholder"),
    ("README.md", "python benchmarks/", "slow", "a timing script of the clone (minutes)"),
    ("README.md", "from pathlib import Path", "slow", "docs/mdo.md's Sellar study, run there"),
    ("README.md", "railmdo validate --backend reference", "slow", "~10 s; tests/validation"),
    ("README.md", "railmdo curve ", "slow", "~8 s; the curving block above runs the model"),
    ("docs/mdo.md", "python -m railmdo.examples.sellar", "slow", _SELLAR),
    ("docs/study.md", "pip install . && railmdo run", "slow", "the full default study"),
    ("docs/study.md", "railmdo run study.toml", "slow", "the full default study (~3.5 min)"),
    ("docs/study.md", "railmdo run exp1_single", "slow", "experiment 1 (~2 min)"),
    ("docs/study.md", "railmdo resume run1", "slow", "needs run1 of the full default study"),
    ("docs/study.md", "railmdo report run1", "slow", "needs run1 of the full default study"),
    ("docs/study.md", "from railmdo.mdo.rail import RailStudy", "slow", "the full default study"),
    ("docs/study.md", "railmdo serve run1", "skip", _SERVE),
    ("docs/study.md", 'disciplines = ["stability", "curving"]', "skip", _FRAGMENT),
    ("docs/study.md", "[robust]", "skip", _FRAGMENT),
    ("docs/cluster.md", "python -m pip install", "skip", "installs the dask extra"),
    ("docs/cluster.md", "railmdo run study.toml", "slow", "the full default study"),
    ("docs/backends.md", "railmdo check --backend mine", "skip", "mine: the reader's backend"),
    ("docs/backends.md", "pip install examples/backend_plugin", "skip", _PLUGIN),
    ("docs/backends.md", "railmdo check --backend fd_example", "skip", _PLUGIN),
    ("docs/backends.md", "railmdo stability --backend fd_example", "skip", _PLUGIN),
    ("docs/backends.md", "python benchmarks/stability.py --backend fd_example", "skip", _PLUGIN),
)


@dataclass(frozen=True)
class Snippet:
    doc: str  # relative to the repository, e.g. docs/study.md
    line: int  # 1-based line of its first line
    kind: str  # python | toml | command | text
    text: str

    def mark(self) -> tuple[str, str] | None:
        """("slow" | "skip", reason) for this snippet, or None to run it in the default suite."""
        for doc, start, mark, reason in MARKS:
            if doc == self.doc and self.text.startswith(start):
                return mark, reason
        if self.doc == "docs/backends.md" and self.kind in ("python", "toml"):
            return "skip", "run with assertions by tests/unit/adapters/test_backends_doc.py"
        if CLUSTER.search(self.text):
            return "skip", "needs the two-machine cluster of the set-up (10.0.0.2, 10.0.0.3)"
        if self.kind == "command":
            command = _without_options(self.text)
            if PLACEHOLDER.search(command):
                return "skip", f"placeholder {PLACEHOLDER.search(command)[0]}"
            if shutil.which(command.split()[0]) is None and command.split()[0] != "railmdo":
                return "skip", f"{command.split()[0]} is not installed here"
        return None


def _without_options(command: str) -> str:
    """The command without its comment and its optional ``[...]`` parts."""
    command = command.split("  #")[0]
    return re.sub(r"\s*\[[^\]]*\]", "", command).strip()


def snippets(path: Path, root: Path = ROOT) -> list[Snippet]:
    """The code of one document in order: fenced blocks and indented command blocks."""
    text = path.read_text()
    doc = path.relative_to(root).as_posix()
    out: list[Snippet] = []
    fenced = []
    for m in FENCE.finditer(text):
        indent, lang, body = m.groups()
        line = text.count("\n", 0, m.start()) + 2
        code = "\n".join(x[len(indent) :] for x in body.splitlines())
        kind = {"python": "python", "toml": "toml"}.get(lang, "text")
        out.append(Snippet(doc, line, kind, code))
        fenced.append((m.start(), m.end()))
    lines = text.splitlines()
    i = 0
    offset = 0
    starts = []
    for ln in lines:
        starts.append(offset)
        offset += len(ln) + 1
    while i < len(lines):
        inside = any(a <= starts[i] < b for a, b in fenced)
        if inside or not lines[i].startswith("    ") or (i and lines[i - 1].strip()):
            i += 1
            continue
        j = i
        while j < len(lines) and (lines[j].startswith("    ") or not lines[j].strip()):
            j += 1
        block = [(k + 1, lines[k].strip()) for k in range(i, j) if lines[k].strip()]
        if block and all(x.split()[0] in COMMAND_WORDS for _, x in block):
            out.extend(Snippet(doc, n, "command", c) for n, c in block)
        else:
            out.append(Snippet(doc, i + 1, "text", "\n".join(x[4:] for x in lines[i:j])))
        i = j
    return sorted(out, key=lambda s: s.line)


def _env() -> dict[str, str]:
    """The user's environment: the installed console script first on PATH, plots to files."""
    bindir = str(Path(sys.executable).parent)
    return {
        **os.environ,
        "PATH": bindir + os.pathsep + os.environ.get("PATH", ""),
        "MPLBACKEND": "Agg",
        "PYTHONPATH": "",  # nothing of the clone: the installed package only
    }


#: Runs one document's snippets in order in one interpreter (the same ``main`` the console
#: script calls, without an interpreter start per command): python blocks exec'd in its
#: namespace (``__name__ == "__main__"``; spawned workers import it as ``__mp_main__`` and skip
#: the guarded parts), vehicle files loaded, ``railmdo ...`` lines through ``main``, any other
#: line (``railmdo init > study.toml``, ``python ...``, ``openssl ...``) through bash.
_DRIVER = """
import contextlib as _contextlib
import io as _io
import json as _json
import os as _os
import shlex as _shlex
import subprocess as _subprocess
import sys as _sys
import time as _time
import traceback as _traceback


def _in_process(_command):
    from railmdo.mdo.rail.cli import main

    out, err = _io.StringIO(), _io.StringIO()
    with _contextlib.redirect_stdout(out), _contextlib.redirect_stderr(err):
        try:
            code = main(_shlex.split(_command)[1:])
        except SystemExit as stop:
            code = stop.code if isinstance(stop.code, int) else (0 if stop.code is None else 2)
        except BaseException:
            _traceback.print_exc()
            code = 1
    return code, out.getvalue(), err.getvalue()


def _run(_item):
    kind, text, cwd = _item["kind"], _item["text"], _item["cwd"]
    if kind == "python":
        try:
            exec(compile(text, _item["where"], "exec"), globals())
            return 0, "", ""
        except BaseException:
            return 1, "", _traceback.format_exc()
    if kind == "toml":
        import railmdo

        path = _os.path.join(cwd, "block_%s.toml" % _item["where"].rpartition(":")[2])
        with open(path, "w") as f:
            f.write(text)
        try:
            return 0, str(railmdo.load_vehicle(path).name), ""
        except BaseException:
            return 1, "", _traceback.format_exc()
    if text.startswith("railmdo ") and not any(c in text for c in "<>|&;$`*"):
        here = _os.getcwd()
        _os.chdir(cwd)
        try:
            return _in_process(text)
        finally:
            _os.chdir(here)
    done = _subprocess.run(["bash", "-c", text], cwd=cwd, capture_output=True, text=True)
    return done.returncode, done.stdout, done.stderr


if __name__ == "__main__":
    _report = []
    for _item in _json.loads(open(_sys.argv[1]).read()):
        _start = _time.perf_counter()
        _code, _out, _err = _run(_item)
        _report.append(
            dict(
                where=_item["where"],
                text=_item["text"],
                code=_code,
                stdout=_out[-3000:],
                stderr=_err[-4000:],
                seconds=_time.perf_counter() - _start,
            )
        )
        with open(_sys.argv[2], "w") as _f:
            _f.write(_json.dumps(_report))
"""


def _item(s: Snippet, folder: Path) -> dict:
    """What the driver runs for one snippet: the command as printed, less its optional
    ``[...]`` parts and comment, and a ``pip install . &&`` already done."""
    text = s.text
    cwd = folder
    if s.kind == "command":
        text = _without_options(text).removeprefix("pip install . && ")
        if text.startswith("python benchmarks/"):
            cwd = ROOT  # clone-only scripts
    return {"where": f"{s.doc}:{s.line}", "kind": s.kind, "text": text, "cwd": str(cwd)}


def run_document(doc: Path, folder: Path, slow: bool) -> list[str]:
    """Run a document's snippets in order in ``folder``: without ``slow``, those not marked;
    with it, every one not skipped. Returns the skip lines ("doc:line: reason")."""
    skipped, runnable = [], []
    for s in snippets(doc):
        mark = s.mark()
        if s.kind == "text":
            continue
        if mark is not None and (mark[0] == "skip" or not slow):
            skipped.append(f"{s.doc}:{s.line}: {mark[0]}: {mark[1]}")
            continue
        runnable.append(s)
    if not runnable:
        return skipped
    (folder / "snippets.json").write_text(json.dumps([_item(s, folder) for s in runnable]))
    driver = folder.parent / f"{folder.name}_driver.py"  # outside the user's folder
    driver.write_text(_DRIVER)
    results = folder.parent / f"{folder.name}_results.json"
    done = subprocess.run(
        [sys.executable, str(driver), str(folder / "snippets.json"), str(results)],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=3600 if slow else 300,
        env=_env(),
    )
    report = json.loads(results.read_text()) if results.exists() else []
    for r in report:
        print(f"{r['where']}: {r['seconds']:.1f} s  `{r['text'][:60]}`")
    failures = [
        f"{r['where']}: `{r['text']}` exits {r['code']}\nstdout:\n{r['stdout']}\n"
        f"stderr:\n{r['stderr']}"
        for r in report
        if r["code"] != 0
    ]
    if done.returncode != 0 or len(report) != len(runnable):
        failures.append(f"the driver stopped ({done.returncode}):\n{done.stderr[-4000:]}")
    assert not failures, f"{len(failures)} snippet(s) fail:\n\n" + "\n\n".join(failures)
    return skipped


def _doc_id(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


#: Files the default suite's snippets of a document say they write (checked after them).
WRITES = {
    "README.md": (
        "my_vehicle.toml",  # railmdo init --examples
        "my_psd.csv",
        "stability.png",  # result.plot("stability.png")
        "ride.png",
        "contact.png",
        "locus.png",  # railmdo stability ... --plot locus.png --csv locus.csv
        "locus.csv",
    ),
    "docs/mdo.md": ("out/sellar.db", "out/convergence.png"),
    "docs/study.md": ("study.toml",),
}


@pytest.mark.parametrize("doc", DOCS, ids=_doc_id)
def test_short_snippets_run_as_printed(doc, tmp_path):
    for line in run_document(doc, tmp_path, slow=False):
        print(line)
    for name in WRITES.get(_doc_id(doc), ()):
        assert (tmp_path / name).stat().st_size > 0, f"{_doc_id(doc)} wrote no {name}"


@pytest.mark.slow
@pytest.mark.parametrize("doc", DOCS, ids=_doc_id)
def test_every_snippet_runs_as_printed(doc, tmp_path):
    for line in run_document(doc, tmp_path, slow=True):
        print(line)


def test_every_mark_matches_a_snippet_and_every_skip_has_a_reason():
    found = [s for doc in DOCS for s in snippets(doc)]
    for doc, start, mark, reason in MARKS:
        assert mark in ("slow", "skip") and reason, (doc, start)
        assert any(s.doc == doc and s.text.startswith(start) for s in found), (
            f"MARKS entry {doc!r} {start!r} matches no snippet any more"
        )
    kinds = {s.kind for s in found}
    assert {"python", "toml", "command"} <= kinds


def test_extraction_finds_blocks_and_commands(tmp_path):
    sample = textwrap.dedent(
        """\
        Text.

            railmdo stability --json
            railmdo ride   # a comment

        ```python
        print(1)
        ```

            M q'' + K q = 0
        """
    )
    path = tmp_path / "sample.md"
    path.write_text(sample)
    got = [(s.kind, s.text) for s in snippets(path, tmp_path)]
    assert got == [
        ("command", "railmdo stability --json"),
        ("command", "railmdo ride   # a comment"),
        ("python", "print(1)"),
        ("text", "M q'' + K q = 0"),
    ]
    assert Snippet("d", 1, "command", "railmdo resume RUN_FOLDER").mark()[0] == "skip"
    assert Snippet("d", 1, "command", "railmdo run x [--timeout S]").mark() is None
    assert shutil.which("bash")


INLINE = re.compile(r"(?<!`)`(railmdo [^`]+)`(?!`)")


def inline_commands(path: Path) -> list[tuple[str, str]]:
    """(document, command) of every ``railmdo ...`` code span in the prose (outside blocks)."""
    text = FENCE.sub("", path.read_text()).replace("\n", " ")
    return [(_doc_id(path), " ".join(m.group(1).split())) for m in INLINE.finditer(text)]


def test_every_railmdo_command_parses():
    """Every ``railmdo`` command of the prose, and of the blocks, the slow and the skipped
    ones too, names options the command line has (parsed, not run; placeholders aside)."""
    import contextlib
    import io
    import shlex

    from railmdo.mdo.rail.cli import COMMANDS, _parser

    names = {a for m in COMMANDS for a in _command_names(m)}
    parsed, failed = 0, []
    for doc in DOCS:
        blocks = [
            (f"{s.doc}:{s.line}", _without_options(s.text).removeprefix("pip install . && "))
            for s in snippets(doc)
            if s.kind == "command"
        ]
        for where, command in inline_commands(doc) + blocks:
            if not command.startswith("railmdo "):
                continue
            words = command.split()
            if "..." in command or " / " in command or "/" in words[1]:
                continue  # a list of commands or an elision, not one command
            if words[1] not in names and not words[1].startswith("-"):
                continue  # printed output ("railmdo check: ...") or prose
            if len(words) == 2 and words[1] in names or words[-1].startswith("--"):
                continue  # names a command (`railmdo resume`) or an option (`check --vehicle`)
            if PLACEHOLDER.search(_without_options(command)):
                continue
            argv = shlex.split(_without_options(command))[1:]
            argv = argv[: next((i for i, w in enumerate(argv) if w in (">", "|")), len(argv))]
            sink = io.StringIO()
            try:
                with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
                    _parser().parse_args(argv)
            except SystemExit as stop:
                if stop.code != 0:  # --help and --version exit 0
                    failed.append(f"{where}: `{command}`: {sink.getvalue().strip()[-300:]}")
            parsed += 1
    assert not failed, "\n".join(failed)
    assert parsed >= 20  # the extraction finds the prose commands


def _command_names(module) -> list[str]:
    import argparse

    parser = argparse.ArgumentParser()
    module.add_parser(parser.add_subparsers())
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return list(sub.choices)
