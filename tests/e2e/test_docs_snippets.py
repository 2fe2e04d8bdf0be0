"""Every code block and command of README.md and docs/*.md runs as printed, in order, in a
neutral temporary folder (not the clone), as a new user types them.

What counts as a snippet:

- a fenced ```python block: run as a script (each document's blocks in order in one
  interpreter and namespace, later blocks use what earlier ones define, as a reader does;
  ``__name__`` is ``"__main__"`` so the documented guards work with spawned workers);
- a fenced ```toml block: a vehicle file (``base = ...``): loaded with ``load_vehicle``;
- an indented block whose every line starts with ``railmdo``, ``python`` or ``pip``: one
  shell command per line, run with bash in the document's folder (so ``railmdo init >
  study.toml`` feeds the next line); the exit status must be 0;
- anything else (a diagram, a formula, printed output) is not code and is listed as such.

A command is skipped, with its reason printed, when it holds a placeholder (an upper-case
word such as ``HOST`` or ``RUN_FOLDER``, a made-up backend name, a remote cluster address) or
is in :data:`MARKS`; optional parts written ``[...]`` are left out. Commands that take minutes
(the full default study, the benchmarks) are marked slow: the default suite proves the short
ones (about 30 s), ``pytest -m slow tests/e2e/test_docs_snippets.py`` runs the rest in the same
order. docs/backends.md's python blocks are run (with assertions on their output) by
tests/unit/adapters/test_backends_doc.py, and skipped here.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import textwrap
import time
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
MARKS: tuple[tuple[str, str, str, str], ...] = (
    ("README.md", "pip install . && railmdo run", "slow", "the full default study (~4.5 min)"),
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
    ("docs/study.md", "railmdo run study.toml", "slow", "the full default study (~4.5 min)"),
    ("docs/study.md", "railmdo run exp1_single", "slow", "experiment 1 (~2 min)"),
    ("docs/study.md", "railmdo resume run1", "slow", "needs run1 of the full default study"),
    ("docs/study.md", "railmdo report run1", "slow", "needs run1 of the full default study"),
    ("docs/study.md", "from railmdo.mdo.rail import RailStudy", "slow", "the full default study"),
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


def _run_command(s: Snippet, folder: Path, timeout: float) -> None:
    command = _without_options(s.text)
    cwd = ROOT if command.startswith("python benchmarks/") else folder  # clone-only scripts
    if command.startswith("pip install . && "):
        command = command.removeprefix("pip install . && ")  # installed already
    out = subprocess.run(
        ["bash", "-c", command],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=_env(),
    )
    assert out.returncode == 0, (
        f"{s.doc}:{s.line}: `{s.text}` exits {out.returncode}\n"
        f"stdout:\n{out.stdout[-3000:]}\nstderr:\n{out.stderr[-3000:]}"
    )


_PY_HEAD = """import time as __time
__blocks = {blocks!r}
if __name__ == "__main__":
    for __name, __code in __blocks:
        __start = __time.perf_counter()
        exec(compile(__code, __name, "exec"), globals())
        print(f"=== {{__name}}: {{__time.perf_counter() - __start:.1f}} s", flush=True)
"""


def _run_python(blocks: list[Snippet], folder: Path, timeout: float) -> None:
    """A document's python blocks, in order, in one interpreter: a script of the blocks, so
    spawned worker processes import it as ``__mp_main__`` and skip the guarded parts."""
    code = _PY_HEAD.format(blocks=[(f"{s.doc}:{s.line}", s.text) for s in blocks])
    script = folder / "docs_blocks.py"
    script.write_text(code)
    out = subprocess.run(
        [sys.executable, script.name],
        cwd=folder,
        capture_output=True,
        text=True,
        timeout=timeout,
        env=_env(),
    )
    print("\n".join(x for x in out.stdout.splitlines() if x.startswith("=== ")))
    assert out.returncode == 0, (
        f"python blocks of {blocks[0].doc} fail:\nstdout:\n{out.stdout[-3000:]}\n"
        f"stderr:\n{out.stderr[-4000:]}"
    )


def _run_toml(s: Snippet, folder: Path) -> None:
    path = folder / f"block_{s.line}.toml"
    path.write_text(s.text)
    out = subprocess.run(
        [sys.executable, "-c", f"import railmdo; print(railmdo.load_vehicle({str(path)!r}))"],
        cwd=folder,
        capture_output=True,
        text=True,
        env=_env(),
    )
    assert out.returncode == 0, f"{s.doc}:{s.line}: the vehicle file fails:\n{out.stderr}"


def run_document(doc: Path, folder: Path, slow: bool) -> list[str]:
    """Run a document's snippets in order in ``folder``: without ``slow``, those not marked;
    with it, every one not skipped. Python blocks run together where the first one stands.
    Returns the skip lines ("doc:line: reason")."""
    items = snippets(doc)
    skipped = []
    runnable = []
    for s in items:
        mark = s.mark()
        if s.kind == "text":
            continue
        if mark is not None and (mark[0] == "skip" or not slow):
            skipped.append(f"{s.doc}:{s.line}: {mark[0]}: {mark[1]}")
            continue
        runnable.append(s)
    blocks = [s for s in runnable if s.kind == "python"]
    failures = []
    done_python = False
    for s in runnable:
        start = time.perf_counter()
        try:
            if s.kind == "python":
                if done_python:
                    continue
                _run_python(blocks, folder, timeout=1800 if slow else 300)
                done_python = True
            elif s.kind == "toml":
                _run_toml(s, folder)
            else:
                _run_command(s, folder, timeout=3600 if slow else 300)
        except AssertionError as exc:  # go on: one report names every failing snippet
            failures.append(str(exc))
        print(f"{s.doc}:{s.line}: {s.kind} {time.perf_counter() - start:.1f} s")
    assert not failures, f"{len(failures)} snippet(s) fail:\n\n" + "\n\n".join(failures)
    return skipped


def _doc_id(path: Path) -> str:
    return path.relative_to(ROOT).as_posix()


@pytest.mark.parametrize("doc", DOCS, ids=_doc_id)
def test_short_snippets_run_as_printed(doc, tmp_path):
    for line in run_document(doc, tmp_path, slow=False):
        print(line)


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


def test_every_inline_command_parses():
    """The commands written in the prose name options the command line has (parsed, not run:
    the blocks above run the commands; these are the same commands in sentences)."""
    import contextlib
    import io
    import shlex

    from railmdo.mdo.rail.cli import COMMANDS, _parser

    names = {a for m in COMMANDS for a in _command_names(m)}
    parsed, failed = 0, []
    for doc in DOCS:
        for where, command in inline_commands(doc):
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
