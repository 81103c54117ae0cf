"""The compiled code of the methods `dataclasses` writes for stlc's classes, kept on disk.

Why: stlc's AST, core IR, options and outcomes are frozen dataclasses (about 70 of them on a
`stlc monitor`, 140 on a `stlc compile`). For each, `dataclasses` writes the source text of
`__init__`, `__repr__`, `__eq__`, `__hash__`, `__setattr__` and `__delattr__` and compiles it
with `exec`, at every start: 1-2.5 ms per class, of which compiling the text is most. The text
depends only on the class's fields, so its compiled code does too.

How: `dataclasses` calls `exec` by its global name; `install()` puts a function of ours there.
For a text that comes from one of stlc's modules (the globals it is executed in are an `stlc.*`
module's), the code object is looked up by the text itself in a table read from the user's
cache folder (stlc.diskcache), and compiled (as `exec` would: `"<string>"`, the flags of the
dataclasses module) and added to it on a miss; the table is written back at exit when it
grew. A hit is the very code `compile` would give for that text, so the classes and their
methods are the same with or without the cache (tests/test_methodcache.py). Every other text
(another package's dataclasses) is compiled and executed as before, never stored.

The table is keyed by the interpreter (version string, cache tag, marshal version, optimize
level): code objects are only valid for the Python that compiled them. A missing, corrupt or
foreign file means an empty table (every text compiled, as without the cache); an unwritable
folder means it is not kept. It holds the texts of every stlc class seen; past MAX_ENTRIES
(old stlc versions' fields) it is cut to those this process used.
"""

from __future__ import annotations

import builtins
import marshal
import sys
from types import CodeType
from typing import Any

from stlc import diskcache

MAX_ENTRIES = 4000
_flags = 0  # the future flags `exec` would inherit from the dataclasses module: none (install checks)
stats = {"hits": 0, "misses": 0}


def key() -> str:
    return repr((sys.version, sys.implementation.cache_tag, marshal.version, sys.flags.optimize, _flags))


table = diskcache.Table(f"methods-{sys.implementation.cache_tag}.marshal", key(), MAX_ENTRIES)


def install() -> None:
    """Route `dataclasses`' compiles of stlc's method texts through the table (once)."""
    import dataclasses

    if getattr(dataclasses, "exec", None) is _exec:
        return
    import __future__

    if any(isinstance(v, __future__._Feature) for v in vars(dataclasses).values()):
        return  # a dataclasses module with future imports compiles with flags we would not match
    dataclasses.exec = _exec  # type: ignore[attr-defined]


def _exec(source: Any, globals: dict[str, Any] | None = None, locals: dict[str, Any] | None = None, /) -> None:
    if isinstance(source, str):
        name = globals.get("__name__") if isinstance(globals, dict) else None
        ours = isinstance(name, str) and (name == "stlc" or name.startswith("stlc."))
        source = _code(source) if ours else compile(source, "<string>", "exec", _flags, True)
    builtins.exec(source, globals, locals)


def _code(source: str) -> CodeType:
    hit = table.get(source)
    if type(hit) is CodeType:
        stats["hits"] += 1
        return hit
    stats["misses"] += 1
    code: CodeType = compile(source, "<string>", "exec", _flags, True)
    table.put(source, code)
    return code
