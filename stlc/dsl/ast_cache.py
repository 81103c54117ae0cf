"""Specs parsed before, read back from the cache folder: a start that parses a spec it has seen
needs neither lark nor the parser's tables (`parse_spec`, for stlc.pipeline's inputs).

Why: a `stlc monitor` or `stlc compile` of a spec parsed before spent 0.05-0.1 s (idle) on
importing lark, loading the parser (stlc.dsl.parser_cache) and running it, to rebuild the same
tree. Here the tree a successful `stlc.dsl.parse.parse_spec` returned is kept, pickled, in a
`stlc.diskcache.Table` (the user's cache folder; `STLC_CACHE_DIR=` turns it off), one entry per
spec *text* (the entry's key is the text itself, not a digest of it).

When an entry is used, and why that is the parse's own result:

* the table's key (checked against its file's header) is a digest of everything a parse's
  result depends on besides the text: the source of every module of stlc.dsl (the builder, the
  AST's classes, the grammar's loader, the parser's caches) and of stlc.source, stlc.errors and
  stlc.diskcache (every module a parse runs: tests/dsl/test_ast_cache.py follows the imports),
  the grammar file, lark's package `__init__` (its version), the Python version and this
  file's FORMAT. A change to any of them is another key, so another file: an entry from older
  code is never read;
* the path is not part of the tree: `SpecFile.path` is set from the caller's, as the parser sets it;
* only successful parses are stored: a spec with a syntax error is parsed every time, so its
  diagnostics are the parser's;
* a missing, truncated, damaged or foreign file, or an entry that does not unpickle into
  stlc.dsl.ast's nodes (the unpickler resolves no other names), means "parse it", never an error.

The parser's recursion guard is part of what a parse depends on too: a tree deeper than
stlc.dsl.parse_errors.MAX_NESTING is refused whatever the cache holds (it is never stored), and
a tree within it parses under the default recursion limit.
"""

from __future__ import annotations

import functools
import io
import os
import pickle
import sys

from stlc import diskcache
from stlc.digest import sha256
from stlc.dsl import ast

FORMAT = 1
MAX_ENTRIES = 64  # spec texts; past it the table keeps those the last process used (diskcache.Table)
MAX_TEXT = 256 * 1024  # characters: a longer spec is parsed every time (its tree would bloat every start's read)
_ALLOWED = ("stlc.dsl.ast", "stlc.source")  # the modules whose classes an entry may name
stats = {"hits": 0, "misses": 0, "stored": 0}


def sources() -> list[str]:
    """The files a parse's result depends on (besides lark), in a fixed order."""
    dsl = os.path.dirname(os.path.abspath(__file__))
    stlc_dir = os.path.dirname(dsl)
    files = [os.path.join(dsl, n) for n in sorted(os.listdir(dsl)) if n.endswith(".py")]
    files += [os.path.join(stlc_dir, n) for n in ("source.py", "errors.py", "diskcache.py")]
    packaged = os.path.join(stlc_dir, "_grammar", "stl.lark")  # the order of stlc.dsl.grammar.grammar_text
    files.append(packaged if os.path.isfile(packaged) else os.path.join(os.path.dirname(stlc_dir), "grammar", "stl.lark"))
    return files


def _lark_init() -> str | None:
    if "lark" in sys.modules:
        return getattr(sys.modules["lark"], "__file__", None)
    from importlib.machinery import PathFinder

    spec = PathFinder.find_spec("lark")  # finds the package without importing it
    return spec.origin if spec is not None else None


@functools.lru_cache(maxsize=1)
def key() -> str | None:
    """The digest of what a parse depends on besides its text; None if a file cannot be read."""
    h = sha256()  # stlc.digest: without loading OpenSSL
    h.update(repr((FORMAT, sys.version, pickle.HIGHEST_PROTOCOL)).encode())
    lark_init = _lark_init()
    if lark_init is None:
        return None
    try:
        for f in [*sources(), lark_init]:
            with open(f, "rb") as fh:
                data = fh.read()
            h.update(b"%s\0%d\0" % (os.path.basename(f).encode(), len(data)))
            h.update(data)
    except OSError:
        return None
    return str(h.hexdigest())


@functools.lru_cache(maxsize=1)
def _table() -> diskcache.Table | None:
    k = key()
    if k is None or diskcache.folder() is None:
        return None
    return diskcache.Table(f"ast-{FORMAT}-{k[:16]}.marshal", k, MAX_ENTRIES)


class _Unpickler(pickle.Unpickler):
    """Resolves the AST's classes only: an entry naming anything else is refused."""

    def find_class(self, module: str, name: str) -> type:
        if module in _ALLOWED:
            found = getattr(sys.modules[module], name, None)
            if isinstance(found, type) and found.__module__ == module:
                return found
        raise pickle.UnpicklingError(f"{module}.{name} is not an AST class")


def load(text: str, path: str = "<string>") -> ast.SpecFile | None:
    """The tree stored for `text` (its path `path`), or None when there is none that is whole."""
    table = _table()
    payload = table.get(text) if table is not None else None
    if type(payload) is not bytes:
        return None
    try:
        statements, comments = _Unpickler(io.BytesIO(payload)).load()
    except Exception:  # noqa: BLE001 - damaged or foreign: parse it
        return None
    if (type(statements) is not tuple or type(comments) is not tuple
            or not all(isinstance(c, ast.Comment) for c in comments)):
        return None
    return ast.SpecFile(statements, path, comments)


def store(text: str, tree: ast.SpecFile) -> bool:
    """Keep a successful parse of `text` (written at exit); whether it was taken."""
    table = _table()
    if table is None or len(text) > MAX_TEXT or stats["stored"] >= MAX_ENTRIES:
        return False  # (a test run parses thousands of texts: a process keeps at most MAX_ENTRIES)
    try:
        payload = pickle.dumps((tree.statements, tree.comments), protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:  # noqa: BLE001 - a tree too deep for the pickler: not kept
        return False
    table.put(text, payload)
    stats["stored"] += 1
    return True


def parse_spec(text: str, *, path: str = "<string>") -> ast.SpecFile:
    """stlc.dsl.parse.parse_spec(text, path=path), from the cache when this text parsed before."""
    tree = load(text, path)
    if tree is not None:
        stats["hits"] += 1
        return tree
    stats["misses"] += 1
    from stlc.dsl.parse import parse_spec as parse

    tree = parse(text, path=path)
    store(text, tree)
    return tree
