"""Progress of long runs: generation k/N, evaluations, failures, best so far, ETA.

In a terminal a single line is redrawn in place (a bar); otherwise (CI, log files) one plain
line is printed per generation. Standard library only. A richer display (e.g. a ``rich`` live
bar) plugs in as a *sink*: any object with ``generation(step, total, evaluations, failures,
best, elapsed, eta)`` and ``message(text)`` methods given as the stream receives the numbers
instead of text.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO


def _fmt_time(seconds: float) -> str:
    seconds = max(0, int(round(seconds)))
    h, rem = divmod(seconds, 3600)
    m, s = divmod(rem, 60)
    return f"{h:d}:{m:02d}:{s:02d}" if h else f"{m:d}:{s:02d}"


class Progress:
    """Report progress to a stream.

    Parameters
    ----------
    total
        Number of generations (steps).
    stream
        Output stream (default ``sys.stderr``); ``None`` disables output.
    live
        Redraw one line in place; default: whether the stream is a terminal.
    """

    def __init__(self, total: int, stream: TextIO | None = sys.stderr, live: bool | None = None):
        self.total = total
        self.sink = stream if callable(getattr(stream, "generation", None)) else None
        self.stream = None if self.sink is not None else stream
        self.live = bool(
            self.stream is not None and (self.stream.isatty() if live is None else live)
        )
        self.start = time.perf_counter()
        self.first_step: int | None = None
        self.lines: list[str] = []

    def update(self, step: int, evaluations: int, failures: int, best: float | None) -> str:
        """Report that ``step`` of ``total`` steps is done; returns the text shown."""
        if self.first_step is None:
            self.first_step = step - 1
        elapsed = time.perf_counter() - self.start
        done = step - self.first_step
        eta = elapsed / done * (self.total - step) if done > 0 else float("nan")
        best_s = "-" if best is None else f"{best:.6g}"
        text = (
            f"generation {step}/{self.total}  evaluations {evaluations}  failures {failures}  "
            f"best {best_s}  elapsed {_fmt_time(elapsed)}  eta {_fmt_time(eta) if done else '?'}"
        )
        self.lines.append(text)
        if self.sink is not None:
            self.sink.generation(step, self.total, evaluations, failures, best, elapsed, eta)
        if self.stream is not None:
            if self.live:
                width = 24
                filled = int(width * step / max(1, self.total))
                bar = "#" * filled + "-" * (width - filled)
                end = "\n" if step >= self.total else ""
                self.stream.write(f"\r[{bar}] {text}\x1b[K{end}")
            else:
                self.stream.write(text + "\n")
            self.stream.flush()
        return text

    def message(self, text: str) -> None:
        """A one-off line (e.g. the SQP polish result)."""
        self.lines.append(text)
        if self.sink is not None:
            self.sink.message(text)
        if self.stream is not None:
            self.stream.write(("\n" if self.live else "") + text + "\n")
            self.stream.flush()
