"""The LALR parser's tables on disk, so that a start-up loads them instead of building them.

lark takes 0.2-0.3 s to analyse the grammar and about 0.02 s to load the result. Its own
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

from __future__ import annotations

import contextlib
import hashlib
import os
import sys
from pathlib import Path

from lark import Lark
from lark import __version__ as LARK_VERSION

from stlc.diskcache import folder

MAGIC = b"stlc-parser-cache 1 "


def key(grammar: str, options: str) -> str:
    """What the tables depend on: the grammar, the options, lark's and Python's versions."""
    text = "\0".join((grammar, options, LARK_VERSION, "{}.{}".format(*sys.version_info[:2])))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def path_for(k: str) -> Path | None:
    where = folder()
    return None if where is None else where / f"parser-{k[:40]}.lark.pickle"


def load(k: str) -> Lark | None:
    """The parser stored under key `k`, or None if there is none that can be read."""
    path = path_for(k)
    if path is None:
        return None
    try:
        with open(path, "rb") as fh:
            if fh.readline() != MAGIC + k.encode("ascii") + b"\n":
                return None  # another key's file under a colliding prefix, or not ours
            return Lark.load(fh)
    except Exception:  # noqa: BLE001 - missing, unreadable, truncated, corrupt: all mean "build it"
        return None


def store(k: str, parser: Lark) -> Path | None:
    """Keep `parser` under key `k`; the path written, or None when it could not be (never raises)."""
    path = path_for(k)
    if path is None:
        return None
    tmp: str | None = None
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        import tempfile  # only on a miss

        fd, tmp = tempfile.mkstemp(prefix=".parser-", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            fh.write(MAGIC + k.encode("ascii") + b"\n")
            parser.save(fh)
        os.replace(tmp, path)  # a reader sees the old file or the whole new one
        return path
    except Exception:  # noqa: BLE001 - unwritable, full, or a file where the folder should be
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        return None
