"""Import lark without the optional `regex` package, once, before any other module imports it.

lark imports `regex` whenever it is installed, only to offer `Lark(regex=True)`, which stlc does
not use; that import costs 15-20 ms at every start (regex compiles its own tables). Hiding it
while lark's modules load leaves lark on the standard `re`, as on a machine without `regex`.
A process that imported `regex` (or lark) before keeps it as it is, and `regex` stays
importable afterwards for anyone else.
"""

from __future__ import annotations

import sys

if "lark" not in sys.modules and "regex" not in sys.modules:
    sys.modules["regex"] = None  # type: ignore[assignment]  # `import regex` raises ImportError
    try:
        import lark  # noqa: F401
    finally:
        if sys.modules.get("regex", 0) is None:
            del sys.modules["regex"]
