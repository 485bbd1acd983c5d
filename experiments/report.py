"""One report builder for every command: ``report.md`` and a self-contained ``report.html``.

A report is a small document model: a :class:`Report` holds blocks
(headings, paragraphs, tables, verdict lists, figures, folded
:class:`Details`) and nested :class:`Section` s; figures are matplotlib
figures rendered to PNG when added. :meth:`Report.files` renders the
document twice: to Markdown (figures by relative path, ``figures/*.png``)
and to one HTML page (figures embedded as base64 PNG, so the single file can
be mailed or archived; no script, no external resource). The layout is the
same for every command: a bottom line and the headline figures first, then
the compact tables, then the long tables folded.

Typical use (any command)::

    from experiments.report import Report, ratio_table, verdict_list

    report = Report("Tuning the quarter-car weights", intro="What ran, in one line.")
    report.callout("Bottom line", ["H∞ (tuned) is 0.58× passive in RMS acceleration ..."])
    top = report.section("Where the tuned design wins")
    top.figure(matplotlib_figure, "history", "Objective against trial")
    top.add(ratio_table({"road A": metrics}, ("rms_accel", "wk_rms"), references=("Passive",)))
    top.add(verdict_list([("holds", "the tuned design beats PDD on every road")]))
    with_details = report.details("Every trial")          # folded in HTML
    with_details.table(("trial", "γ"), rows)
    files = report.files()    # {"report.md": ..., "report.html": ..., "figures/history.png": ...}

``files()`` returns bytes only; the command writes them with its own write
path (``experiments.commands.run.write_output``: staging folder, atomic).

Cells of a :class:`Table` are strings or :class:`Cell` (text with a tone:
``good`` / ``bad`` / ``mixed`` / ``neutral``). Tones are drawn as a
background colour *and* a symbol (✔ ✘ ◐), never by colour alone. Verdict
words of the project (``holds``, ``direction only``, ``does not hold``,
and ``better`` / ``worse`` / ``best`` ...) map to tones through
:func:`verdict_tone`; any other word may be given an explicit tone.
"""

from __future__ import annotations

import base64
import html
import math
import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "BulletList", "Callout", "Cell", "Code", "Details", "Heading", "Image", "Paragraph", "Report",
    "ReportDocument", "Section", "TONES", "Table", "VerdictItem", "VerdictList", "format_number",
    "format_ratio", "metric_table", "ratio_cell", "ratio_table", "render_html", "render_markdown",
    "split_table", "verdict_cell", "verdict_list", "verdict_tone",
]

#: Tones a cell or verdict may have, with the symbol that marks it (colour is never the only cue).
TONES = {"good": "✔", "bad": "✘", "mixed": "◐", "neutral": "•"}

#: Verdict words used across the toolkit -> tone.
_VERDICT_TONES = {
    "holds": "good", "hold": "good", "yes": "good", "pass": "good", "passes": "good", "better": "good",
    "best": "good", "wins": "good", "certified": "good", "ok": "good",
    "direction only": "mixed", "partly": "mixed", "partial": "mixed", "tie": "mixed", "mixed": "mixed",
    "does not hold": "bad", "no": "bad", "fail": "bad", "fails": "bad", "failed": "bad", "worse": "bad",
    "worst": "bad", "loses": "bad", "not certified": "bad",
}


def verdict_tone(word: str) -> str | None:
    """The tone of a verdict word (``holds`` -> ``good`` ...), None if the word has none."""
    return _VERDICT_TONES.get(str(word).strip().lower())


# ----------------------------------------------------------------------------- document model
@dataclass(frozen=True)
class Heading:
    """A heading; level 1 is the title, sections start at 2."""

    level: int
    text: str


@dataclass(frozen=True)
class Paragraph:
    """Text with inline ``code``, **bold** and *italic*."""

    text: str


@dataclass(frozen=True)
class BulletList:
    items: tuple[str, ...]


@dataclass(frozen=True)
class Code:
    """Preformatted text (wraps in HTML; never widens the page)."""

    text: str


