"""A number as a file or a command line writes it: what `float` reads, less Python's own extensions.

`float` and `int` also take digit-group underscores ('1_0') and non-ASCII digits ('١٢'). pyarrow
and numpy refuse both, so a trace row reader that took them would accept a file only when it
happens to reach that reader (a small file, or one pyarrow refused for another reason); the spec
language, CSV day files and CLI options refuse them too, so one rule holds everywhere.
"""

from __future__ import annotations


def number(text: str) -> float:
    """The float a field holds; ValueError when it holds no number (surrounding blanks are fine)."""
    return float(plain(text))


def whole(text: str) -> int:
    """The integer a field holds; ValueError when it holds none."""
    return int(plain(text))


def plain(text: str) -> str:
    """`text` stripped; ValueError when it has a digit underscore or a non-ASCII character."""
    core = text.strip()
    if "_" in core or not core.isascii():
        raise ValueError(f"not a number: {text!r}")
    return core
