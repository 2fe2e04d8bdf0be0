"""The validation table as text and markdown, and the families' figures (PNG, matplotlib Agg)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from railmdo.mdo.rail.validation.result import ValidationResult

COLUMNS = ("case", "source", "quantity", "expected", "got", "tolerance", "result", "time_s")
#: Widths of the printed columns (characters; case ids are never cut); longer text is cut with
#: "~" (the markdown report and --json carry it whole).
WIDTHS = {"source": 30, "quantity": 30, "expected": 26, "got": 26, "tolerance": 22}


def _cut(text: str, width: int | None) -> str:
    return text if width is None or len(text) <= width else text[: width - 1] + "~"


def _counts_line(result: ValidationResult) -> str:
    c = result.counts()
    verdict = "PASSED" if result.ok else "FAILED"
    seconds = sum(r.time_s for r in result.rows)
    return (
        f"{verdict}: {c['pass']} passed, {c['fail']} failed, {c['error']} errors, "
        f"{c['skip']} skipped (backend {result.backend}, {seconds:.1f} s)"
    )


def text_table(result: ValidationResult) -> str:
    """Aligned columns, then the reasons of skipped, failed and errored cases, the notes and
    the count line."""
    rows = [
        {k: _cut(str(v if k != "time_s" else f"{v:.2f}"), WIDTHS.get(k)) for k, v in r.items()}
        for r in result.table()
    ]
    width = {k: max([len(k), *(len(r[k]) for r in rows)]) for k in COLUMNS}
    lines = []
    if rows:
        lines.append("  ".join(k.ljust(width[k]) for k in COLUMNS).rstrip())
        lines.append("  ".join("-" * width[k] for k in COLUMNS))
        lines += ["  ".join(r[k].ljust(width[k]) for k in COLUMNS).rstrip() for r in rows]
    for r in result.rows:
        if r.status != "pass" and r.detail:
            lines.append(f"{r.status} {r.case.id}: {r.detail}")
    lines += list(result.notes)
    lines.append(_counts_line(result))
    return "\n".join(lines)


def _md(text: str) -> str:
    return text.replace("|", "\\|")


def markdown(result: ValidationResult, figure_files: dict[str, str] | None = None) -> str:
    """``validation.md``: verdict, table, notes, reasons, justifications, figures."""
    from railmdo.mdo.rail.validation.catalogue import families

    import railmdo

    lines = [
        f"# railmdo validation: backend `{result.backend}`",
        "",
        f"railmdo {railmdo.__version__}. {_counts_line(result)}",
        "",
        "Cases without a capability test the library's own laws and run unchanged under any "
        "backend; a case needing a capability the backend lacks is skipped with the reason.",
        "",
        "| " + " | ".join(COLUMNS) + " |",
        "|" + "---|" * len(COLUMNS),
    ]
    for row in result.table():
        lines.append("| " + " | ".join(_md(str(row[k])) for k in COLUMNS) + " |")
    if result.notes:
        lines += ["", "## Families without cases", ""] + [f"- {n}" for n in result.notes]
    others = [r for r in result.rows if r.status != "pass" and r.detail]
    if others:
        lines += ["", "## Not passed", ""]
        lines += [f"- `{r.case.id}` ({r.status}): {_md(r.detail)}" for r in others]
    lines += ["", "## Cases and their tolerances", ""]
    fams = families()
    for name in result.families:
        rows = [r for r in result.rows if r.case.family == name]
        if not rows:
            continue
        lines += [f"### {fams[name].title}", ""]
        for r in rows:
            c = r.case
            cap = c.capability.value if c.capability is not None else "none (backend-independent)"
            lines.append(
                f"- `{c.id}`: {_md(c.title)}. Source: {_md(c.source)}. Tolerance "
                f"{c.expected.describe_tolerance()}: {_md(c.justification)}. Needs: {cap}."
            )
        lines.append("")
    if figure_files:
        lines += ["## Figures", ""]
        lines += [f"![{stem}]({name})" for stem, name in figure_files.items()]
    return "\n".join(lines) + "\n"


def figures(result: ValidationResult, directory: str | Path | None = None) -> dict[str, Any]:
    """``{stem: Figure}`` from every family's figure function, saved as PNG under
    ``directory`` when given (Agg canvas: no display needed)."""
    from railmdo.mdo.rail.validation.catalogue import families

    fams = families()
    out: dict[str, Any] = {}
    for name in result.families:
        family = fams.get(name)
        if family is None or family.figures is None:
            continue
        rows = [r for r in result.rows if r.case.family == name and r.status != "skip"]
        if not rows:
            continue
        out.update(family.figures(rows, _Named(result.backend)))
    if directory is not None:
        directory = Path(directory)
        for stem, fig in out.items():
            fig.savefig(directory / f"{stem}.png", dpi=100)
    return out


class _Named:
    """What a family's figure function may ask of the backend: its name."""

    def __init__(self, name: str) -> None:
        self.name = name


def write_report(result: ValidationResult, directory: str | Path) -> Path:
    """Write the figures and ``validation.md`` into ``directory`` (created if missing)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    figs = figures(result, directory)
    path = directory / "validation.md"
    path.write_text(markdown(result, {stem: f"{stem}.png" for stem in figs}))
    return path


# -- building blocks of the families' figures ----------------------------------------------
def label_axes(
    ax, xlabel: str, ylabel: str, title: str | None = None, legend: float | None = None, ncol=1
) -> None:
    """Axis labels, the title and (with ``legend``, its font size) the legend of a panel."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title is not None:
        ax.set_title(title)
    if legend is not None:
        ax.legend(fontsize=legend, ncol=ncol)


def trend_panel(ax, row, xlabel: str, ylabel: str, log: bool, title_chars: int | None = None):
    """A trend case's values against its ``data["x"]`` (green: passed, red: not), titled with
    the expected trend (cut at ``title_chars`` with "...") and the status; the panel is left
    empty (axis off) when the case did not run (``row`` None). Returns whether it drew."""
    if row is None:
        ax.set_axis_off()
        return False
    ax.plot(row.data["x"], row.got, "o-", color="C2" if row.passed else "C3")
    ax.set_xscale("log" if log else "linear")
    text = row.case.expected.description
    if title_chars is not None and len(text) > title_chars:
        text = text[:title_chars] + "..."
    label_axes(ax, xlabel, ylabel)
    ax.set_title(f"{text} ({row.status})", fontsize=9)
    ax.grid(True, alpha=0.3)
    return True