@dataclass(frozen=True)
class Cell:
    """A table cell with an optional tone (drawn as colour and symbol) and a hover title.

    Attributes
    ----------
    text : str
    tone : {"good", "bad", "mixed", "neutral"} or None
    note : str
        Smaller text after the main text (e.g. the numbers behind a verdict).
    strong : bool
        Bold (e.g. the best value of a column).
    """

    text: str
    tone: str | None = None
    note: str = ""
    strong: bool = False

    def __post_init__(self) -> None:
        if self.tone is not None and self.tone not in TONES:
            raise ValueError(f"Cell.tone must be one of {sorted(TONES)} or None, got {self.tone!r}")


@dataclass(frozen=True)
class Table:
    """A table; cells are ``str`` or :class:`Cell`.

    Attributes
    ----------
    header : tuple of str
    rows : tuple of tuples of (str or Cell)
    caption : str
    groups : tuple of (str, int)
        Optional first header row: (text, number of columns it spans); the spans
        must add up to ``len(header)``. Markdown prefixes each column's header
        with its group.
    """

    header: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]
    caption: str = ""
    groups: tuple[tuple[str, int], ...] = ()

    def __post_init__(self) -> None:
        for index, row in enumerate(self.rows):
            if len(row) != len(self.header):
                raise ValueError(f"Table row {index} has {len(row)} cells, the header {len(self.header)}")
        if self.groups and sum(span for _, span in self.groups) != len(self.header):
            raise ValueError(f"Table.groups spans add up to {sum(s for _, s in self.groups)}, "
                             f"the header has {len(self.header)} columns")


@dataclass(frozen=True)
class Image:
    """A figure: ``path`` is relative to the report (``figures/x.png``); its bytes are in the files."""

    path: str
    caption: str


@dataclass(frozen=True)
class VerdictItem:
    """One verdict: the word (``holds``...), its tone, and what it is about."""

    verdict: str
    text: str
    tone: str | None = None

    @property
    def resolved_tone(self) -> str:
        return self.tone or verdict_tone(self.verdict) or "neutral"


@dataclass(frozen=True)
class VerdictList:
    items: tuple[VerdictItem, ...]


@dataclass(frozen=True)
class Callout:
    """A highlighted box (the bottom line at the top of a report)."""

    title: str
    items: tuple[Any, ...]  # str or VerdictItem


@dataclass(frozen=True)
class Details:
    """Blocks folded under a one-line summary (``<details>``; open in Markdown viewers that support it)."""

    summary: str
    blocks: tuple[Any, ...]


@dataclass(frozen=True)
class SectionBlock:
    """A rendered section: heading at ``level`` and its blocks."""

    level: int
    title: str
    blocks: tuple[Any, ...]
    anchor: str


@dataclass(frozen=True)
class ReportDocument:
    title: str
    blocks: tuple[Any, ...] = field(default=())
    intro: str = ""


