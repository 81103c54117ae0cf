"""A windowed RoCoF limit (specs/rocof_500ms.stl, a shifted signal df(-500 ms)) end to end:
compile, the monitor on the schedule, verify --csv, and monitor on that trace."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from stlc.cli import main
from stlc.dsl import load_spec, lower_text
from stlc.monitor import evaluate
from stlc.plant import load_plant
from stlc.plant.model import simulate
from stlc.report.plot import thresholds

ROOT = Path(__file__).resolve().parents[2]
SPEC = str(ROOT / "specs" / "rocof_500ms.stl")
PLANT = str(ROOT / "plants" / "microgrid.toml")
WINDOW = 25  # 500 ms in samples of 20 ms


def run(*args: str):
    r = CliRunner().invoke(main, list(args))
    assert "Traceback" not in r.output
    return r


def window_drop(df: np.ndarray) -> float:
    """The largest |df(k) - df(k - 500 ms)| over the spec's windows (k from 500 ms on)."""
    return float(np.max(np.abs(df[WINDOW:] - df[:-WINDOW])))


def test_the_unsupported_window_rate_breaks_the_limit() -> None:
    p = load_plant(PLANT)
    _, y = simulate(p, np.zeros((2, p.steps)))
    assert window_drop(y["df"]) / 0.5 == pytest.approx(0.947, abs=5e-4)  # Hz/s, the 0 - 0.5 s window
    assert window_drop(y["df"]) > 0.4  # lim


def test_compile_returns_a_schedule_the_monitor_scores_as_reported() -> None:
    r = run("compile", SPEC, "--plant", PLANT, "--json")
    assert r.exit_code == 0, r.stderr
    data = json.loads(r.stdout)
    assert data["objective"] > 0  # the limit needs support
    p = load_plant(PLANT)
    b = np.array([data["inputs"][u.name] for u in p.inputs], dtype=float)
    _, y = simulate(p, b)
    spec = load_spec(SPEC, ts=p.ts, signal_units={n: s.unit for n, s in p.signals.items()})
    rob = evaluate(spec, y, ts=p.ts).requirements["rocof_500ms"].robustness
    assert data["robustness"]["rocof_500ms"] == pytest.approx(rob, abs=1e-9)
    assert rob == pytest.approx(0.4 - window_drop(y["df"]), abs=1e-12)
    assert rob >= 0


def test_monitor_on_the_verify_trace_agrees_with_verify(tmp_path: Path) -> None:
    sched, trace = tmp_path / "s.json", tmp_path / "t.csv"
    assert run("compile", SPEC, "--plant", PLANT, "-o", str(sched)).exit_code == 0
    r = run("verify", str(sched), "--csv", str(trace), "--json")
    assert r.exit_code == 0, r.output
    models = json.loads(r.stdout)["models"]
    for model, prefix in (("afr", ()), ("nonlinear", ("--prefix", "nonlinear/"))):
        m = run("monitor", SPEC, str(trace), "--json", *prefix)
        assert m.exit_code == 0, m.output
        got = json.loads(m.stdout)["rocof_500ms"]
        want = models[model]["requirements"]["rocof_500ms"]
        assert got["robustness"] == pytest.approx(want["robustness"], abs=1e-9), model
        assert got["worst_time"] == pytest.approx(want["worst_time"]), model


def test_a_shifted_term_is_no_threshold_of_the_plain_signal() -> None:
    assert thresholds(load_spec(SPEC, ts=0.02, signal_units={"df": "Hz"})) == []
    spec = lower_text("always (df(-500 ms) >= -0.3 Hz and df >= -0.5 Hz)", ts=0.02, signal_units={"df": "Hz"})
    assert thresholds(spec) == [-0.5]  # df 500 ms ago is not the curve drawn at t
