"""`stlc compile` end to end on the shipped spec and plant files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from stlc.cli import main

ROOT = Path(__file__).resolve().parents[2]
SPEC1 = str(ROOT / "specs" / "paper_no_tls.stl")
SPEC2 = str(ROOT / "specs" / "paper.stl")
PLANT = str(ROOT / "plants" / "microgrid.toml")


def run(*args):
    return CliRunner().invoke(main, ["compile", *args])


def test_report_and_schedule_file(tmp_path):
    out = tmp_path / "s.json"
    r = run(SPEC1, "--plant", PLANT, "-o", str(out))
    assert r.exit_code == 0, r.stderr
    for word in ("variables", "optimal", "objective", "effort", "start-ups", "wtg1.on", "wtg2.on", "nadir", "robustness"):
        assert word in r.stdout
    data = json.loads(out.read_text())
    assert data["status"] == "optimal" and data["objective"] == 87.0
    assert data["plant"]["sha256"] and data["spec"]["sha256"]


def test_json_and_margin(tmp_path):
    r = run(SPEC1, "--plant", PLANT, "--json", "--margin", "0.005")
    assert r.exit_code == 0, r.stderr
    data = json.loads(r.stdout)
    assert min(data["robustness"].values()) >= 0.005
    assert data["margins"] == {"nadir": 0.005, "wtg1_speed": 0.005, "wtg2_speed": 0.005}


def test_emit_milp():
    r = run(SPEC1, "--plant", PLANT, "--emit", "milp", "--set", "schedule.horizon=0.2")
    assert r.exit_code == 0, r.stderr
    assert r.stdout.startswith("model ") and "subject to" in r.stdout and "wtg1.on[0]" in r.stdout


def test_infeasible_is_explained_with_spans_and_steps():
    r = run(SPEC2, "--plant", PLANT, "--set", "eps=-0.2")
    assert r.exit_code == 1
    assert "paper.stl:" in r.stderr and "requirement 'recovery' cannot hold" in r.stderr
    assert "clashes at step" in r.stderr


def test_bad_input_exits_2():
    r = run(SPEC1, "--plant", PLANT, "--margin", "lots")
    assert r.exit_code == 2
    r = run(SPEC1, "--plant", PLANT, "--cost-cap", "5")
    assert r.exit_code == 2 and "--maximize-robustness" in r.stderr
    r = run(SPEC1, "--plant", PLANT, "--set", "schedule.horizon=abc")
    assert r.exit_code == 2 and "Traceback" not in r.stderr


FAST = ("--set", "schedule.horizon=2", "--set", "schedule.ts=0.05")


def test_margin_mistakes_are_caught_before_solving():
    cases = {
        "nan": "expected a finite number", "inf": "expected a finite number",
        "nadr=0.1": "did you mean 'nadir'?", "=0.1": "no requirement name",
    }
    for value, message in cases.items():
        r = run(SPEC2, "--plant", PLANT, *FAST, "--margin", value)
        assert r.exit_code == 2 and message in r.stderr, (value, r.stderr)
        assert "solving" not in r.stderr
    r = run(SPEC2, "--plant", PLANT, *FAST, "--margin", "0.1", "--margin", "0.2")
    assert r.exit_code == 2 and "given twice" in r.stderr
    r = run(SPEC2, "--plant", PLANT, *FAST, "--margin", "0.1", "--verify", "afr", "--auto-margin")
    assert r.exit_code == 2 and "drop --margin" in r.stderr


def test_json_stays_valid_with_verify():
    r = run(SPEC2, "--plant", PLANT, *FAST, "--json", "--verify", "afr")
    assert r.exit_code == 0, r.stderr
    data = json.loads(r.stdout)  # the verdict table goes to stderr
    assert data["status"] == "optimal"
    assert "afr: holds" in r.stderr


def test_output_that_cannot_be_written_fails_before_solving(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    r = run(SPEC2, "--plant", PLANT, *FAST, "-o", str(blocker / "s.json"))
    assert r.exit_code == 2 and "is a file, not a folder" in r.stderr
    assert "solving" not in r.stderr and blocker.read_text() == "x"
    # A missing folder is created.
    r = run(SPEC2, "--plant", PLANT, *FAST, "-o", str(tmp_path / "new" / "s.json"))
    assert r.exit_code == 0 and json.loads((tmp_path / "new" / "s.json").read_text())["status"] == "optimal"


def test_emit_milp_with_output_and_misuse(tmp_path):
    out = tmp_path / "m.txt"
    r = run(SPEC2, "--plant", PLANT, *FAST, "--emit", "milp", "-o", str(out))
    assert r.exit_code == 0 and out.read_text().startswith("model ") and r.stdout == ""
    r = run(SPEC2, "--plant", PLANT, *FAST, "--emit", "milp", "--json")
    assert r.exit_code == 2 and "--emit milp" in r.stderr
    r = run(SPEC2, "--plant", PLANT, *FAST, "--margin-tol", "0.01")
    assert r.exit_code == 2 and "only applies with --auto-margin" in r.stderr


def test_tiny_time_limit_says_what_to_do():
    r = run(SPEC2, "--plant", PLANT, *FAST, "--time-limit", "1e-9")
    assert r.exit_code == 1
    assert "Traceback" not in r.stderr and ("larger --time-limit" in r.stderr or "timeout" in r.stdout)


def test_continuous_input_is_refused_before_solving():
    spec = str(ROOT / "specs" / "paper.stl")
    r = run(spec, "--plant", str(ROOT / "plants" / "linear_example.toml"))
    assert r.exit_code == 2
    assert "linear_example.toml: input[1]: error: input 'v' is continuous" in r.stderr
    assert "solving" not in r.stderr


def test_maximize_robustness_that_falls_short_exits_1_with_the_schedule(tmp_path):
    out = tmp_path / "s.json"
    r = run(SPEC2, "--plant", PLANT, *FAST, "--maximize-robustness", "--cost-cap", "5", "-o", str(out))
    assert r.exit_code == 1
    assert "the spec is not met: nadir" in r.stderr and "--cost-cap 5" in r.stderr
    assert json.loads(out.read_text())["mode"] == "max-robustness"  # the best schedule is still written
    r = run(SPEC2, "--plant", PLANT, *FAST, "--maximize-robustness", "--cost-cap", "100")
    assert r.exit_code == 0 and "not met" not in r.stderr


def test_cost_cap_must_be_a_finite_non_negative_number():
    for value in ("nan", "inf", "-5"):
        r = run(SPEC2, "--plant", PLANT, *FAST, "--maximize-robustness", "--cost-cap", value)
        assert r.exit_code == 2 and "--cost-cap" in r.stderr and "solving" not in r.stderr, value


def test_auto_margin_shows_solver_progress():
    # Each iteration is a full solve (minutes on long horizons): the user must see it move.
    r = run(SPEC2, "--plant", PLANT, *FAST, "--verify", "afr", "--auto-margin")
    assert r.exit_code == 0, r.stderr
    assert "iteration 1" in r.stderr and "incumbent" in r.stderr


def test_infeasible_json_names_margins_and_times():
    r = run(SPEC2, "--plant", PLANT, *FAST, "--margin", "0.1", "--json")
    assert r.exit_code == 1
    data = json.loads(r.stdout)
    assert data["status"] == "infeasible" and data["requirements"] == ["recovery"]
    assert data["margins"] == {"recovery": 0.1} and data["holds_without_margins"] is True
    a, b = data["windows"]["recovery"]
    assert data["windows_s"]["recovery"] == pytest.approx([a * 0.05, b * 0.05])


def test_infeasible_with_output_writes_the_status(tmp_path):
    out = tmp_path / "s.json"
    r = run(SPEC2, "--plant", PLANT, *FAST, "--set", "eps=-0.2", "-o", str(out))
    assert r.exit_code == 1
    from stlc.schedule import read_schedule

    s = read_schedule(out)
    assert s.status == "infeasible" and s.inputs == {} and s.model["variables"] > 0
    assert s.spec["params"] == {"eps": "-0.2"} and s.plant["sha256"]
    r = CliRunner().invoke(main, ["verify", str(out)])
    assert r.exit_code == 2 and "nothing to verify" in r.stderr


def test_compile_shows_a_window_cut_by_the_horizon() -> None:
    from click.testing import CliRunner

    from stlc.cli import main

    root = Path(__file__).resolve().parents[2]
    r = CliRunner().invoke(main, ["compile", str(root / "specs" / "paper.stl"), "--plant", str(root / "plants" / "microgrid.toml"),
                                  "--set", "ta=3", "--set", "schedule.horizon=2", "--set", "schedule.ts=0.05"])
    assert "W203" in r.output and "past the plant's horizon of 2 s" in r.output and "ta = 3 from --set" in r.output
