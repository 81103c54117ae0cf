"""Plot files: the verified frequency with the spec's thresholds, violations, schedules and WTG power."""

from __future__ import annotations

import io
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from stlc import logic
from stlc.fileio import atomic_write_bytes
from stlc.monitor import robustness_signal
from stlc.schedule import true_runs
from stlc.verify import Verification

_COLORS = {"afr": "#1f77b4", "nonlinear": "#d62728"}
_REQ_COLORS = ("#d62728", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf")
MAX_EXTRA = 3  # verification figure: panels for the spec's signals besides the top one
MAX_PANELS = 6  # monitor figure: panels, one per signal the spec reads
# A panel draws at most this many points; longer traces are reduced to their min/max envelope
# per bucket, so that no extreme (the thing a threshold is about) is dropped.
_MAX_POINTS = 20_000


def thresholds(spec: logic.CoreSpec, signal: str = "df") -> list[float]:
    """Levels of the predicates that bound `signal` alone (`|df| <= 0.5` gives -0.5 and 0.5).

    A shifted term (`df(-500 ms) >= -0.3`) bounds the signal at another time, not the curve
    drawn at its own time: it is no threshold line.
    """
    levels: set[float] = set()
    for req in spec.requirements:
        for f in logic.subformulas(req.formula):
            if (isinstance(f, logic.Pred) and len(f.terms) == 1 and not f.lags and f.terms[0][0] == signal
                    and f.terms[0][1] != 0):
                levels.add(round(-f.const / f.terms[0][1], 12))
    return sorted(levels)


def main_signal(spec: logic.CoreSpec, available: Sequence[str], preferred: str = "df") -> str:
    """The signal the top panel shows: `df` on a microgrid, else the first one the spec bounds."""
    if preferred in available:
        return preferred
    for req in spec.requirements:
        for f in logic.subformulas(req.formula):
            if isinstance(f, logic.Pred):
                for name, _ in f.terms:
                    if name in available:
                        return name
    return next(iter(available))


def violation_runs(req: logic.Requirement, samples: dict[str, np.ndarray]) -> list[tuple[int, int]]:
    """Sample ranges [i, j] where the requirement's body fails (the body of a top-level always)."""
    f = req.formula
    body = f.arg if isinstance(f, logic.Always) else f
    lo = f.lo if isinstance(f, logic.Always) else 0
    rho = robustness_signal(body, samples)
    if not isinstance(f, logic.Always):
        return [(0, 0)] if rho[0] < 0 else []
    hi = len(rho) - 1 if f.hi is None else min(f.hi, len(rho) - 1)
    bad = np.zeros(len(rho), dtype=bool)
    bad[lo : hi + 1] = rho[lo : hi + 1] < 0
    return true_runs(bad)


def _readers(spec: logic.CoreSpec) -> dict[str, list[logic.Requirement]]:
    """The signals the spec reads, in the order the requirements first name them, each with
    the requirements that read it."""
    out: dict[str, list[logic.Requirement]] = {}
    for req in spec.requirements:
        for name in sorted(logic.signals_of(req.formula)):
            out.setdefault(name, []).append(req)
    return out


def _draw_levels(ax: object, levels: list[float], unit: str, t_first: float) -> None:
    """Dashed threshold lines, with the y-range widened to show them."""
    if not levels:
        return
    lo, hi = ax.get_ylim()  # type: ignore[attr-defined]
    pad = 0.04 * (max(hi, max(levels)) - min(lo, min(levels)))
    ax.set_ylim(min(lo, min(levels)) - pad, max(hi, max(levels)) + pad)  # type: ignore[attr-defined]
    for level in levels:
        ax.axhline(level, color="0.35", ls="--", lw=0.8)  # type: ignore[attr-defined]
        ax.annotate(f"{level:g} {unit}".rstrip(), (t_first, level), fontsize=7, ha="left", va="bottom",  # type: ignore[attr-defined]
                    color="0.3")


def plot_verification(
    path: str | Path,
    spec: logic.CoreSpec,
    ver: Verification,
    inputs: np.ndarray,
    input_names: Sequence[str],
    *,
    title: str = "",
    units: dict[str, str] | None = None,
) -> None:
    """Write the verification figure (png, svg or pdf by the file's extension) atomically.

    The top panel shows `df` when the plant has it, else the first signal the spec bounds
    (`main_signal`), shaded where any requirement fails; each other signal the spec reads
    (at most MAX_EXTRA of them) gets a panel of its own, shaded where a requirement reading
    it fails; then the schedule, then WTG power (or the plant's other signals). `units`
    labels the panels.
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
    ratios = [3.0] + [1.6] * len(extra) + [0.35 * m + 0.4, 2.0]
    fig, axes = plt.subplots(len(ratios), 1, figsize=(9, 6.3 + 1.6 * len(extra)), sharex=True,
                             gridspec_kw={"height_ratios": ratios})
    ax_f, ax_x, ax_u, ax_p = axes[0], list(axes[1:1 + len(extra)]), axes[-2], axes[-1]
    units = units or {}
    unit = units.get(shown, "Hz" if shown == "df" else "")
    for name, verdict in ver.verdicts.items():
        sim = verdict.sim
        color = _COLORS.get(name, None)
        ax_f.plot(sim.t, sim.signals[shown], color=color, lw=1.4, label=f"{name} {shown}")
        label = f"{name}: a requirement fails"
        runs = {req.name: violation_runs(req, sim.samples) for req in spec.requirements}
        for req in spec.requirements:
            for i, j in runs[req.name]:
                ax_f.axvspan(sim.sample_times[i] - ts / 2, sim.sample_times[j] + ts / 2, color=color, alpha=0.12, lw=0,
                             label=label)
                label = None
        for ax, sig in zip(ax_x, extra):
            ax.plot(sim.t, sim.signals[sig], color=color, lw=1.2, label=f"{name} {sig}")
            for req in readers[sig]:
                for i, j in runs[req.name]:
                    ax.axvspan(sim.sample_times[i] - ts / 2, sim.sample_times[j] + ts / 2, color=color, alpha=0.12,
                               lw=0)
        for k, wtg in enumerate(n.split(".")[0] for n in input_names):
            key = f"{wtg}.dPg"
            if key in sim.signals:
                ax_p.plot(sim.t, sim.signals[key], color=color, lw=1.0, ls=["-", "--", ":", "-."][k % 4],
                          label=f"{name} {key}")
    _draw_levels(ax_f, thresholds(spec, shown), unit, first.t[0])
    for ax, sig in zip(ax_x, extra):
        _draw_levels(ax, thresholds(spec, sig), units.get(sig, ""), first.t[0])
        ax.set_ylabel(sig + (f" [{units[sig]}]" if units.get(sig) else ""), fontsize=8)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    if t0 > 0:
        for ax in axes:
            ax.axvline(t0, color="0.5", lw=0.8, ls=":")
        ax_f.annotate("trigger", (t0, ax_f.get_ylim()[1]), fontsize=7, va="top", color="0.4")
    ax_f.set_ylabel("frequency deviation df [Hz]" if shown == "df" else f"{shown}" + (f" [{unit}]" if unit else ""))
    ax_f.legend(loc="upper right", fontsize=8)
    ax_f.grid(alpha=0.3)
    if title:
        ax_f.set_title(title, fontsize=10)
    edges = t0 + ts * np.arange(T + 1)
    for i, _name in enumerate(input_names):
        on = np.asarray(inputs[i], dtype=float)
        ax_u.fill_between(edges, i + 0.1, i + 0.1 + 0.8 * np.append(on, on[-1:]), step="post", color="#2ca02c", lw=0)
    ax_u.set_yticks([i + 0.5 for i in range(m)], list(input_names), fontsize=8)
    ax_u.set_ylim(0, m)
    ax_u.set_ylabel("support on")
    if ax_p.lines:
        ax_p.set_ylabel("WTG power change dPg [pu]")
    else:  # not a microgrid: the plant's other signals instead of WTG power
        for name, verdict in ver.verdicts.items():
            for k, sig in enumerate(n for n in verdict.sim.signals if n != shown and n not in extra):
                ax_p.plot(verdict.sim.t, verdict.sim.signals[sig], color=_COLORS.get(name), lw=1.0,
                          ls=["-", "--", ":", "-."][k % 4], label=f"{name} {sig}")
        ax_p.set_ylabel("other signals")
    ax_p.set_xlabel("time after the disturbance [s]")
    ax_p.grid(alpha=0.3)
    if ax_p.lines:
        ax_p.legend(loc="upper right", fontsize=7, ncol=2)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def envelope(t: np.ndarray, y: np.ndarray, max_points: int = _MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """(t, y) reduced to at most about `max_points` points that keep every bucket's min and max."""
    n = len(y)
    if n <= max_points:
        return t, y
    width = -(-n // (max_points // 2))
    cut = n - n % width
    yb = y[:cut].reshape(-1, width)
    lo, hi = yb.argmin(axis=1), yb.argmax(axis=1)
    first = np.minimum(lo, hi)
    second = np.maximum(lo, hi)
    rows = np.arange(len(yb))
    idx = np.stack([rows * width + first, rows * width + second], axis=1).ravel()
    idx = np.concatenate([idx, np.arange(cut, n)])
    return t[idx], y[idx]


def merged_runs(runs: Sequence[tuple[int, int]], gap: int) -> list[tuple[int, int]]:
    """Runs [i, j] joined where fewer than `gap` samples separate them: a noisy trace can fail
    in thousands of short runs, which drawn one by one take seconds and look like one band."""
    out: list[tuple[int, int]] = []
    for i, j in runs:
        if out and i - out[-1][1] <= gap:
            out[-1] = (out[-1][0], j)
        else:
            out.append((i, j))
    return out


def plot_trace(path: str | Path, spec: logic.CoreSpec, samples: dict[str, np.ndarray], *, ts: float, t0: float,
               verdicts: dict[str, tuple[bool, float | None]], title: str = "") -> list[str]:
    """Write the figure of `stlc monitor --plot`: one panel per signal the spec reads (at most
    MAX_PANELS), its thresholds, the samples where each failing requirement's body fails, and
    each requirement's worst time. `verdicts` maps a requirement to (satisfied, worst time).
    Returns the signals left out for want of panels."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    readers = _readers(spec)
    used = list(readers)
    shown, left_out = used[:MAX_PANELS], used[MAX_PANELS:]
    fig, axes = plt.subplots(max(len(shown), 1), 1, figsize=(9, 1.2 + 2.2 * max(len(shown), 1)), sharex=True, squeeze=False)
    n = len(next(iter(samples.values()))) if samples else 0
    t = t0 + ts * np.arange(n)
    colors = {req.name: _REQ_COLORS[i % len(_REQ_COLORS)] for i, req in enumerate(spec.requirements)}
    gap = max(1, n // 2000)  # about a pixel of a 9-inch figure
    runs = {req.name: merged_runs(violation_runs(req, samples), gap) for req in spec.requirements
            if not verdicts[req.name][0]}
    for ax, name in zip(axes[:, 0], shown):
        ax.plot(*envelope(t, samples[name]), color="#1f77b4", lw=1.2, label=name)
        _draw_levels(ax, thresholds(spec, name), "", t[0])
        for req in readers[name]:
            ok, worst = verdicts[req.name]
            label = f"{req.name} fails" if not ok else None
            for i, j in runs.get(req.name, []):
                ax.axvspan(t[i] - ts / 2, t[j] + ts / 2, color=colors[req.name], alpha=0.15, lw=0, label=label)
                label = None
            if worst is not None and t[0] <= worst <= t[-1]:
                k = int(round((worst - t0) / ts))
                ax.plot([worst], [samples[name][k]], marker="o" if ok else "x", ms=6, color=colors[req.name], ls="none",
                        label=f"{req.name}: worst ({'holds' if ok else 'fails'})")
        ax.set_ylabel(name)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
    axes[-1, 0].set_xlabel("time [s]")
    if title:
        axes[0, 0].set_title(title, fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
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


def save_figure(fig: object, path: str | Path) -> None:
    """Render to memory first, so a failure never leaves half a file."""
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    if fmt not in ("png", "svg", "pdf"):
        raise ValueError(f"cannot write a plot as .{fmt}: use .png, .svg or .pdf")
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt, dpi=130)  # type: ignore[attr-defined]
    atomic_write_bytes(path, buf.getvalue())
