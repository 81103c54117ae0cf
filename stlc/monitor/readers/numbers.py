"""A number as a text trace file writes it: what `float` reads, less Python's own extensions.

`float` also takes digit-group underscores ('1_0') and non-ASCII digits ('١٢'); pyarrow and
numpy refuse both, so a row reader that took them would accept a file only when it happens to
reach that reader (a small file, or one pyarrow refused for another reason). Refused alike.
"""

from __future__ import annotations


def number(text: str) -> float:
    """The float a field holds; ValueError when it holds no number (surrounding blanks are fine)."""
    return float(_plain(text))


def whole(text: str) -> int:
    """The integer a field holds; ValueError when it holds none."""
    return int(_plain(text))


def _plain(text: str) -> str:
    core = text.strip()
    if "_" in core or not core.isascii():
        raise ValueError(f"not a number: {text!r}")
    return core
