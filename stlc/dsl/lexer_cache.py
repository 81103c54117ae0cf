"""The lexer's compiled patterns from the user's cache folder, so that a first parse compiles none.

Why: lark's contextual lexer matches, in each parser state, one alternation of the terminals
that state allows (`(?P<NAME>...)|(?P<NUMBER>...)|...`), compiled when the state is first met.
A spec meets 9-23 such states, and compiling their patterns is most of a first parse (0.02-0.04
s at every start; the tables themselves come from stlc.dsl.parser_cache). Python's `re` spends
that time in its pure-Python parser and code generator, whose result (a list of integers and
the group names) is then handed to the C engine, `_sre.compile`.

How: `attach(parser)` gives the contextual lexer's per-state lexers `PATTERNS` in place of the
`re` module. Its `compile` looks the pattern up in a table (stlc.diskcache.Table, keyed by the
Python and `_sre` versions; the pattern and flags are the entry's key) and hands the stored
code to `_sre.compile`; the C engine validates the code it is given, and the table's file is
checksummed. On a miss, the pattern is compiled by `re` as before and what `re` hands to the
engine is stored, after checking that it builds a pattern equal to re's (a pattern's equality
compares its code). Anything unexpected (another Python's `re` internals, an entry the engine
rejects) means `re.compile`, at the uncached cost: the cache can make a parse faster, never
different. tests/dsl/test_lexer_cache.py checks that every pattern of the grammar's lexers
comes out equal to re's.
"""

from __future__ import annotations

import re
import sys
from typing import Any

from stlc import diskcache

MAX_ENTRIES = 2000
_DEBUG = int(re.DEBUG)  # a plain int: `flags & re.DEBUG` is an enum operation in Python, per call
stats = {"hits": 0, "misses": 0}


def key() -> str:
    import _sre

    return repr((sys.version, getattr(_sre, "MAGIC", None), getattr(_sre, "CODESIZE", None)))


table = diskcache.Table(f"patterns-{sys.implementation.cache_tag}.marshal", key(), MAX_ENTRIES)


class _Patterns:
    """What lark's lexers use of the `re` module (compile, match, error), with compile cached."""

    error = re.error

    def __init__(self) -> None:
        # this process's patterns, as re's own memo (lark asks for the same terminal often)
        self._memo: dict[tuple[str, int], re.Pattern[Any]] = {}

    def compile(self, pattern: Any, flags: int = 0) -> re.Pattern[Any]:
        k = (pattern, flags)
        found = self._memo.get(k)
        if found is None:
            if type(pattern) is not str or type(flags) is not int or flags & _DEBUG:
                return re.compile(pattern, flags)
            found = self._memo[k] = self._build(pattern, flags)
        return found

    def _build(self, pattern: str, flags: int) -> re.Pattern[Any]:
        k = (pattern, flags)
        entry = table.get(k)
        if type(entry) is tuple:
            try:
                import _sre

                built: re.Pattern[Any] = _sre.compile(pattern, *entry)
                stats["hits"] += 1
                return built
            except Exception:  # noqa: BLE001 - not code this engine takes: compile it as re does
                pass
        stats["misses"] += 1
        compiled = re.compile(pattern, flags)
        entry = _engine_args(pattern, flags, compiled)
        if entry is not None:
            table.put(k, entry)
        return compiled

    def match(self, pattern: Any, string: Any, flags: int = 0) -> re.Match[Any] | None:
        return self.compile(pattern, flags).match(string)

    def __getattr__(self, name: str) -> Any:
        return getattr(re, name)


PATTERNS = _Patterns()


def _engine_args(pattern: str, flags: int, compiled: re.Pattern[Any]) -> tuple[Any, ...] | None:
    """What re's compiler hands `_sre.compile` for `pattern` (as re/_compiler.py's `compile`
    does), or None when this Python's `re` is not laid out so or the result differs from re's."""
    try:
        import _sre
        from re import _compiler, _parser  # type: ignore[attr-defined]

        p = _parser.parse(pattern, flags)
        code = _compiler._code(p, flags)
        groupindex = dict(p.state.groupdict)
        indexgroup: list[str | None] = [None] * p.state.groups
        for name, i in groupindex.items():
            indexgroup[i] = name
        # plain ints: the opcodes are an int subclass, which marshal does not write
        entry = (int(flags | p.state.flags), [int(c) for c in code], p.state.groups - 1, groupindex, tuple(indexgroup))
        if _sre.compile(pattern, *entry) != compiled:
            return None
        return entry
    except Exception:  # noqa: BLE001 - another Python's internals: no entry, re.compile serves
        return None


def attach(parser: Any) -> int:
    """Give the contextual lexer of lark parser `parser` PATTERNS for `re`; the lexers changed
    (0 when the parser is not laid out as expected, which leaves it on `re`)."""
    lexer = getattr(getattr(parser, "parser", None), "lexer", None)
    states = getattr(lexer, "lexers", None)
    if not isinstance(states, dict):
        return 0
    changed = 0
    for basic in {id(b): b for b in [*states.values(), getattr(lexer, "root_lexer", None)]}.values():
        if getattr(basic, "re", None) is re and getattr(basic, "_scanner", None) is None:
            basic.re = PATTERNS
            changed += 1
    return changed
