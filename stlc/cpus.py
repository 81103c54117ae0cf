"""The CPUs this process may run on: its affinity mask where the system has one (a container or
`taskset` may give it fewer than the machine has), else the machine's count."""

from __future__ import annotations

import os


def cpus() -> int:
    """At least 1."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # not on Linux
        return os.cpu_count() or 1