# ----------------------------------------------------------------------------- builder
class _Container:
    """Shared block-adding methods of :class:`Report`, :class:`Section` and :class:`_DetailsBuilder`."""

    def __init__(self, report: Report, level: int) -> None:
        self._report = report
        self._level = level
        self._blocks: list[Any] = []

    def add(self, *blocks: Any) -> _Container:
        """Append ready-made blocks (e.g. from :func:`ratio_table`); returns self."""
        for block in blocks:
            if not isinstance(block, _BLOCK_TYPES):
                raise ValueError(f"report block must be one of {[t.__name__ for t in _BLOCK_TYPES]}, "
                                 f"got {type(block).__name__}")
            self._blocks.append(block)
        return self

    def paragraph(self, text: str) -> _Container:
        return self.add(Paragraph(text))

    def bullets(self, items: Iterable[str]) -> _Container:
        return self.add(BulletList(tuple(items)))

    def code(self, text: str) -> _Container:
        return self.add(Code(text))

    def table(self, header: Sequence[str], rows: Iterable[Sequence[Any]], caption: str = "",
              groups: Sequence[tuple[str, int]] = ()) -> _Container:
        return self.add(Table(tuple(header), tuple(tuple(r) for r in rows), caption, tuple(groups)))

    def verdicts(self, items: Iterable[tuple[str, str] | VerdictItem]) -> _Container:
        return self.add(verdict_list(items))

    def callout(self, title: str, items: Iterable[Any]) -> _Container:
        return self.add(Callout(title, tuple(items)))

    def figure(self, figure: Any, name: str, caption: str) -> _Container:
        """Render a matplotlib figure to ``figures/<name>.png`` and show it here.

        Raises
        ------
        ValueError
            If ``name`` is not a plain file stem or a figure of that name was already added.
        """
        from experiments.plots import png_bytes

        return self.image(f"figures/{_stem(name)}.png", caption, png_bytes(figure))

    def image(self, path: str, caption: str, data: bytes | None = None) -> _Container:
        """Show the image ``path`` (relative); ``data``: its PNG bytes, unless already in the report's files."""
        files = self._report._files
        if data is not None:
            if path in files and files[path] != data:
                raise ValueError(f"report image {path!r} added twice with different contents")
            files[path] = data
        return self.add(Image(path, caption))

    def section(self, title: str) -> Section:
        """A sub-section (one heading level deeper), added here and returned to be filled."""
        section = Section(self._report, self._level + 1, title)
        self._blocks.append(section)
        return section

    def details(self, summary: str) -> _DetailsBuilder:
        """A folded group of blocks, added here and returned to be filled."""
        folded = _DetailsBuilder(self._report, self._level, summary)
        self._blocks.append(folded)
        return folded

    def _freeze(self) -> tuple[Any, ...]:
        return tuple(b._freeze_block() if isinstance(b, _Container) else b for b in self._blocks)


class Section(_Container):
    """A titled part of a report; make it with :meth:`Report.section` (or ``section.section``)."""

    def __init__(self, report: Report, level: int, title: str) -> None:
        super().__init__(report, level)
        self.title = title
        self.anchor = report._anchor(title)

    def _freeze_block(self) -> SectionBlock:
        return SectionBlock(self._level, self.title, self._freeze(), self.anchor)


class _DetailsBuilder(_Container):
    def __init__(self, report: Report, level: int, summary: str) -> None:
        super().__init__(report, level)
        self.summary = summary

    def _freeze_block(self) -> Details:
        return Details(self.summary, self._freeze())


class Report(_Container):
    """A report under construction (see the module docstring).

    Parameters
    ----------
    title : str
    intro : str
        One line under the title (what ran, when); inline ``code`` and **bold**.
    """

    def __init__(self, title: str, intro: str = "") -> None:
        self._files: dict[str, bytes] = {}
        self._anchors: set[str] = set()
        super().__init__(self, 1)
        self.title = title
        self.intro = intro

    def _anchor(self, title: str) -> str:
        base = re.sub(r"[^a-z0-9]+", "-", title.lower()).strip("-") or "section"
        anchor, n = base, 2
        while anchor in self._anchors:
            anchor, n = f"{base}-{n}", n + 1
        self._anchors.add(anchor)
        return anchor

    def document(self) -> ReportDocument:
        """The finished document model."""
        return ReportDocument(self.title, self._freeze(), self.intro)

    @property
    def images(self) -> dict[str, bytes]:
        """Relative path -> PNG bytes of every figure added so far."""
        return dict(self._files)

    def files(self, name: str = "report") -> dict[str, bytes]:
        """``{name}.md``, ``{name}.html`` and every figure, as relative path -> bytes."""
        document = self.document()
        out = dict(self._files)
        out[f"{name}.md"] = render_markdown(document).encode("utf-8")
        out[f"{name}.html"] = render_html(document, self._files).encode("utf-8")
        return out


_BLOCK_TYPES = (Heading, Paragraph, BulletList, Code, Table, Image, VerdictList, Callout, Details, SectionBlock)


def _stem(name: str) -> str:
    if not isinstance(name, str) or not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.\-]*", name) or ".." in name:
        raise ValueError(f"figure name must be a file stem of letters, digits, '_', '-', '.', got {name!r}")
    return name


