"""Reproduce the paper's three cases and its Fig. 4-7 with stlc (numbers for docs/paper.md).

    python bench/paper.py [--time-limit S] [--figures docs/figures] [--skip-auto-margin]

Case 1: specs/paper_no_tls.stl; case 2: specs/paper.stl; case 3: specs/paper.stl with
eps = -0.015 Hz; then the automatic margin on case 2. Each compile uses the default backend
with the time limit given (a case that hits it is reported as such, with its gap).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stlc import pipeline  # noqa: E402
from stlc.dsl import load_spec  # noqa: E402
from stlc.pipeline.compiler import compile_schedule  # noqa: E402
from stlc.pipeline.replay import verify_schedule  # noqa: E402
from stlc.plant.load import load_plant  # noqa: E402
from stlc.report.plot import save_figure, thresholds  # noqa: E402
from stlc.simulate import make_model  # noqa: E402

CASES = [
    ("case 1 (no TLS)", "specs/paper_no_tls.stl", {}),
    ("case 2 (TLS, eps = 0)", "specs/paper.stl", {}),
    ("case 3 (TLS, eps = -0.015 Hz)", "specs/paper.stl", {"eps": "-0.015"}),
]


def intervals(runs: list[tuple[int, int]], ts: float) -> str:
    return ", ".join(f"{a * ts:.2f}-{(b + 1) * ts:.2f} s" for a, b in runs) or "never"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--time-limit", type=float, default=120.0)
    ap.add_argument("--figures", default=str(ROOT / "docs" / "figures"))
    ap.add_argument("--skip-auto-margin", action="store_true")
    args = ap.parse_args()
    plant = load_plant(str(ROOT / "plants" / "microgrid.toml"))
    units = {n: s.unit for n, s in plant.signals.items()}
    names = [u.name for u in plant.inputs]
    afr, nl = make_model("afr", plant), make_model("nonlinear", plant)
    results = []
    for label, spec_path, params in CASES:
        spec = load_spec(ROOT / spec_path, ts=plant.ts, params=params, signal_units=units)
        t0 = time.perf_counter()
        res = compile_schedule(spec, plant, time_limit_s=args.time_limit)
        wall = time.perf_counter() - t0
        sch = res.schedule
        assert sch is not None, f"{label}: no schedule"
        b = sch.matrix(names)
        orig = load_spec(ROOT / "specs" / "paper.stl", ts=plant.ts, signal_units=units)  # the original spec
        ver = verify_schedule(orig, plant, b, [afr, nl])
        results.append((label, spec, sch, b, ver, wall))
        print(f"## {label}: {sch.status}, objective {sch.objective:g} (effort {sch.effort}, start-ups {sch.startups}), "
              f"solve {sch.solver.get('time_s', float('nan')):.2f} s, wall {wall:.2f} s, gap {sch.solver.get('gap')}")
        runs = sch.on_intervals()
        for n in names:
            print(f"   {n}: {intervals(runs[n], plant.ts)}")
        for model, v in ver.verdicts.items():
            rob = {k: round(r.robustness, 4) for k, r in v.monitor.requirements.items()}
            print(f"   {model} vs the original spec: {'holds' if v.satisfied else 'fails'} {rob}")
        df_mis = next(m for m in ver.mismatches if m.signal == "df")
        print(f"   max |df_afr - df_nl| = {df_mis.max_abs:.4f} Hz at {df_mis.at_time:.3f} s")
    auto = None
    if not args.skip_auto_margin:
        loaded = pipeline.Plant(plant)
        spec2 = pipeline.load_spec(ROOT / "specs" / "paper.stl", loaded)
        t0 = time.perf_counter()
        options = pipeline.MarginOptions(compile=pipeline.CompileOptions(time_limit_s=args.time_limit))
        step = pipeline.Hooks(step=lambda s: print(f"   auto-margin {s.phase}: {s.margins} -> {s.note} cost "
                                                   f"{s.objective} pass={s.passed}", flush=True))
        auto = pipeline.auto_margin(spec2, loaded, options, hooks=step)
        print(f"## auto-margin on case 2: found={auto.found} margins={auto.margins} cost {auto.objective} "
              f"(untightened {auto.base_objective}), {len(auto.steps)} iterations, {time.perf_counter() - t0:.1f} s")
    figures(Path(args.figures), plant, results, auto, names)
    print(json.dumps({"figures": args.figures}))


def figures(out: Path, plant, results, auto, names) -> None:  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    ts, T = plant.ts, plant.steps
    edges = ts * np.arange(T + 1)
    # Fig. 4: the scheduled inputs
    fig, axes = plt.subplots(len(results), 1, figsize=(8, 1.2 + 1.1 * len(results)), sharex=True)
    for ax, (label, _, sch, b, _, _) in zip(axes, results):
        for i, _n in enumerate(names):
            ax.fill_between(edges, i + 0.1, i + 0.1 + 0.8 * np.append(b[i], b[i][-1:]), step="post", color="#2ca02c", lw=0)
        ax.set_yticks([i + 0.5 for i in range(len(names))], names, fontsize=8)
        ax.set_title(f"{label}: cost {sch.objective:g}", fontsize=9)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    save_figure(fig, out / "fig4_schedules.png")
    plt.close(fig)
    # Fig. 5: AFR frequency of the three cases
    fig, ax = plt.subplots(figsize=(8, 4))
    for label, _spec, _, _, ver, _ in results:
        sim = ver.verdicts["afr"].sim
        ax.plot(sim.t, sim.signals["df"], label=label)
    for level in thresholds(results[-1][1]):
        if level < 0:
            ax.axhline(level, color="0.4", ls="--", lw=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("df [Hz] (AFR)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / "fig5_afr_frequency.png")
    plt.close(fig)
    # Fig. 6: nonlinear frequency of cases 2 and 3 (and the auto-margin schedule)
    fig, ax = plt.subplots(figsize=(8, 4))
    for label, _, _, _, ver, _ in results[1:]:
        sim = ver.verdicts["nonlinear"].sim
        ax.plot(sim.t, sim.signals["df"], label=f"{label}, nonlinear")
    if auto is not None and auto.best is not None:
        b = auto.best.schedule.matrix(names)
        sim = make_model("nonlinear", plant).run(b.astype(float), ts=ts)
        ax.plot(sim.t, sim.signals["df"], label="auto-margin schedule, nonlinear", ls="--")
    for level in (-0.45, -0.5):
        ax.axhline(level, color="0.4", ls="--", lw=0.8)
    ax.set_ylim(-0.56, -0.3)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("df [Hz] (nonlinear)")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_figure(fig, out / "fig6_nonlinear_frequency.png")
    plt.close(fig)
    # Fig. 7: WTG power, first-order (AFR) against the full model, case 3
    _, _, _, _, ver, _ = results[-1]
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.4 * len(names)), sharex=True)
    for ax, n in zip(np.atleast_1d(axes), names):
        key = n.split(".")[0] + ".dPg"
        for model, style in (("afr", "-"), ("nonlinear", "--")):
            sim = ver.verdicts[model].sim
            ax.plot(sim.t, sim.signals[key], ls=style, label=f"{'first-order (AFR)' if model == 'afr' else 'full nonlinear'}")
        ax.set_ylabel(f"{key} [pu]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel("time [s]")
    fig.tight_layout()
    save_figure(fig, out / "fig7_wtg_power.png")
    plt.close(fig)


if __name__ == "__main__":
    main()
