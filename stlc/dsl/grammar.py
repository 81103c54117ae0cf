"""Find the grammar file (packaged in the wheel, or the repository copy) and build the parser."""

from __future__ import annotations  # noqa: I001 (lark_import first)

from stlc.dsl import lark_import  # noqa: F401  (before lark: lark without `regex`)

import functools
from collections.abc import Callable
from importlib import resources
from pathlib import Path

from lark import Lark, Token


def grammar_text() -> str:
    # A wheel carries the grammar as stlc/_grammar/stl.lark; an editable install does not
    # see that path, so fall back to the repository's grammar/ folder.
    packaged = resources.files("stlc") / "_grammar" / "stl.lark"
    if packaged.is_file():
        return packaged.read_text(encoding="utf-8")
    return (Path(__file__).resolve().parents[2] / "grammar" / "stl.lark").read_text(encoding="utf-8")


# Comments are ignored by the grammar but kept for `stlc fmt`: the lexer hands each one to
# the innermost collector on this stack (parsing is synchronous, so a stack suffices).
comment_sinks: list[Callable[[Token], None]] = []


def _on_comment(tok: Token) -> None:
    if comment_sinks:
        comment_sinks[-1](tok)


# What the parser is built with besides the grammar (part of the cache key). The COMMENT
# callback is kept by reference (a module-level function), so the cached parser calls it too.
_OPTIONS = {"parser": "lalr", "propagate_positions": True, "maybe_placeholders": False}


@functools.lru_cache(maxsize=1)
def parser() -> Lark:
    from stlc.dsl import lexer_cache, parser_cache

    text = grammar_text()
    k = parser_cache.key(text, repr(sorted(_OPTIONS.items())) + " lexer_callbacks=COMMENT")
    built = parser_cache.load(k)
    if built is None:
        # Building the LALR tables takes 0.2-0.3 s; every later start loads them (stlc.dsl.parser_cache).
        built = Lark(text, lexer_callbacks={"COMMENT": _on_comment}, **_OPTIONS)
        parser_cache.store(k, built)
    lexer_cache.attach(built)  # the lexer's patterns compiled once, not at every start
    return built


# Plain words for the grammar's terminals, used in "expected ..." messages.
_NAMED = {
    "NAME": "a name",
    "NUMBER": "a number",
    "CMP": "a comparison (<, <=, >, >=)",
    "UNIT": "a unit (Hz, mHz, Hz/s, mHz/s, pu, MW, kW, s, ms)",
    "$END": "end of spec",
}


def describe_terminal(name: str) -> str:
    if name in _NAMED:
        return _NAMED[name]
    try:
        pattern = parser().get_terminal(name).pattern
    except KeyError:
        return name.lower()
    if pattern.type == "str":
        return f"'{pattern.value}'"
    return name.lower()