# ----------------------------------------------------------------------------- helpers: numbers and cells
def format_number(value: Any, digits: int = 4) -> str:
    """``value`` to ``digits`` significant digits; ``-`` for None; strings unchanged."""
    if value is None:
        return "-"
    if isinstance(value, str):
        return value
    value = float(value)
    if not math.isfinite(value):
        return str(value)
    return f"{value:.{digits}g}"


def format_ratio(ratio: float) -> str:
    """A ratio as ``0.614×`` (three decimals below 10, so 0.5 % differences show)."""
    return f"{ratio:.3f}×" if math.isfinite(ratio) and ratio < 10 else f"{ratio:.3g}×"


def ratio_cell(value: float | None, reference: float | None, *, higher_is_better: bool = False,
               tolerance: float = 0.005, strong: bool = False, note: str = "") -> Cell:
    """``value / reference`` as a cell: ``good`` if better than the reference by more than ``tolerance``."""
    if value is None or reference is None or not reference or not math.isfinite(value) \
            or not math.isfinite(reference):
        return Cell("-", note=note)
    ratio = value / reference
    better = ratio < 1 - tolerance if not higher_is_better else ratio > 1 + tolerance
    worse = ratio > 1 + tolerance if not higher_is_better else ratio < 1 - tolerance
    tone = "good" if better else "bad" if worse else "neutral"
    return Cell(format_ratio(ratio), tone, note=note, strong=strong)


def verdict_cell(verdict: str, note: str = "", tone: str | None = None) -> Cell:
    """A verdict word as a cell (tone from :func:`verdict_tone` unless given), the numbers in ``note``."""
    return Cell(verdict, tone or verdict_tone(verdict) or "neutral", note=note, strong=True)


def verdict_list(items: Iterable[tuple[str, str] | VerdictItem]) -> VerdictList:
    """A list of verdicts: ``(word, what it is about)`` pairs or :class:`VerdictItem`."""
    out = []
    for item in items:
        if isinstance(item, VerdictItem):
            out.append(item)
        else:
            verdict, text = item
            out.append(VerdictItem(str(verdict), str(text)))
    return VerdictList(tuple(out))


def _label(names: Mapping[str, str] | None, label: str) -> str:
    return (names or {}).get(label, label)


def ratio_table(data: Mapping[str, Mapping[str, Mapping[str, float]]], metrics: Sequence[str],
                references: Sequence[str], *, controllers: Sequence[str] | None = None,
                names: Mapping[str, str] | None = None, metric_names: Mapping[str, str] | None = None,
                higher_is_better: Iterable[str] = (), caption: str = "", tolerance: float = 0.005) -> Table:
    """Compact table: controller × (group, metric, reference), each cell ``value / reference``.

    Parameters
    ----------
    data : Mapping[group, Mapping[controller, Mapping[metric, float]]]
        Groups are usually roads. A controller or metric missing in a group
        gives ``-`` (e.g. a bound that has no tyre-force metric).
    metrics : sequence of str
        Metric names shown, in order (lower is better unless in ``higher_is_better``).
    references : sequence of str
        Controllers the ratios are taken to (e.g. ``("Passive", "PDD")``); a
        reference absent from a group gives ``-`` there.
    controllers : sequence of str, optional
        Rows, in order (default: every controller of any group, first seen first).
    names, metric_names : Mapping, optional
        Display names of controllers / metrics.

    Returns
    -------
    Table
        Column groups name the group and metric; the best ratio of each column is bold.
    """
    if not references:
        raise ValueError("references must name at least one controller")
    higher = set(higher_is_better)
    if controllers is None:
        controllers = list(dict.fromkeys(label for group in data.values() for label in group))
    columns = [(group, metric, ref) for group in data for metric in metrics for ref in references]
    header = tuple(f"÷ {_label(names, ref)}" for _, _, ref in columns)
    groups = []
    for group in data:
        for metric in metrics:
            groups.append((f"{group}: {_label(metric_names, metric)}", len(references)))
    best: dict[int, float] = {}
    cells: dict[tuple[str, int], Cell] = {}
    for col, (group, metric, ref) in enumerate(columns):
        table = data[group]
        reference = table.get(ref, {}).get(metric)
        values = {}
        for label in controllers:
            value = table.get(label, {}).get(metric)
            cells[(label, col)] = ratio_cell(value, reference, higher_is_better=metric in higher,
                                             tolerance=tolerance)
            if value is not None and reference and label != ref and math.isfinite(value):
                values[label] = value
        if values:
            pick = max if metric in higher else min
            best[col] = pick(values.values())
            for label, value in values.items():
                if value == best[col]:
                    c = cells[(label, col)]
                    cells[(label, col)] = Cell(c.text, c.tone, c.note, strong=True)
    rows = tuple((_label(names, label), *(cells[(label, col)] for col in range(len(columns))))
                 for label in controllers)
    return Table(("controller", *header), rows, caption, (("", 1), *groups))


