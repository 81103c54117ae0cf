"""The user's cache folder, and files in it that can make a start-up faster but never make it fail.

The folder is `$STLC_CACHE_DIR`, else `$XDG_CACHE_HOME/stlc`, else `~/.cache/stlc` (created
0700: what is in it is loaded as code, as `__pycache__` is); `STLC_CACHE_DIR=` (empty) turns
every cache off. A file is one header line (a magic word and the key its content depends on,
checked on read), a line with the CRC-32 and length of the payload, and the payload. It is
written to a temporary file in the same folder and renamed over its name (atomic on POSIX), so
a reader sees the old file or the whole new one. Reading it fails quietly (None: missing,
truncated, corrupt, another key's) and so does writing it (False: read-only home, no space, a
file where the folder should be): the caller rebuilds what it wanted, at the uncached cost.

stlc.dsl.parser_cache keeps lark's tables here; `Table` (a dict in one marshal file) holds the
dataclasses' generated methods for stlc.methodcache and the lexer's compiled patterns for
stlc.dsl.lexer_cache.
"""

from __future__ import annotations

import contextlib
import marshal
import os
import zlib
from pathlib import Path
from typing import Any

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
    return read_at(path_for(name), key)


def read_at(path: Path | None, key: str) -> bytes | None:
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
    return write_at(path_for(name), key, payload)


def write_at(path: Path | None, key: str, payload: bytes) -> bool:
    if path is None:
        return False
    name = path.name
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


class Table:
    """A dict (of what marshal can write: str, int, tuples, code) in one file of the cache folder.

    Read on the first `get`; what `put` adds is written back at exit (by `save`; with
    autosave=False the owner calls it), merged with what another process wrote meanwhile. Past
    `max_entries` (entries of old versions that nobody asks for any more) it is cut to those this
    process used. An unreadable file is an empty table.
    """

    def __init__(self, name: str, key: str, max_entries: int, autosave: bool = True) -> None:
        self.name, self.key, self.max_entries, self.autosave = name, key, max_entries, autosave
        # the file is the one of the folder in force when the table is made: a save at exit
        # writes back where it read, whatever STLC_CACHE_DIR says by then (a test's tmp folder)
        self.path = path_for(name)
        self._entries: dict[Any, Any] | None = None
        self._used: set[Any] = set()
        self._pending = False

    def get(self, k: Any) -> Any:
        if self._entries is None:
            self._entries = self._read()
        self._used.add(k)
        return self._entries.get(k)

    def put(self, k: Any, value: Any) -> None:
        if self._entries is None:
            self._entries = self._read()
        self._used.add(k)
        self._entries[k] = value
        if self.autosave and not self._pending:
            self._pending = True
            import atexit

            atexit.register(self.save)

    def _read(self) -> dict[Any, Any]:
        payload = read_at(self.path, self.key)
        if payload is None:
            return {}
        try:
            table = marshal.loads(payload)
        except Exception:  # noqa: BLE001 - a payload marshal cannot read: start empty
            return {}
        return table if type(table) is dict else {}

    def save(self) -> bool:
        """Write the table back; whether it could be (never raises)."""
        if self._entries is None:
            return False
        merged = {**self._read(), **self._entries}
        if len(merged) > self.max_entries:
            merged = {k: v for k, v in merged.items() if k in self._used}
        try:
            payload = marshal.dumps(merged)
        except Exception:  # noqa: BLE001 - a value marshal cannot write: keep nothing rather than fail
            return False
        return write_at(self.path, self.key, payload)
