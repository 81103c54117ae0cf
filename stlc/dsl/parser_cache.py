"""The LALR parser's tables on disk, so that a start-up loads them instead of building them.

lark takes 0.2-0.3 s to analyse the grammar (and Lark.load 0.03-0.07 s to rebuild the parser from
its saved form; what is kept here is the parser's objects themselves: see `_graph`). Its own
`cache=True` keeps that result in the system's temp folder under a predictable name, written in
place and unpickled from there: another user of the machine could plant the file, and a reader
racing a writer sees half a file. This cache is the user's own instead:

* in the user's cache folder (stlc.diskcache.folder: `$STLC_CACHE_DIR`, else
  `$XDG_CACHE_HOME/stlc`, else `~/.cache/stlc`, created 0700); `STLC_CACHE_DIR=` (empty) turns it off;
* one file per key: the sha256 of the grammar's text, the options the parser is built with, and
  the lark and Python versions; the key is also the file's first line, checked on load;
* written to a temporary file in the same folder and renamed over the name (atomic on POSIX);
* any failure to read it (missing, corrupt, truncated, from another version) means "build the
  parser", and any failure to write it (read-only home, no space) means "do not keep it": the
  cache can make a start-up faster, never make it fail.
"""

from __future__ import annotations  # noqa: I001 (lark_import first)

from stlc.dsl import lark_import  # noqa: F401  (before lark: lark without `regex`)

import contextlib
import hashlib
import os
import pickle
import sys
from pathlib import Path
from types import FunctionType, ModuleType
from typing import Any

from lark import Lark
from lark import __version__ as LARK_VERSION

from stlc.diskcache import folder

MAGIC = b"stlc-parser-cache 2 "  # 2: the loaded parser's objects, pickled (see _graph)


def key(grammar: str, options: str) -> str:
    """What the tables depend on: the grammar, the options, lark's and Python's versions."""
    text = "\0".join((grammar, options, LARK_VERSION, "{}.{}".format(*sys.version_info[:2])))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def path_for(k: str) -> Path | None:
    where = folder()
    return None if where is None else where / f"parser-{k[:40]}.graph.pickle"


def load(k: str) -> Lark | None:
    """The parser stored under key `k`, or None if there is none that can be read."""
    path = path_for(k)
    if path is None:
        return None
    try:
        with open(path, "rb") as fh:
            if fh.readline() != MAGIC + k.encode("ascii") + b"\n":
                return None  # another key's file under a colliding prefix, or not ours
            parser = pickle.Unpickler(fh).load()
    except Exception:  # noqa: BLE001 - missing, unreadable, truncated, corrupt: all mean "build it"
        return None
    return parser if isinstance(parser, Lark) else None


def store(k: str, parser: Lark) -> Path | None:
    """Keep `parser` under key `k`; the path written, or None when it could not be (never raises)."""
    path = path_for(k)
    if path is None:
        return None
    tmp: str | None = None
    try:
        graph = _graph(parser)
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        import tempfile  # only on a miss

        fd, tmp = tempfile.mkstemp(prefix=".parser-", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            fh.write(MAGIC + k.encode("ascii") + b"\n" + graph)
        os.replace(tmp, path)  # a reader sees the old file or the whole new one
        return path
    except Exception:  # noqa: BLE001 - unwritable, full, or a file where the folder should be
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        return None


# Why not lark's own save/load: Lark.load rebuilds the parser from a serialised form (the
# tables' dicts from lists, a lexer per parser state, every terminal sorted and checked), 0.05-0.07
# s of every start; unpickling the loaded parser's objects is a few milliseconds. What is stored
# is the parser exactly as Lark.load returns it (`parser` is saved and loaded through lark first),
# so a start has the same objects either way. Two kinds of object must stay *themselves* rather
# than copies: modules (the lexers hold `re`), and the objects lark keeps at module level and
# tests by identity (the parse table's actions: `action is Shift`). Both are stored by name and
# looked up again on load (`_global`); pickle's memo makes each one lookup per file.
# tests/dsl/test_parser_cache.py checks that the stored parser parses and fails as lark's does.


def _graph(parser: Lark) -> bytes:
    import io

    saved = io.BytesIO()
    parser.save(saved)
    saved.seek(0)
    as_loaded = Lark.load(saved)
    names = _module_level_objects()

    class _Pickler(pickle.Pickler):
        def reducer_override(self, obj: object) -> Any:
            if isinstance(obj, ModuleType):
                return _module, (obj.__name__,)
            where = names.get(id(obj))
            if where is not None and not isinstance(obj, (type, FunctionType)):
                return _global, where
            return NotImplemented

    out = io.BytesIO()
    _Pickler(out, protocol=pickle.HIGHEST_PROTOCOL).dump(as_loaded)
    return out.getvalue()


def _module_level_objects() -> dict[int, tuple[str, str]]:
    """id -> (module, name) of what lark's modules hold at module level (bar plain values)."""
    names: dict[int, tuple[str, str]] = {}
    for modname, module in list(sys.modules.items()):
        if module is None or not (modname == "lark" or modname.startswith("lark.")):
            continue
        for attr, value in list(vars(module).items()):
            if not isinstance(value, (int, float, str, bytes, type(None))):
                names.setdefault(id(value), (modname, attr))
    return names


def _module(name: str) -> ModuleType:
    import importlib

    return importlib.import_module(name)


def _global(module: str, name: str) -> object:
    return getattr(_module(module), name)