def metric_table(metrics: Mapping[str, Mapping[str, float]], columns: Sequence[str], *,
                 reference: str | None = None, units: Mapping[str, str] | None = None,
                 names: Mapping[str, str] | None = None, extra: Mapping[str, Sequence[str]] | None = None,
                 extra_header: Sequence[str] = (), higher_is_better: Iterable[str] = (), caption: str = "",
                 digits: int = 4) -> Table:
    """Absolute values, controller × metric; with ``reference`` each cell's tone compares with that row.

    Parameters
    ----------
    metrics : Mapping[controller, Mapping[metric, float]]
    columns : sequence of str
        Metrics shown (missing values: ``-``).
    reference : str, optional
        Controller the tones compare with (the reference row has none).
    units : Mapping[metric, unit], optional
        Appended to the header as ``[unit]``.
    extra : Mapping[controller, sequence of str], optional
        More cells per row, headed by ``extra_header``.
    """
    higher = set(higher_is_better)
    header = [f"{m} [{units[m]}]" if units and units.get(m) else m for m in columns]
    rows = []
    for label, values in metrics.items():
        row: list[Any] = [_label(names, label)]
        for metric in columns:
            value = values.get(metric)
            text = format_number(value, digits)
            if reference is None or label == reference or value is None:
                row.append(text)
                continue
            ref = metrics.get(reference, {}).get(metric)
            tone = ratio_cell(value, ref, higher_is_better=metric in higher).tone if ref else None
            row.append(Cell(text, tone if tone != "neutral" else None))
        row += list((extra or {}).get(label, ("-",) * len(extra_header)))
        rows.append(tuple(row))
    return Table(("controller", *header, *extra_header), tuple(rows), caption)


def split_table(table: Table, max_columns: int = 8) -> tuple[Table, ...]:
    """A wide table as several stacked ones of at most ``max_columns`` columns, each repeating column 0.

    For long per-metric tables, so that no table is wider than the page at any
    window width (the caption goes to the first part).

    Raises
    ------
    ValueError
        If ``max_columns < 2`` or the table has column groups (split those by hand).
    """
    if isinstance(max_columns, bool) or not isinstance(max_columns, int) or max_columns < 2:
        raise ValueError(f"max_columns must be an integer >= 2, got {max_columns!r}")
    if table.groups:
        raise ValueError("split_table: a table with column groups is not split automatically")
    if len(table.header) <= max_columns:
        return (table,)
    step = max_columns - 1
    parts = []
    for start in range(1, len(table.header), step):
        columns = [0, *range(start, min(start + step, len(table.header)))]
        parts.append(Table(tuple(table.header[i] for i in columns),
                           tuple(tuple(row[i] for i in columns) for row in table.rows),
                           table.caption if not parts else ""))
    return tuple(parts)


# ----------------------------------------------------------------------------- Markdown
def _md_text(cell: Any) -> str:
    if isinstance(cell, Cell):
        text = cell.text
        if cell.strong:
            text = f"**{text}**"
        if cell.tone:
            text = f"{TONES[cell.tone]} {text}"
        if cell.note:
            text += f": {cell.note}"
        return text
    return str(cell)


def _md_cell(cell: Any) -> str:
    return _md_text(cell).replace("|", "\\|").replace("\n", " ")


def _md_verdict(item: VerdictItem) -> str:
    return f"{TONES[item.resolved_tone]} **{item.verdict}**: {item.text}"


