"""The rich report of `stlc compile`: model, solver, cost, on/off strips, robustness."""

from __future__ import annotations

import math

from rich.console import Group
from rich.table import Table
from rich.text import Text

from stlc.schedule import Schedule

STRIP_WIDTH = 40


def strip(seq: list[int], width: int = STRIP_WIDTH) -> str:
    """One character per group of steps: '█' all on, '▒' partly on, '·' off."""
    if not seq:
        return ""
    per = max(1, math.ceil(len(seq) / width))
    chars = []
    for a in range(0, len(seq), per):
        part = seq[a : a + per]
        on = sum(part)
        chars.append("█" if on == len(part) else ("▒" if on else "·"))
    return "".join(chars)


def _fmt(x: float | None, digits: int = 6) -> str:
    if x is None:
        return "-"
    if math.isinf(x):
        return "+inf" if x > 0 else "-inf"
    return f"{x:.{digits}g}"


def render(s: Schedule, *, nadir_signal: str = "df") -> Group:
    head = Table(show_header=False, box=None, pad_edge=False)
    head.add_column(style="bold")
    head.add_column()
    head.add_row("spec", f"{s.spec.get('path')}" + (f"  (params {s.spec['params']})" if s.spec.get("params") else ""))
    head.add_row("plant", f"{s.plant.get('path')}" + (f"  (overrides {s.plant['overrides']})" if s.plant.get("overrides") else ""))
    m = s.model
    head.add_row("model", f"{m['variables']} variables ({m['binaries']} binary), {m['constraints']} constraints, {m.get('nonzeros', 0)} nonzeros")
    sv = s.solver
    gap = sv.get("gap")
    head.add_row("solver", f"{sv['name']}: {s.status}, build {sv.get('build_s', 0):.2f} s, solve {sv['time_s']:.2f} s"
                 + ("" if gap is None else f", gap {100 * gap:.2f}%"))
    head.add_row("objective", f"{_fmt(s.objective)}  (effort {s.effort} steps, {s.startups} start-ups)"
                 + ("  [maximised robustness]" if s.mode == "max-robustness" else ""))
    if nadir_signal in s.signals and s.signals[nadir_signal]:
        sig = s.signals[nadir_signal]
        k = min(range(len(sig)), key=sig.__getitem__)
        head.add_row("nadir", f"{nadir_signal} = {sig[k]:.4f} at t = {k * s.ts:g} s")

    strips = Table(title=f"schedule (0 .. {s.horizon:g} s, ts = {s.ts:g} s)", title_justify="left")
    strips.add_column("input")
    strips.add_column("on")
    strips.add_column("intervals [s]")
    per = max(1, math.ceil(len(next(iter(s.inputs.values()), [])) / STRIP_WIDTH))
    strips.add_column(f"1 char = {per * s.ts:g} s", no_wrap=True)
    for name, seq in s.inputs.items():
        runs = ", ".join(f"{a * s.ts:g}-{(b + 1) * s.ts:g}" for a, b in s.on_intervals()[name]) or "never"
        strips.add_row(name, str(sum(seq)), runs, Text(strip(seq), style="green"))

    rob = Table(title="robustness on the predicted trajectory (monitor)", title_justify="left")
    rob.add_column("requirement")
    rob.add_column("robustness", justify="right")
    rob.add_column("margin", justify="right")
    rob.add_column("verdict")
    for name, r in s.robustness.items():
        margin = s.margins.get(name, 0.0)
        ok = r >= margin - 1e-9
        rob.add_row(name, _fmt(r), _fmt(margin), Text("holds" if ok else "FAILS", style="green" if ok else "red"))
    return Group(head, strips, rob)
