"""The sha256 of a spec's or a plant's bytes (recorded in outputs), without loading OpenSSL.

`hashlib` loads OpenSSL's libcrypto through `_hashlib` (5-10 ms of a start) even for a digest
CPython implements itself; `_sha256` (`_sha2` from Python 3.12) is that implementation, the
same digest. Where neither exists, hashlib's.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def _constructor() -> Callable[[bytes], Any]:
    try:
        from _sha256 import sha256  # Python 3.11
    except ImportError:
        try:
            from _sha2 import sha256  # Python 3.12+
        except ImportError:
            from hashlib import sha256
    found: Callable[[bytes], Any] = sha256
    return found


_sha256 = _constructor()


def sha256_hex(data: bytes) -> str:
    """hashlib.sha256(data).hexdigest()."""
    return str(_sha256(data).hexdigest())


def sha256() -> Any:
    """An empty sha256 to `update` piece by piece (hashlib.sha256())."""
    return _sha256(b"")
