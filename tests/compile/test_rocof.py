"""`stlc compile` / `verify` / `monitor` / `lint` on a RoCoF limit (specs/rocof.stl, the signal `rocof`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from stlc.cli import main
from stlc.dsl import load_spec
from stlc.monitor import evaluate
from stlc.plant import load_plant
from stlc.plant.model import simulate

ROOT = Path(__file__).resolve().parents[2]
SPEC = str(ROOT / "specs" / "rocof.stl")
PLANT = str(ROOT / "plants" / "microgrid.toml")
SHORT = ("--set", "schedule.horizon=1")  # 50 steps: the limit bites in the first 0.5 s


def run(*args: str):
    r = CliRunner().invoke(main, list(args))
    assert "Traceback" not in r.output
    return r


def compiled(*sets: str) -> dict:
    r = run("compile", SPEC, "--plant", PLANT, *SHORT, "--json", *sets)
    assert r.exit_code == 0, r.stderr
    return json.loads(r.stdout)


def unsupported_peak() -> float:
    p = load_plant(PLANT, overrides={"schedule.horizon": "1"})
    _, y = simulate(p, np.zeros((2, p.steps)))
    return float(np.max(np.abs(y["rocof"])))


def test_the_monitor_agrees_with_the_reported_robustness() -> None:
    data = compiled()
    p = load_plant(PLANT, overrides={"schedule.horizon": "1"})
    b = np.array([data["inputs"][u.name] for u in p.inputs], dtype=float)
    _, y = simulate(p, b)
    assert np.allclose(data["signals"]["rocof"], y["rocof"], atol=1e-9)
    spec = load_spec(SPEC, ts=p.ts, signal_units={n: s.unit for n, s in p.signals.items()})
    rob = evaluate(spec, y, ts=p.ts).requirements["rocof"].robustness
    assert data["robustness"]["rocof"] == pytest.approx(rob, abs=1e-9)
    assert rob == pytest.approx(0.9 - np.max(np.abs(y["rocof"])), abs=1e-12)
    assert rob >= 0


def test_a_limit_below_the_unsupported_peak_needs_support() -> None:
    peak = unsupported_peak()
    assert peak == pytest.approx(1.05)  # at t = 0+, no schedule's business yet
    loose = compiled("--set", f"lim={peak + 0.05}Hz/s")
    assert loose["objective"] == 0 and not any(any(v) for v in loose["inputs"].values())
    tight = compiled()  # lim = 0.9 Hz/s < 1.05
    assert tight["objective"] > 0
    assert any(v[0] for v in tight["inputs"].values())  # support from step 0: rocof(0+) needs it
    assert tight["inputs"] != loose["inputs"]


def test_a_limit_no_schedule_can_meet_is_explained_as_infeasible() -> None:
    # rocof(0+) = -1.05 + 0.194 per WTG on: -0.661 Hz/s at best, under any schedule
    r = run("compile", SPEC, "--plant", PLANT, *SHORT, "--set", "lim=0.6Hz/s")
    assert r.exit_code == 1
    assert "requirement 'rocof' cannot hold on this plant" in r.stderr
    assert "clashes at step 0 (t = 0 s)" in r.stderr


def test_verify_exports_rocof_of_both_models_and_monitor_reads_it(tmp_path: Path) -> None:
    sched, trace = tmp_path / "s.json", tmp_path / "t.csv"
    assert run("compile", SPEC, "--plant", PLANT, *SHORT, "-o", str(sched)).exit_code == 0
    r = run("verify", str(sched), "--csv", str(trace), "--json")
    assert r.exit_code == 1  # the nonlinear model fails at t = 0 (specs/rocof.stl says why)
    verdicts = json.loads(r.stdout)
    header = trace.read_text().splitlines()[0].split(",")
    assert "rocof" in header and "nonlinear/rocof" in header
    for prefix in ("", "nonlinear/"):
        m = run("monitor", SPEC, str(trace), "--json", *(["--prefix", prefix] if prefix else []))
        got = json.loads(m.stdout)["rocof"]
        model = "nonlinear" if prefix else "afr"
        assert got["robustness"] == pytest.approx(_robustness(verdicts, model), abs=1e-6)
    assert _robustness(verdicts, "afr") > 0 > _robustness(verdicts, "nonlinear")
    assert "rocof" in verdicts["mismatch"]  # compared like every signal both models have


def _robustness(verdicts: dict, model: str) -> float:
    return float(verdicts["models"][model]["requirements"]["rocof"]["robustness"])


@pytest.mark.parametrize("unit, clean", [("Hz/s", True), ("mHz/s", True), ("Hz", False)])
def test_lint_checks_the_rocof_unit(tmp_path: Path, unit: str, clean: bool) -> None:
    spec = tmp_path / "r.stl"
    limit = "2000" if unit == "mHz/s" else "2"
    spec.write_text(f"requirement rocof: always |rocof| <= {limit} {unit}\n")
    r = run("lint", str(spec), "--plant", PLANT)
    if clean:
        assert r.exit_code == 0, r.output
        assert r.stdout.strip().endswith("ok")
    else:
        assert r.exit_code == 1
        assert "unit mismatch: a frequency quantity is compared with signal 'rocof', which is in Hz/s [E105]" in r.output


def test_compile_verify_nonlinear_judges_rocof_on_the_nonlinear_model() -> None:
    r = run("compile", SPEC, "--plant", PLANT, *SHORT, "--verify", "nonlinear")
    assert r.exit_code == 1, r.stderr  # the schedule holds on the AFR, not at t = 0 on the nonlinear model
    row = next(line for line in r.stdout.splitlines() if line.startswith("│ rocof") and "FAIL" in line)
    cells = [c.strip() for c in row.strip("│").split("│")]
    assert float(cells[1]) == pytest.approx(0.9 - 1.185, abs=0.01) and cells[3] == "0.000"
