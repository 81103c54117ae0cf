"""Plot files: the verified frequency with the spec's thresholds, violations, schedules and WTG power."""

from __future__ import annotations

import io
import math
from collections.abc import Collection, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from stlc import logic
from stlc.fileio import atomic_write_bytes
from stlc.report.marks import MAX_POINTS as MAX_POINTS
from stlc.report.marks import envelope as envelope
from stlc.report.marks import fails_somewhere as fails_somewhere
from stlc.report.marks import main_signal as main_signal
from stlc.report.marks import merged_bounds as merged_bounds
from stlc.report.marks import merged_runs as merged_runs
from stlc.report.marks import thresholds as thresholds
from stlc.report.marks import violation_bounds as violation_bounds
from stlc.report.marks import violation_runs as violation_runs

if TYPE_CHECKING:
    from stlc.pipeline.replay import Verification

_COLORS = {"afr": "#1f77b4", "nonlinear": "#d62728"}
# Requirement colours (shading, worst-time marks): none is a model's line colour.
_REQ_COLORS = ("#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
MAX_EXTRA = 3  # verification figure: panels for the spec's signals besides the top one
MAX_PANELS = 6  # monitor figure: panels, one per signal the spec reads
MAX_BARS = 12  # schedule panel: one bar per input up to this many, a heat strip beyond
MAX_LINES = 6  # WTG power panel: one legend entry per line up to this many WTGs, one per model beyond
# A panel whose curve spans less than FLAT_FRACTION of the range its limits need is drawn short
# and zoomed on the curve; limits more than NEAR of that range away are named instead of drawn.
FLAT_FRACTION = 0.1
NEAR = 0.05


def _readers(spec: logic.CoreSpec) -> dict[str, list[logic.Requirement]]:
    """The signals the spec reads, in the order the requirements first name them, each with
    the requirements that read it."""
    out: dict[str, list[logic.Requirement]] = {}
    for req in spec.requirements:
        for name in sorted(logic.signals_of(req.formula)):
            out.setdefault(name, []).append(req)
    return out


def _label_positions(wanted: Sequence[float], min_gap: float) -> list[float]:
    """Heights (axes fraction, sorted like `wanted`) at least `min_gap` apart and as close as
    possible to `wanted`: threshold labels of nearby levels (0.45 and 0.5 Hz) stacked, not overprinted."""
    order = sorted(range(len(wanted)), key=lambda i: wanted[i])
    pos = [wanted[i] for i in order]
    for i in range(1, len(pos)):  # push up
        pos[i] = max(pos[i], pos[i - 1] + min_gap)
    overflow = pos[-1] - 0.98 if pos else 0.0
    if overflow > 0:  # then back down from the top, so the highest one stays inside
        pos[-1] -= overflow
        for i in range(len(pos) - 2, -1, -1):
            pos[i] = min(pos[i], pos[i + 1] - min_gap)
    out = [0.0] * len(pos)
    for k, i in enumerate(order):
        out[i] = pos[k]
    return out


def _draw_levels(ax: Any, levels: list[float], unit: str, *, data: tuple[float, float] | None = None) -> str:
    """Dashed threshold lines, labelled at the left without overlap, with the y-range widened to show them.

    A level far outside a near-flat curve's range (`data`, min and max) would squash the curve
    into a line: such levels are left out of the view and returned as a note for the panel.
    """
    if not levels:
        return ""
    lo, hi = ax.get_ylim()
    far: list[float] = []
    if data is not None:
        dlo, dhi = data
        span = max(max(hi, *levels) - min(lo, *levels), 1e-300)
        if dhi - dlo < FLAT_FRACTION * span:
            far = [v for v in levels if v < dlo - NEAR * span or v > dhi + NEAR * span]
    shown = [v for v in levels if v not in far]
    if shown:
        pad = 0.04 * (max(hi, max(shown)) - min(lo, min(shown)))
        ax.set_ylim(min(lo, min(shown)) - pad, max(hi, max(shown)) + pad)
    lo, hi = ax.get_ylim()
    height_pt = ax.get_position().height * ax.figure.get_figheight() * 72
    gap = min(0.45, 9.0 / max(height_pt, 1.0))  # about one 7-point label apart
    wanted = [(v - lo) / (hi - lo) for v in shown]
    for level, y in zip(shown, _label_positions(wanted, gap)):
        ax.axhline(level, color="0.35", ls="--", lw=0.8)
        ax.text(0.005, y, f"{level:g} {unit}".rstrip(), transform=ax.transAxes, fontsize=7, ha="left", va="center",
                color="0.25", bbox={"boxstyle": "square,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8})
    if not far:
        return ""
    dlo, dhi = data  # type: ignore[misc]
    nearest = min(min(abs(v - dlo), abs(v - dhi)) for v in far)
    return (f"limit{'s' if len(far) > 1 else ''} {', '.join(f'{v:g}' for v in far)} {unit}".rstrip()
            + f" off this scale ({nearest:.3g} {unit} away)".replace("  ", " "))


def _flat_note(ax: Any, note: str) -> None:
    if note:
        ax.text(0.995, 0.04, note, transform=ax.transAxes, fontsize=7, ha="right", va="bottom", color="0.3",
                bbox={"boxstyle": "square,pad=0.15", "fc": "white", "ec": "0.8", "alpha": 0.9})


def is_flat(y: np.ndarray, levels: Sequence[float]) -> bool:
    """A curve that would be a flat line at the scale of its thresholds (a WTG speed of 0.1 pu
    against limits of ±2 pu): it gets a short panel zoomed on the curve."""
    if not levels or y.size == 0:
        return False
    dlo, dhi = float(np.min(y)), float(np.max(y))
    span = max(dhi, *levels) - min(dlo, *levels)
    return span > 0 and dhi - dlo < FLAT_FRACTION * span


def figure_title(subject: str, *, status: str | None = None, gap: float | None = None,
                 sets: dict[str, Any] | None = None, extra: str = "") -> str:
    """'paper.stl on paper-microgrid · optimal · gap 0.00 % · --set eps=-0.015': what was plotted
    and how it was obtained, so a figure passed on alone says where it came from."""
    parts = [subject]
    if status:
        parts.append(status)
    if gap is not None and math.isfinite(gap):
        parts.append(f"gap {100 * gap:.2f} %")
    if sets:
        parts.append("--set " + " ".join(f"{k}={v}" for k, v in sets.items()))
    if extra:
        parts.append(extra)
    return " · ".join(parts)


def _power_axis(ax: Any, bases: dict[str, float] | None, keys: Sequence[str]) -> str:
    """A second y axis in MW when every plotted WTG has the same base (pu on its own base);
    the label of the first axis otherwise says what the pu are."""
    if not bases or not keys or any(k not in bases for k in keys):
        return "WTG power change dPg [pu]"
    values = {round(bases[k], 12) for k in keys}
    if len(values) == 1:
        base = values.pop()
        sec = ax.secondary_yaxis("right", functions=(lambda y: y * base, lambda y: y / base))
        sec.set_ylabel("WTG power change [MW]", fontsize=8)
        return f"WTG power change dPg [pu of {base:g} MVA]"
    return "WTG power change dPg [pu, own base]"


def _shade(ax: Any, runs: Sequence[tuple[int, int]], times: np.ndarray, ts: float, *, color: str, hatch: str | None,
           label: str | None) -> None:
    """The runs as one collection of full-height bars (one artist, however many runs: a noisy
    trace fails in thousands of them)."""
    if not runs:
        return
    bars = [(times[i] - ts / 2, times[j] - times[i] + ts) for i, j in runs]
    ax.broken_barh(bars, (0, 1), transform=ax.get_xaxis_transform(), facecolor=color, alpha=0.16, lw=0,
                   hatch=hatch, edgecolor=color if hatch else "none", label=label)


def verification_figure(
    spec: logic.CoreSpec,
    ver: Verification,
    inputs: np.ndarray,
    input_names: Sequence[str],
    *,
    title: str = "",
    units: dict[str, str] | None = None,
    baseline: dict[str, np.ndarray] | None = None,
    nominal: dict[str, float] | None = None,
    bases: dict[str, float] | None = None,
    max_points: int = MAX_POINTS,
) -> Any:
    """The verification figure (a matplotlib Figure; the caller saves and closes it).

    The top panel shows `df` when the plant has it, else the first signal the spec bounds
    (`main_signal`), with `baseline` (the unsupported response at the schedule's samples) beside
    it and, when `nominal` gives the signal's nominal value (f_nominal), an absolute axis; each
    other signal the spec reads (at most MAX_EXTRA) gets a panel of its own, a short one when
    the curve is flat at the scale of its limits. Every panel is shaded where a requirement
    reading it fails, in that requirement's colour and named in the legend (hatched for the
    second model), and marks each requirement's worst time. Then the schedule (bars, or a heat
    strip past MAX_BARS inputs), then WTG power (one legend entry per model past MAX_LINES WTGs;
    a MW axis from `bases`, MVA per dPg signal), or the plant's other signals.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    m = len(input_names)
    first = next(iter(ver.verdicts.values())).sim
    ts, t0, T = first.ts, first.t_trigger, first.steps
    shown = main_signal(spec, list(first.signals))
    readers = _readers(spec)
    extra = [n for n in readers if n != shown and n in first.signals][:MAX_EXTRA]
    levels = {sig: thresholds(spec, sig) for sig in [shown, *extra]}
    flat = {sig: all(is_flat(v.sim.samples[sig], levels[sig]) for v in ver.verdicts.values()) for sig in extra}
    strip_h = 0.3 * m + 0.5 if m <= MAX_BARS else 2.0
    ratios = [3.0] + [0.8 if flat[s] else 1.6 for s in extra] + [strip_h, 2.0]
    fig, axes = plt.subplots(len(ratios), 1, figsize=(9, 1.2 + 1.05 * sum(ratios)), sharex=True,
                             gridspec_kw={"height_ratios": ratios})
    ax_f, ax_x, ax_u, ax_p = axes[0], list(axes[1:1 + len(extra)]), axes[-2], axes[-1]
    units = units or {}
    unit = units.get(shown, "Hz" if shown == "df" else "")
    req_color = {req.name: _REQ_COLORS[i % len(_REQ_COLORS)] for i, req in enumerate(spec.requirements)}
    hatches = [None, "///", "\\\\\\", "xx"]
    if baseline is not None and shown in baseline:
        y = np.asarray(baseline[shown], dtype=float)
        ax_f.plot(first.sample_times[: len(y)], y, color="0.45", lw=1.1, ls="--", label="unsupported (no support)")
    panel_of = {shown: ax_f, **dict(zip(extra, ax_x))}
    power_keys: list[str] = []
    for mi, (name, verdict) in enumerate(ver.verdicts.items()):
        sim = verdict.sim
        color = _COLORS.get(name, f"C{mi}")
        for sig, ax in panel_of.items():
            ax.plot(*envelope(sim.t, sim.signals[sig], max_points), color=color, lw=1.4 if ax is ax_f else 1.2,
                    label=f"{name} {sig}")
        for req in spec.requirements:
            res = verdict.monitor.requirements.get(req.name)
            reads = logic.signals_of(req.formula)
            runs = violation_bounds(req, sim.samples) if res is not None and fails_somewhere(res) else None
            labelled = False
            for sig, ax in panel_of.items():
                if sig not in reads:
                    continue
                label = None if labelled or runs is None or not runs[0].size else f"{name}: {req.name} fails"
                merged = [] if runs is None else merged_bounds(*runs, max(1, len(sim.sample_times) // 2000))
                _shade(ax, merged, sim.sample_times, ts,
                       color=req_color[req.name], hatch=hatches[mi % len(hatches)], label=label)
                labelled = labelled or bool(merged)
                if res is not None and res.worst_time is not None and res.worst_index is not None:
                    k = min(res.worst_index, len(sim.samples[sig]) - 1)
                    ax.plot([res.worst_time], [sim.samples[sig][k]], ls="none", marker="o" if res.satisfied else "X",
                            ms=5 if res.satisfied else 7, mfc="white" if res.satisfied else req_color[req.name],
                            mec=req_color[req.name], mew=1.2,
                            label=None if res.satisfied else f"{name}: {req.name} worst")
        keys = [f"{n.split('.')[0]}.dPg" for n in input_names]
        keys = [k for k in keys if k in sim.signals]
        power_keys = keys
        many = len(keys) > MAX_LINES
        for k, key in enumerate(keys):
            ax_p.plot(*envelope(sim.t, sim.signals[key], max_points), color=color, lw=0.6 if many else 1.0,
                      alpha=0.5 if many else 1.0, ls="-" if many else ["-", "--", ":", "-."][k % 4],
                      label=(f"{name}: dPg of {len(keys)} WTGs" if k == 0 else None) if many else f"{name} {key}")
    flat_notes = {}
    for sig, ax in panel_of.items():
        data = None
        if sig in flat and flat[sig]:
            ys = np.concatenate([v.sim.samples[sig] for v in ver.verdicts.values()])
            data = (float(ys.min()), float(ys.max()))
        flat_notes[sig] = _draw_levels(ax, levels[sig], units.get(sig, unit if sig == shown else ""), data=data)
    for sig, ax in zip(extra, ax_x):
        _flat_note(ax, flat_notes[sig])
        ax.set_ylabel(sig + (f" [{units[sig]}]" if units.get(sig) else ""), fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7, ncol=2)
    if t0 > 0:
        for ax in axes:
            ax.axvline(t0, color="0.5", lw=0.8, ls=":")
        ax_f.annotate("trigger", (t0, ax_f.get_ylim()[1]), fontsize=7, va="top", color="0.4")
    ax_f.set_ylabel("frequency deviation df [Hz]" if shown == "df" else f"{shown}" + (f" [{unit}]" if unit else ""))
    if nominal and shown in nominal:
        base = float(nominal[shown])
        sec = ax_f.secondary_yaxis("right", functions=(lambda y: y + base, lambda y: y - base))
        sec.set_ylabel(f"frequency [{unit or 'Hz'}]" if shown == "df" else f"{shown} + {base:g}")
        sec.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%.2f"))
    ax_f.legend(loc="upper right", fontsize=7, ncol=2)
    ax_f.grid(alpha=0.3)
    if title:
        ax_f.set_title(title, fontsize=9)
    _draw_schedule(ax_u, np.asarray(inputs, dtype=float), input_names, t0, ts, T)
    if ax_p.lines:
        ax_p.set_ylabel(_power_axis(ax_p, bases, power_keys), fontsize=8)
    else:  # not a microgrid: the plant's other signals instead of WTG power
        for mi, (name, verdict) in enumerate(ver.verdicts.items()):
            for k, sig in enumerate(n for n in verdict.sim.signals if n != shown and n not in extra):
                ax_p.plot(*envelope(verdict.sim.t, verdict.sim.signals[sig], max_points),
                          color=_COLORS.get(name, f"C{mi}"), lw=1.0, ls=["-", "--", ":", "-."][k % 4],
                          label=f"{name} {sig}")
        ax_p.set_ylabel("other signals")
    ax_p.set_xlabel("time after the disturbance [s]")
    ax_p.grid(alpha=0.3)
    if ax_p.lines:
        ax_p.legend(loc="upper right", fontsize=7, ncol=2)
    fig.tight_layout()
    return fig


def _draw_schedule(ax: Any, on: np.ndarray, input_names: Sequence[str], t0: float, ts: float, T: int) -> None:
    """One bar row per input; past MAX_BARS inputs a heat strip (a row of cells per input)
    with every n-th name, so 50 WTGs stay 50 readable rows instead of overprinted labels."""
    m = len(input_names)
    edges = t0 + ts * np.arange(T + 1)
    if m > MAX_BARS:
        from matplotlib.colors import ListedColormap

        ax.imshow(on[:, :T], aspect="auto", interpolation="nearest", origin="lower", cmap=ListedColormap(["#f4f4f4", "#2ca02c"]),
                  vmin=0, vmax=1, extent=(edges[0], edges[-1], 0, m))
        every = -(-m // MAX_BARS)
        ticks = list(range(0, m, every))
        ax.set_yticks([i + 0.5 for i in ticks], [input_names[i] for i in ticks], fontsize=7)
        ax.set_ylabel(f"support on\n({m} inputs)", fontsize=8)
    else:
        for i in range(m):
            row = on[i]
            ax.fill_between(edges, i + 0.1, i + 0.1 + 0.8 * np.append(row, row[-1:]), step="post", color="#2ca02c",
                            lw=0)
        ax.set_yticks([i + 0.5 for i in range(m)], list(input_names), fontsize=8)
        ax.set_ylabel("support on", fontsize=8)
    ax.set_ylim(0, m)


def plot_verification(path: str | Path, spec: logic.CoreSpec, ver: Verification, inputs: np.ndarray,
                      input_names: Sequence[str], **options: Any) -> None:
    """Write `verification_figure` (png, svg or pdf by the file's extension) atomically."""
    import matplotlib.pyplot as plt

    fig = verification_figure(spec, ver, inputs, input_names, **options)
    try:
        save_figure(fig, path)
    finally:
        plt.close(fig)


def trace_figure(spec: logic.CoreSpec, samples: dict[str, np.ndarray], *, ts: float, t0: float,
                 verdicts: dict[str, tuple[bool, float | None]], title: str = "", units: dict[str, str] | None = None,
                 max_points: int = MAX_POINTS,
                 bounds: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
                 inconclusive: Collection[str] = ()) -> tuple[Any, list[str]]:
    """The figure of `stlc monitor --plot` and the signals left out for want of panels: one panel
    per signal the spec reads (at most MAX_PANELS), its thresholds, the samples where each failing
    requirement's body fails, and each requirement's worst time. `verdicts` maps a requirement to
    (satisfied, worst time); `inconclusive` names those whose robustness is ±inf (an empty window:
    `fails_somewhere` is false), which are neither shaded nor called failing; `units` labels the
    axes and the thresholds; `bounds` gives each failing requirement's `violation_bounds` when the
    caller has them already."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    units = units or {}
    readers = _readers(spec)
    used = list(readers)
    shown, left_out = used[:MAX_PANELS], used[MAX_PANELS:]
    levels = {name: thresholds(spec, name) for name in shown}
    flat = {name: is_flat(samples[name], levels[name]) for name in shown}
    ratios = [1.1 if flat[name] else 2.2 for name in shown] or [2.2]
    fig, axes = plt.subplots(max(len(shown), 1), 1, figsize=(9, 1.2 + sum(ratios)), sharex=True, squeeze=False,
                             gridspec_kw={"height_ratios": ratios})
    n = len(next(iter(samples.values()))) if samples else 0
    t = t0 + ts * np.arange(n)
    colors = {req.name: _REQ_COLORS[i % len(_REQ_COLORS)] for i, req in enumerate(spec.requirements)}
    gap = max(1, n // 2000)  # about a pixel of a 9-inch figure
    if bounds is None:
        bounds = {req.name: violation_bounds(req, samples) for req in spec.requirements
                  if not verdicts[req.name][0] and req.name not in inconclusive}
    bounds = {name: b for name, b in bounds.items() if name not in inconclusive}
    runs = {name: merged_bounds(starts, ends, gap) for name, (starts, ends) in bounds.items()}
    for ax, name in zip(axes[:, 0], shown):
        unit = units.get(name, "")
        ax.plot(*envelope(t, samples[name], max_points), color="#1f77b4", lw=1.2, label=name)
        for req in readers[name]:
            ok, worst = verdicts[req.name]
            _shade(ax, runs.get(req.name, []), t, ts, color=colors[req.name], hatch=None,
                   label=f"{req.name} fails" if not ok else None)
            if worst is not None and t[0] <= worst <= t[-1]:
                k = int(round((worst - t0) / ts))
                ax.plot([worst], [samples[name][k]], marker="o" if ok else "X", ms=5 if ok else 7,
                        mfc="white" if ok else colors[req.name], mec=colors[req.name], mew=1.2, ls="none",
                        label=f"{req.name}: worst ({'holds' if ok else 'fails'})")
        data = (float(np.min(samples[name])), float(np.max(samples[name]))) if flat[name] else None
        _flat_note(ax, _draw_levels(ax, levels[name], unit, data=data))
        ax.set_ylabel(name + (f" [{unit}]" if unit else ""), fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        axes[0, 0].set_title(title, fontsize=9)
    fig.tight_layout()
    return fig, left_out


def plot_trace(path: str | Path, spec: logic.CoreSpec, samples: dict[str, np.ndarray], *, ts: float, t0: float,
               verdicts: dict[str, tuple[bool, float | None]], title: str = "",
               units: dict[str, str] | None = None, inconclusive: Collection[str] = ()) -> list[str]:
    """Write `trace_figure` atomically; returns the signals left out for want of panels."""
    import matplotlib.pyplot as plt

    fig, left_out = trace_figure(spec, samples, ts=ts, t0=t0, verdicts=verdicts, title=title, units=units,
                                 inconclusive=inconclusive)
    try:
        save_figure(fig, path)
    finally:
        plt.close(fig)
    return left_out


def plot_plant_response(path: str | Path, responses: dict[str, dict[str, np.ndarray]], units: dict[str, str], *,
                        ts: float, t0: float = 0.0, title: str = "") -> None:
    """Write the figure of `stlc plant show --plot`: one panel per signal (in the order of
    `units`), one curve per entry of `responses` ({label: {signal: samples}})."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(units)
    cols = 2 if len(names) > 3 else 1
    rows = -(-len(names) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 1.2 + 2.0 * rows), sharex=True, squeeze=False)
    styles = [("#1f77b4", "-", 1.3), ("#2ca02c", "--", 1.0), ("#d62728", ":", 1.0)]
    for ax, name in zip(axes.ravel(), names):
        for (label, signals), (color, ls, lw) in zip(responses.items(), styles):
            y = signals[name]
            ax.plot(t0 + ts * np.arange(len(y)), y, color=color, ls=ls, lw=lw, label=label)
        ax.set_ylabel(name + (f" [{units[name]}]" if units[name] else ""), fontsize=8)
        ax.grid(alpha=0.3)
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    axes.ravel()[0].legend(loc="best", fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time after the disturbance [s]")
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def figure_svg(fig: Any) -> str:
    """The figure as an SVG document (text kept as text, so it is searchable and small)."""
    import matplotlib

    buf = io.StringIO()
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "stlc"}):
        fig.savefig(buf, format="svg")
    return buf.getvalue()


def save_figure(fig: object, path: str | Path) -> None:
    """Render to memory first, so a failure never leaves half a file."""
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    if fmt not in ("png", "svg", "pdf"):
        raise ValueError(f"cannot write a plot as .{fmt}: use .png, .svg or .pdf")
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=130)  # type: ignore[attr-defined]
    atomic_write_bytes(path, buf.getvalue())
