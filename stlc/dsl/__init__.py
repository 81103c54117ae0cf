"""The spec language: parse text to a surface AST, print it back, lower it to the core IR.

`parse_spec` (stlc.dsl.parse, with lark) is imported at its first use: importing the package
loads no lark, so that a spec read back from stlc.dsl.ast_cache costs none.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

from stlc.dsl.ast import SpecFile
from stlc.dsl.lower import LowerOptions, lower_checked, lower_collect, lower_spec
from stlc.dsl.printer import format_spec
from stlc.errors import SpecError
from stlc.logic import CoreSpec
from stlc.source import Diagnostic, Severity, Source, Span

if TYPE_CHECKING:
    from stlc.dsl.parse import parse_spec


def __getattr__(name: str) -> Any:
    if name == "parse_spec":  # the parser and lark, when first asked for
        from stlc.dsl.parse import parse_spec

        return parse_spec
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def read_spec_text(path: str | Path) -> str:
    """A spec file's text; bytes that are not UTF-8 are a SpecError at their line and column."""
    return decode_spec(Path(path).read_bytes(), path)


def decode_spec(data: bytes, path: str | Path) -> str:
    """A spec file's bytes as text (read once by the caller, who may hash them too)."""
    if data.startswith(b"\xef\xbb\xbf"):  # a byte-order mark (Windows editors): not part of the text
        data = data[3:]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        # Point at the bad byte: decode what precedes it to find its line and column.
        before = data[: exc.start].decode("utf-8")
        line, col = Source(before).position(len(before))
        shown = Source(data.decode("utf-8", errors="replace"), str(path))
        msg = f"byte 0x{data[exc.start]:02x} is not UTF-8 text; save the spec as UTF-8"
        diag = Diagnostic(Severity.ERROR, "E001", msg, Span(line, col, line, col + 1), str(path))
        raise SpecError([diag], shown) from None


def read_spec(path: str | Path) -> tuple[Source, SpecFile]:
    """Read and parse a spec file; SpecError carries the source for caret rendering."""
    from stlc.dsl.parse import parse_spec

    text = read_spec_text(path)
    src = Source(text, str(path))
    try:
        return src, parse_spec(text, path=str(path))
    except SpecError as exc:
        raise SpecError(exc.diagnostics, src) from None


def lower_text(text: str, *, ts: float, path: str = "<string>", params: Mapping[str, str | float] | None = None,
               signal_units: Mapping[str, str] | None = None) -> CoreSpec:
    """Parse and lower spec text in one step."""
    from stlc.dsl.parse import parse_spec

    src = Source(text, path)
    try:
        spec = parse_spec(text, path=path)
    except SpecError as exc:
        raise SpecError(exc.diagnostics, src) from None
    return lower_spec(spec, ts=ts, params=params, signal_units=signal_units, source=src)


def load_spec(path: str | Path, *, ts: float, params: Mapping[str, str | float] | None = None,
              signal_units: Mapping[str, str] | None = None) -> CoreSpec:
    """Read, parse and lower a spec file for sample time `ts`."""
    src, _ = read_spec(path)
    return lower_text(src.text, ts=ts, path=str(path), params=params, signal_units=signal_units)


__all__ = ["LowerOptions", "SpecFile", "decode_spec", "format_spec", "load_spec", "lower_checked", "lower_collect",
           "lower_spec", "lower_text", "parse_spec", "read_spec", "read_spec_text"]
