"""The user's cache folder, and files in it that can make a start-up faster but never make it fail.

The folder is `$STLC_CACHE_DIR`, else `$XDG_CACHE_HOME/stlc`, else `~/.cache/stlc` (created
0700: what is in it is loaded as code, as `__pycache__` is); `STLC_CACHE_DIR=` (empty) turns
every cache off. A file is one header line (a magic word and the key its content depends on,
checked on read), a line with the CRC-32 and length of the payload, and the payload. It is
written to a temporary file in the same folder and renamed over its name (atomic on POSIX), so
a reader sees the old file or the whole new one. Reading it fails quietly (None: missing,
truncated, corrupt, another key's) and so does writing it (False: read-only home, no space, a
file where the folder should be): the caller rebuilds what it wanted, at the uncached cost.

stlc.dsl.parser_cache keeps lark's tables here; stlc.methodcache the dataclasses' generated
methods; stlc.dsl.lexer_cache the lexer's compiled patterns.
"""

from __future__ import annotations

import contextlib
import os
import zlib
from pathlib import Path

MAGIC = b"stlc-cache 1 "


def folder() -> Path | None:
    """Where the caches live; None when STLC_CACHE_DIR is set empty (no disk cache)."""
    given = os.environ.get("STLC_CACHE_DIR")
    if given is not None:
        return Path(given) if given else None
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "stlc"


def path_for(name: str) -> Path | None:
    where = folder()
    return None if where is None else where / name


def read(name: str, key: str) -> bytes | None:
    """The payload stored as `name` under `key`, or None if there is none that is whole."""
    path = path_for(name)
    if path is None:
        return None
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except OSError:
        return None
    head = MAGIC + key.encode("utf-8") + b"\n"
    if not data.startswith(head):
        return None  # not ours, or another key's (another Python, another version)
    check, sep, payload = data[len(head):].partition(b"\n")
    if not sep or check != _check(payload):
        return None  # truncated or damaged: the payload is not the one written
    return payload


def write(name: str, key: str, payload: bytes) -> bool:
    """Store `payload` as `name` under `key`; whether it could be (never raises)."""
    path = path_for(name)
    if path is None:
        return False
    tmp: str | None = None
    try:
        path.parent.mkdir(mode=0o700, parents=True, exist_ok=True)
        import tempfile  # only when writing (0.005-0.01 s to import)

        fd, tmp = tempfile.mkstemp(prefix=f".{name}-", suffix=".tmp", dir=path.parent)
        with os.fdopen(fd, "wb") as fh:
            fh.write(MAGIC + key.encode("utf-8") + b"\n" + _check(payload) + b"\n" + payload)
        os.replace(tmp, path)
        return True
    except Exception:  # noqa: BLE001 - unwritable, full, or a file where the folder should be
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        return False


def _check(payload: bytes) -> bytes:
    return b"%08x %d" % (zlib.crc32(payload), len(payload))