def _md_blocks(blocks: Sequence[Any], lines: list[str]) -> None:
    for block in blocks:
        if isinstance(block, Heading):
            lines += ["#" * block.level + " " + block.text, ""]
        elif isinstance(block, SectionBlock):
            lines += ["#" * min(block.level, 6) + " " + block.title, ""]
            _md_blocks(block.blocks, lines)
        elif isinstance(block, Paragraph):
            lines += [block.text, ""]
        elif isinstance(block, BulletList):
            lines += [f"- {item}" for item in block.items] + [""]
        elif isinstance(block, Code):
            lines += ["```", block.text.rstrip("\n"), "```", ""]
        elif isinstance(block, Table):
            if block.caption:
                lines += [f"*{block.caption}*", ""]
            header = list(block.header)
            if block.groups:
                spans = [g for g, span in block.groups for _ in range(span)]
                header = [f"{g} {h}".strip() if g else h for g, h in zip(spans, header)]
            lines.append("| " + " | ".join(_md_cell(h) for h in header) + " |")
            lines.append("|" + "|".join("---" for _ in header) + "|")
            lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in block.rows]
            lines.append("")
        elif isinstance(block, Image):
            lines += [f"![{block.caption}]({block.path})", "", f"*{block.caption}*", ""]
        elif isinstance(block, VerdictList):
            lines += [f"- {_md_verdict(item)}" for item in block.items] + [""]
        elif isinstance(block, Callout):
            lines += [f"> **{block.title}**", ">"]
            lines += [f"> - {_md_verdict(i) if isinstance(i, VerdictItem) else i}" for i in block.items]
            lines.append("")
        elif isinstance(block, Details):
            lines += ["<details>", f"<summary>{html.escape(block.summary)}</summary>", ""]
            _md_blocks(block.blocks, lines)
            lines += ["</details>", ""]
        else:  # pragma: no cover - _Container.add admits only the blocks above
            raise ValueError(f"unknown report block {block!r}")


def render_markdown(document: ReportDocument) -> str:
    """The document as GitHub-flavoured Markdown (images by relative path, verdicts with symbols)."""
    lines = [f"# {document.title}", ""]
    if document.intro:
        lines += [document.intro, ""]
    _md_blocks(document.blocks, lines)
    return "\n".join(lines).rstrip() + "\n"


# ----------------------------------------------------------------------------- HTML
_INLINE_CODE = re.compile(r"`([^`]+)`")
_BOLD = re.compile(r"\*\*([^*]+)\*\*")
#: Markdown's ``*italic*``: not inside a word (``a*b*c``) nor around spaces (``2 * 3 * 4``).
_ITALIC = re.compile(r"(?<![\w*])\*(?=[^\s*])([^*\n]+?)(?<=[^\s*])\*(?![\w*])")


def _inline_html(text: str) -> str:
    escaped = html.escape(str(text), quote=False)
    escaped = _INLINE_CODE.sub(r"<code>\1</code>", escaped)
    escaped = _BOLD.sub(r"<strong>\1</strong>", escaped)
    return _ITALIC.sub(r"<em>\1</em>", escaped)


