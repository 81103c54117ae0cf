"""SVG for the HTML report: the schedule strip drawn by hand, and matplotlib's SVG documents
made into inline elements (scalable, labelled, ids unique per figure)."""

from __future__ import annotations

import math
import re
from collections.abc import Sequence

from stlc.report.document import Strip
from stlc.report.html_text import esc


def strip_svg(strips: Sequence[Strip], ts: float, t0: float = 0.0) -> str:
    """The schedule as one row per input, its on-intervals as bars (each with a title)."""
    steps = max((s.steps for s in strips), default=0)
    if not strips or steps == 0:
        return ""
    label_w = 8 + 7 * max(len(s.name) for s in strips)
    width, row_h = 900, 16
    plot_w = width - label_w - 12
    height = row_h * len(strips) + 30
    sx = plot_w / steps
    parts = [f'<svg viewBox="0 0 {width} {height}" role="img" aria-label="schedule: '
             f'{esc(", ".join(f"{s.name} on {len(s.runs)} times" for s in strips[:8]))}'
             f'{" ..." if len(strips) > 8 else ""}" xmlns="http://www.w3.org/2000/svg" font-family="sans-serif" font-size="11">']
    for i, s in enumerate(strips):
        y = i * row_h
        parts.append(f'<text x="{label_w - 6}" y="{y + 12}" text-anchor="end">{esc(s.name)}</text>'
                     f'<rect x="{label_w}" y="{y + 2}" width="{plot_w:.1f}" height="{row_h - 4}" fill="#f3f4f6"/>')
        for a, b in s.runs:
            t_on, t_off = t0 + a * ts, t0 + (b + 1) * ts
            parts.append(f'<rect x="{label_w + a * sx:.2f}" y="{y + 2}" width="{max((b - a + 1) * sx, 0.8):.2f}" '
                         f'height="{row_h - 4}" fill="#2da44e"><title>{esc(s.name)} on {t_on:.6g} s to {t_off:.6g} s'
                         f"</title></rect>")
    base = row_h * len(strips) + 4
    ticks = _ticks(t0, t0 + steps * ts)
    for t in ticks:
        x = label_w + (t - t0) / ts * sx
        parts.append(f'<line x1="{x:.1f}" x2="{x:.1f}" y1="0" y2="{base}" stroke="#d1d9e0" stroke-width="0.6"/>'
                     f'<text x="{x:.1f}" y="{base + 13}" text-anchor="middle">{t:g}</text>')
    parts.append(f'<text x="{label_w + plot_w}" y="{base + 25}" text-anchor="end" fill="#59636e">time [s]</text></svg>')
    return "".join(parts)


def _ticks(lo: float, hi: float) -> list[float]:
    span = hi - lo
    if span <= 0:
        return [lo]
    raw = span / 8
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw)
    first = math.ceil(lo / step) * step
    return [round(first + i * step, 10) for i in range(int((hi - first) / step + 1e-9) + 1)]


_SVG_HEAD = re.compile(r"^.*?(<svg\b)", re.S)
_SVG_SIZE = re.compile(r'(<svg\b[^>]*?)\s(?:width|height)="[^"]*"')
_SVG_ID = re.compile(r'\bid="([^"]+)"')


def inline_svg(svg: str, alt: str, prefix: str) -> str:
    """A matplotlib SVG document as an inline element: no XML prolog, scalable, ids made unique
    to this figure (two figures must not share a clip path id), labelled for screen readers."""
    body = _SVG_HEAD.sub(r"\1", svg, count=1)
    for _ in range(2):
        body = _SVG_SIZE.sub(r"\1", body, count=1)
    ids = set(_SVG_ID.findall(body))
    if ids:
        body = re.sub(r'\bid="([^"]+)"', lambda m: f'id="{prefix}-{m.group(1)}"', body)
        body = re.sub(r"#([A-Za-z_][\w.-]*)", lambda m: f"#{prefix}-{m.group(1)}" if m.group(1) in ids else m.group(0), body)
    return body.replace("<svg", f'<svg role="img" aria-label="{esc(alt)}"', 1)
