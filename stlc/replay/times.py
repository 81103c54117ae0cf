"""Clock times of an operating day: ``HH:MM``, ``HH:MM:SS`` or a number of minutes, to minutes.

A day file and its CSVs write times either way; everything inside a replay is in minutes from
the day's midnight (floats), and tables print them back as ``HH:MM``.
"""

from __future__ import annotations

import math
import re

from stlc.numtext import number

_CLOCK = re.compile(r"^([0-9]{1,3}):([0-5][0-9])(?::([0-5][0-9](?:\.[0-9]+)?))?$")


def parse_time(text: str) -> float | None:
    """Minutes from midnight, or None when `text` is neither a clock time nor a finite number.

    ``"07:30"`` -> 450.0, ``"07:30:30"`` -> 450.5, ``"450"`` -> 450.0; hours past 23 are allowed
    (``"24:00"`` ends a day).
    """
    s = text.strip()
    m = _CLOCK.match(s)
    if m:
        return int(m.group(1)) * 60.0 + int(m.group(2)) + (float(m.group(3)) / 60.0 if m.group(3) else 0.0)
    try:
        x = number(s)
    except ValueError:
        return None
    return x if math.isfinite(x) else None


def clock(minutes: float) -> str:
    """``HH:MM`` (``HH:MM:SS`` when the time is not a whole minute)."""
    total = round(minutes * 60.0)
    h, rest = divmod(total, 3600)
    m, s = divmod(rest, 60)
    return f"{h:02d}:{m:02d}" if s == 0 else f"{h:02d}:{m:02d}:{s:02d}"