_STYLE = """
* { box-sizing: border-box; }
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; max-width: 72rem; margin: 1.2rem auto;
       padding: 0 1rem; color: #1f2328; line-height: 1.42; overflow-wrap: break-word; }
h1 { font-size: 1.6rem; margin: 0 0 0.3rem; } h2 { font-size: 1.3rem; margin-top: 2rem;
border-bottom: 1px solid #d0d7de; padding-bottom: 0.2rem; } h3 { font-size: 1.08rem; margin-top: 1.4rem; }
p.intro { color: #57606a; margin-top: 0; font-size: 0.92rem; }
nav { font-size: 0.88rem; margin: 0.3rem 0 0.8rem; color: #57606a; } nav a { margin-right: 0.9rem; }
table { border-collapse: collapse; margin: 0.4rem 0 1.1rem; font-size: 0.84rem; }
div.table-wrap { max-width: 100%; overflow-x: auto; }
th, td { border: 1px solid #d0d7de; padding: 0.2rem 0.45rem; text-align: left; vertical-align: top; }
th { background: #f6f8fa; font-weight: 600; } th.group { text-align: center; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
td small, li small { color: #57606a; display: block; font-size: 0.78rem; }
code, pre { font-family: ui-monospace, Menlo, Consolas, monospace; font-size: 0.82rem; }
pre { background: #f6f8fa; padding: 0.6rem; white-space: pre-wrap; overflow-wrap: anywhere; }
figure { margin: 0.6rem 0 1.2rem; } figure img { max-width: 100%; height: auto; display: block; }
figcaption { font-size: 0.86rem; color: #57606a; margin-top: 0.2rem; }
caption { caption-side: top; text-align: left; font-size: 0.86rem; color: #57606a; padding-bottom: 0.25rem; }
.tone-good { background: #dafbe1; } .tone-bad { background: #ffebe9; } .tone-mixed { background: #fff8c5; }
.tone-neutral { background: #f6f8fa; }
.sym { font-weight: 700; margin-right: 0.25rem; } .tone-good .sym { color: #1a7f37; }
.tone-bad .sym { color: #cf222e; } .tone-mixed .sym { color: #9a6700; } .tone-neutral .sym { color: #57606a; }
ul.verdicts { list-style: none; padding-left: 0; } ul.verdicts li { padding: 0.2rem 0.5rem; margin: 0.15rem 0;
border-radius: 4px; }
div.callout { border: 1px solid #d0d7de; border-left: 5px solid #0969da; background: #f6f8fa;
padding: 0.5rem 0.9rem; margin: 0.5rem 0 0.9rem; } div.callout h2 { border: none; margin: 0.1rem 0 0.3rem;
font-size: 1.1rem; } div.callout ul { margin: 0.2rem 0; padding-left: 1.2rem; }
div.callout ul.verdicts { padding-left: 0; }
details { margin: 0.4rem 0 0.9rem; border: 1px solid #d0d7de; border-radius: 4px; padding: 0.3rem 0.7rem; }
details > summary { cursor: pointer; font-weight: 600; }
/* a laptop window (1000 px): the 13-column headline ratio tables fit without a scroll bar */
@media (max-width: 75rem) { table { font-size: 0.75rem; } th, td { padding: 0.15rem 0.25rem; }
.sym { margin-right: 0.15rem; } }
"""


def _tone_class(tone: str | None) -> str:
    return f' class="tone-{tone}"' if tone else ""


def _symbol(tone: str | None) -> str:
    return f'<span class="sym" aria-hidden="false">{TONES[tone]}</span>' if tone else ""


_NUMERIC = re.compile(r"^[-+−]?[\d.,]+(e[-+]?\d+)?\s*(×|%|[a-zA-Z/²]*)?$")


def _breakable(markup: str) -> str:
    """Break opportunities after ``_`` and ``/`` (identifiers, paths) so a table column can be narrow."""
    return re.sub(r"([_/])(?=[^<>]*(<|$))", r"\1<wbr>", markup)


def _html_cell(cell: Any) -> str:
    if isinstance(cell, Cell):
        text = _breakable(_inline_html(cell.text))
        if cell.strong:
            text = f"<strong>{text}</strong>"
        note = f"<small>{_inline_html(cell.note)}</small>" if cell.note else ""
        classes = []
        if cell.tone:
            classes.append(f"tone-{cell.tone}")
        if not cell.note and _NUMERIC.match(cell.text):
            classes.append("num")
        attr = f' class="{" ".join(classes)}"' if classes else ""
        return f"<td{attr}>{_symbol(cell.tone)}{text}{note}</td>"
    text = str(cell)
    attr = ' class="num"' if _NUMERIC.match(text) else ""
    return f"<td{attr}>{_breakable(_inline_html(text))}</td>"


def _html_verdict(item: VerdictItem, tag: str = "li") -> str:
    tone = item.resolved_tone
    return (f"<{tag}{_tone_class(tone)}>{_symbol(tone)}<strong>{_inline_html(item.verdict)}</strong>: "
            f"{_inline_html(item.text)}</{tag}>")


