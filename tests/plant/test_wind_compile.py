"""Per-WTG wind speeds make the WTGs different: the encoder must not treat them as copies, and
the compiled schedule must meet the spec when simulated and monitored on that plant."""

from __future__ import annotations

import json

import numpy as np
from click.testing import CliRunner

from stlc.cli import main
from stlc.dsl import lower_text
from stlc.encode import build_model
from stlc.monitor import evaluate
from stlc.plant import load_plant
from stlc.plant.model import simulate
from tests.plant.helpers import ROOT

DFIG = ROOT / "plants" / "microgrid_dfig.toml"
SPEC = ROOT / "specs" / "paper_no_tls.stl"  # case 1: 0.3 s with identical WTGs, seconds without
SETS = {"wtg[0].wind_speed": "9", "wtg[1].wind_speed": "11"}


def test_wtgs_at_different_speeds_are_not_copies() -> None:
    p = load_plant(DFIG, overrides=SETS)
    assert p.identical_groups == ()
    spec = lower_text(SPEC.read_text(), ts=p.ts)
    assert build_model(spec, p).counts == []  # one binary row per WTG, no counted group
    same = load_plant(DFIG, overrides={"wind.speed": "9"})
    assert same.identical_groups == ((0, 1),) and len(build_model(spec, same).counts) == 1


def test_a_schedule_for_different_wtgs_meets_the_spec_when_simulated(tmp_path) -> None:
    out = tmp_path / "s.json"
    args = ["compile", str(SPEC), "--plant", str(DFIG), "-o", str(out)]
    for k, v in SETS.items():
        args += ["--set", f"{k}={v}"]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    sched = json.loads(out.read_text())
    p = load_plant(DFIG, overrides=SETS)
    b = np.array([sched["inputs"][u.name] for u in p.inputs], dtype=float)
    assert b.shape == (2, p.steps) and b.sum() > 0  # support is needed at these speeds
    _, signals = simulate(p, b)
    spec = lower_text(SPEC.read_text(), ts=p.ts)
    verdicts = evaluate(spec, signals, ts=p.ts)
    assert all(v.robustness >= -1e-9 for v in verdicts.requirements.values()), verdicts.requirements
    # the unsupported plant fails the spec, so the schedule is what makes it hold
    _, off = simulate(p, np.zeros_like(b))
    assert min(v.robustness for v in evaluate(spec, off, ts=p.ts).requirements.values()) < 0


def test_verify_rebuilds_the_wind_speed_plant_from_the_schedule(tmp_path) -> None:
    """(At 8 m/s the WTGs' rotors cannot hold the nadir: infeasible.) The schedule records the wind-speed keys; `stlc verify` rebuilds that plant (not the file's
    10 m/s one) and replays it on the AFR and on the nonlinear model started at that equilibrium."""
    out = tmp_path / "s.json"
    spec = ROOT / "specs" / "paper_no_tls.stl"
    r = CliRunner().invoke(main, ["compile", str(spec), "--plant", str(DFIG), "--set", "wind.speed=9.5", "-o", str(out)])
    assert r.exit_code == 0, r.output
    assert json.loads(out.read_text())["plant"]["overrides"] == {"wind.speed": "9.5"}
    r = CliRunner().invoke(main, ["verify", str(out), "--json"])
    assert "Traceback" not in r.output and r.exit_code in (0, 1), r.output
    verdicts = json.loads(r.stdout)
    text = json.dumps(verdicts)
    assert "nonlinear" in text and "afr" in text
    p = load_plant(DFIG, overrides={"wind.speed": "9.5"})
    b = np.array([json.loads(out.read_text())["inputs"][u.name] for u in p.inputs], dtype=float)
    _, signals = simulate(p, b)
    lowered = lower_text(spec.read_text(), ts=p.ts)
    afr = evaluate(lowered, signals, ts=p.ts)
    assert all(v.robustness >= -1e-9 for v in afr.requirements.values())
