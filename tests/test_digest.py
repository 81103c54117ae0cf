"""stlc.digest: hashlib's sha256, without loading OpenSSL."""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
from pathlib import Path

from stlc.digest import sha256_hex

ROOT = Path(__file__).resolve().parents[1]


def test_the_digest_is_hashlibs():
    for data in (b"", b"abc", b"requirement r: always |df| <= 0.5 Hz\n", os.urandom(1 << 16)):
        assert sha256_hex(data) == hashlib.sha256(data).hexdigest()


def test_it_loads_no_openssl():
    res = subprocess.run([sys.executable, "-c", "import sys; from stlc.digest import sha256_hex; sha256_hex(b'x'); "
                          "print(sorted(m for m in ('hashlib', '_hashlib') if m in sys.modules))"],
                         capture_output=True, text=True, cwd=ROOT, timeout=120, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "[]"