def _html_blocks(blocks: Sequence[Any], images: Mapping[str, bytes], parts: list[str]) -> None:
    for block in blocks:
        if isinstance(block, Heading):
            level = min(max(block.level, 2), 6)
            parts.append(f"<h{level}>{_inline_html(block.text)}</h{level}>")
        elif isinstance(block, SectionBlock):
            level = min(max(block.level, 2), 6)
            parts.append(f'<section id="{block.anchor}"><h{level}>{_inline_html(block.title)}</h{level}>')
            _html_blocks(block.blocks, images, parts)
            parts.append("</section>")
        elif isinstance(block, Paragraph):
            parts.append(f"<p>{_inline_html(block.text)}</p>")
        elif isinstance(block, BulletList):
            parts.append("<ul>" + "".join(f"<li>{_inline_html(item)}</li>" for item in block.items) + "</ul>")
        elif isinstance(block, Code):
            parts.append(f"<pre><code>{html.escape(block.text)}</code></pre>")
        elif isinstance(block, Table):
            caption = f"<caption>{_inline_html(block.caption)}</caption>" if block.caption else ""
            group_row = ""
            if block.groups:
                group_row = "<tr>" + "".join(
                    f'<th class="group" colspan="{span}">{_inline_html(text)}</th>' if span > 1
                    else f'<th class="group">{_inline_html(text)}</th>' for text, span in block.groups) + "</tr>"
            head = "".join(f"<th>{_breakable(_inline_html(h))}</th>" for h in block.header)
            body = "".join("<tr>" + "".join(_html_cell(c) for c in row) + "</tr>" for row in block.rows)
            # the wrapper scrolls a table that cannot wrap to the window (a last resort: the page never widens)
            parts.append(f'<div class="table-wrap"><table>{caption}<thead>{group_row}<tr>{head}</tr></thead>'
                         f"<tbody>{body}</tbody></table></div>")
        elif isinstance(block, Image):
            if block.path not in images:
                raise ValueError(f"report image {block.path!r} was not rendered")
            data = base64.b64encode(images[block.path]).decode("ascii")
            parts.append(f'<figure><img alt="{html.escape(block.caption)}" src="data:image/png;base64,{data}">'
                         f"<figcaption>{_inline_html(block.caption)}</figcaption></figure>")
        elif isinstance(block, VerdictList):
            parts.append('<ul class="verdicts">' + "".join(_html_verdict(i) for i in block.items) + "</ul>")
        elif isinstance(block, Callout):
            verdicts = [i for i in block.items if isinstance(i, VerdictItem)]
            plain = [i for i in block.items if not isinstance(i, VerdictItem)]
            inner = "".join(f"<li>{_inline_html(i)}</li>" for i in plain)
            inner = f"<ul>{inner}</ul>" if inner else ""
            if verdicts:
                inner += '<ul class="verdicts">' + "".join(_html_verdict(i) for i in verdicts) + "</ul>"
            parts.append(f'<div class="callout"><h2>{_inline_html(block.title)}</h2>{inner}</div>')
        elif isinstance(block, Details):
            parts.append(f"<details><summary>{_inline_html(block.summary)}</summary>")
            _html_blocks(block.blocks, images, parts)
            parts.append("</details>")
        else:  # pragma: no cover
            raise ValueError(f"unknown report block {block!r}")


def render_html(document: ReportDocument, images: Mapping[str, bytes]) -> str:
    """The document as one self-contained HTML page: images embedded as base64 PNG, no script.

    Raises
    ------
    ValueError
        If an image block names a file that ``images`` does not hold.
    """
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             f"<title>{html.escape(document.title)}</title>", f"<style>{_STYLE}</style></head><body>",
             f"<h1>{_inline_html(document.title)}</h1>"]
    if document.intro:
        parts.append(f'<p class="intro">{_inline_html(document.intro)}</p>')
    sections = [b for b in document.blocks if isinstance(b, SectionBlock)]
    if len(sections) > 2:
        parts.append("<nav>" + "".join(f'<a href="#{s.anchor}">{_inline_html(s.title)}</a>' for s in sections)
                     + "</nav>")
    _html_blocks(document.blocks, images, parts)
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
