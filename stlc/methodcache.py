"""The compiled code of the methods `dataclasses` writes for stlc's classes, kept on disk.

Why: stlc's AST, core IR, options and outcomes are frozen dataclasses (about 70 of them on a
`stlc monitor`, 140 on a `stlc compile`). For each, `dataclasses` writes the source text of
`__init__`, `__repr__`, `__eq__`, `__hash__`, `__setattr__` and `__delattr__` and compiles it
with `exec`, at every start: 1-2.5 ms per class, of which compiling the text is most. The text
depends only on the class's fields, so its compiled code does too.

How: `dataclasses` calls `exec` by its global name; `install()` puts a function of ours there.
For a text that comes from one of stlc's modules (the globals it is executed in are an `stlc.*`
module's), the code object is looked up by the text itself in that module's part of a table
read from the user's cache folder (stlc.diskcache.Table; a start unpacks only the parts of the
modules it imports), and compiled (as `exec` would: `"<string>"`, the flags of the dataclasses
module) on a miss; the parts with misses are written back at exit. A hit is the very code
`compile` gives for that text, so the classes and their methods are the same with or without
the cache (tests/test_methodcache.py). Every other text (another package's dataclasses) is
compiled and executed as before, never stored.

The table is keyed by the interpreter (version string, cache tag, marshal version, optimize
level): code objects are only valid for the Python that compiled them. A missing, corrupt or
foreign file means an empty table (every text compiled, as without the cache); an unwritable
folder means it is not kept. A module's part holds the texts of its classes as last imported.
"""

from __future__ import annotations

import builtins
import marshal
import sys
from types import CodeType
from typing import Any

from stlc import diskcache

MAX_ENTRIES = 1000  # modules
_flags = 0  # the future flags `exec` would inherit from the dataclasses module: none (install checks)
stats = {"hits": 0, "misses": 0}


def key() -> str:
    return repr((sys.version, sys.implementation.cache_tag, marshal.version, sys.flags.optimize, _flags))


# The table's layout, in its file's name: one layout never reads (nor keeps, nor rewrites) the
# entries of another. Layout 1 (stlc before the split by module) kept {text: code} for every
# module at the top level, which layout 2 would have loaded at every start and written back at
# every exit (712 stale code objects: 13 ms of CPU per start, against 0.1 ms for the 66 modules,
# on this project's own development machine).
LAYOUT = 2
# module name -> the marshalled {text: code} of its classes: a start reads the modules it imports
table = diskcache.Table(f"methods-{LAYOUT}-{sys.implementation.cache_tag}.marshal", key(), MAX_ENTRIES,
                        autosave=False)
_modules: dict[str, dict[str, CodeType]] = {}
_changed: set[str] = set()
_used: dict[str, set[str]] = {}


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
        if isinstance(name, str) and (name == "stlc" or name.startswith("stlc.")):
            source = _code(source, name)
        else:
            source = compile(source, "<string>", "exec", _flags, True)
    builtins.exec(source, globals, locals)


def _code(source: str, module: str) -> CodeType:
    codes = _modules.get(module)
    if codes is None:
        codes = _modules[module] = _unpack(table.get(module))
    _used.setdefault(module, set()).add(source)
    hit = codes.get(source)
    if type(hit) is CodeType:
        stats["hits"] += 1
        return hit
    stats["misses"] += 1
    code: CodeType = compile(source, "<string>", "exec", _flags, True)
    codes[source] = code
    if not _changed:
        import atexit

        atexit.register(save)
    _changed.add(module)
    return code


def _unpack(blob: object) -> dict[str, CodeType]:
    if type(blob) is not bytes:
        return {}
    try:
        codes = marshal.loads(blob)
    except Exception:  # noqa: BLE001 - a blob marshal cannot read: compile that module's texts
        return {}
    return codes if type(codes) is dict else {}


def save() -> bool:
    """Write the modules whose classes needed compiling back to the table (at exit)."""
    for module in sorted(_changed):
        # only this process's texts: a module's classes are made when it is imported, so what
        # it did not ask for are the fields of an older version of it
        used = _used.get(module, set())
        table.put(module, marshal.dumps({t: c for t, c in _modules[module].items() if t in used}))
    return table.save()
