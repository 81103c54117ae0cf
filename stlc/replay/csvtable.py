"""A small CSV reader that remembers where each value came from, for file:line:col errors.

`read_csv(text, path)` gives the header and the data rows, each cell with its line and column,
skipping blank lines and ``#`` comment lines (a generated file says how it was made at its top).
Values are numbers, clock times and ``true``/``false``; quoting is accepted but never needed.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass

from stlc.replay.errors import ReplayError


@dataclass(frozen=True)
class Cell:
    text: str
    line: int
    col: int  # 1-based column of the cell's first character


@dataclass(frozen=True)
class CsvTable:
    path: str
    source: str  # the whole text, for caret excerpts
    header: tuple[Cell, ...]
    rows: tuple[tuple[Cell, ...], ...]

    def line_text(self, line: int) -> str:
        lines = self.source.splitlines()
        return lines[line - 1] if 1 <= line <= len(lines) else ""

    def error(self, cell: Cell, message: str) -> ReplayError:
        return ReplayError(message, path=self.path, line=cell.line, col=cell.col, text=self.line_text(cell.line))


def _columns(raw: str, n: int) -> list[int]:
    """1-based start column of each of the n fields of an unquoted line (1 for all when quoted)."""
    if '"' in raw:
        return [1] * n
    cols, at = [], 1
    for part in raw.split(",")[:n]:
        lead = len(part) - len(part.lstrip())
        cols.append(at + lead)
        at += len(part) + 1
    return cols + [1] * (n - len(cols))


def read_csv(text: str, path: str) -> CsvTable:
    """The header and rows of a CSV text; ReplayError (with a caret) for a row of the wrong width."""
    if text.startswith("\ufeff"):
        text = text[1:]
    lines = text.splitlines()
    header: tuple[Cell, ...] | None = None
    rows: list[tuple[Cell, ...]] = []
    for lineno, raw in enumerate(lines, start=1):
        if not raw.strip() or raw.lstrip().startswith("#"):
            continue
        try:
            fields = next(csv.reader(io.StringIO(raw)))
        except (csv.Error, StopIteration) as exc:
            raise ReplayError(f"malformed CSV line: {exc}", path=path, line=lineno, col=1, text=raw) from None
        cols = _columns(raw, len(fields))
        cells = tuple(Cell(f.strip(), lineno, c) for f, c in zip(fields, cols))
        if header is None:
            header = cells
            continue
        if len(cells) != len(header):
            at = cells[min(len(cells), len(header)) - 1] if cells else Cell("", lineno, 1)
            col = at.col + len(at.text) if len(cells) < len(header) else cells[len(header)].col
            raise ReplayError(f"expected {len(header)} values (the header has {len(header)} columns), got {len(cells)}",
                              path=path, line=lineno, col=col, text=raw)
        rows.append(cells)
    if header is None:
        raise ReplayError("the file is empty (expected a header line and rows)", path=path)
    return CsvTable(path, text, header, tuple(rows))
