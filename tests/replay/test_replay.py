"""`stlc replay` end to end on the tests' day (tests/replay/data/tiny.toml: four rows of
conditions, three events, a 2 s horizon) on a 2-worker local cluster, checked against direct
compiles and verifications of the same points."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from stlc.cli import main

# Every replay task goes through the pipeline package and the plant's operating points (issues 12
# and 14); these tests run as soon as both are in the build.
pytest.importorskip("stlc.pipeline")
pytest.importorskip("stlc.plant.operating_point")

DATA = Path(__file__).parent / "data"
DAY = DATA / "tiny.toml"


@pytest.fixture(scope="module")
def replayed(tmp_path_factory):
    """The tests' day replayed once through the CLI: (output folder, CLI result)."""
    out = tmp_path_factory.mktemp("replay") / "out"
    res = CliRunner().invoke(main, ["replay", str(DAY), "-o", str(out), "--workers", "2"])
    return out, res


@pytest.fixture(scope="module")
def tables(replayed):
    import pandas as pd

    out, res = replayed
    assert res.exit_code == 0, res.output
    return pd.read_parquet(out / "events.parquet"), pd.read_parquet(out / "reschedules.parquet")


@pytest.fixture(scope="module")
def inputs():
    from stlc.replay.run import prepare

    return prepare(DAY)


def test_outputs(replayed, tables) -> None:
    out, res = replayed
    for name in ("events.parquet", "reschedules.parquet", "summary.json", "day.png", "events.png"):
        assert (out / name).stat().st_size > 0, name
    ev, rs = tables
    # 3 events x (2 policies + 2 baselines + fresh)
    assert len(ev) == 15
    assert sorted(set(ev["policy"])) == ["day-ahead", "drift", "every-20", "fresh", "no-support"]
    # drift: rows 0, 1 (wind moved 1.5 m/s), 2 (wind and wtg2 offline), 3 (wtg2 back); every-20: 0 and 2
    assert list(rs[rs.policy == "drift"]["clock"]) == ["00:00", "00:10", "00:20", "00:30"]
    assert list(rs[rs.policy == "every-20"]["clock"]) == ["00:00", "00:20"]
    assert list(rs[rs.policy == "day-ahead"]["clock"]) == ["00:00"]
    summary = json.loads((out / "summary.json").read_text())
    assert [p["policy"] for p in summary["policies"]] == ["drift", "every-20", "day-ahead", "no-support", "fresh"]
    assert "policies side by side" in res.output and "events: worst robustness" in res.output


def _row(ev, name, policy):
    r = ev[(ev.name == name) & (ev.policy == policy)]
    assert len(r) == 1
    return r.iloc[0]


def test_an_event_at_a_compile_reproduces_verify(tables, inputs, tmp_path) -> None:
    """The first event is at the first row's conditions with the worst-case step: its robustness
    under the schedule computed there is exactly what `stlc verify` gives for that schedule
    (the schedule.json the re-schedule table holds, which records the operating point's keys)."""
    from stlc import pipeline
    from stlc.replay.tasks import plant_at
    from stlc.schedule import read_schedule

    ev, rs = tables
    path = tmp_path / "schedule.json"
    path.write_text(rs[(rs.policy == "day-ahead")].iloc[0]["schedule"])
    res = CliRunner().invoke(main, ["verify", str(path), "--model", "nonlinear", "--json"])
    assert res.exit_code in (0, 1), res.output
    cli = json.loads(res.stdout)["models"]["nonlinear"]["requirements"]  # stdout: a warning may go to stderr
    plant = plant_at(inputs.plant, inputs.conditions.states[0])
    direct = pipeline.verify(inputs.spec, plant, read_schedule(path), "nonlinear")
    rob = {q: float(r.robustness) for q, r in direct.verification.verdicts["nonlinear"].monitor.requirements.items()}
    assert {q: cli[q]["robustness"] for q in rob} == rob  # the CLI's numbers, to the last bit
    for policy in ("day-ahead", "drift", "every-20", "fresh"):
        row = _row(ev, "at-first-compile", policy)
        assert row["schedule_age_min"] == 0.0
        for q, r in rob.items():
            assert row[f"rho.{q}"] == r, (policy, q)  # exactly, not approximately


def test_the_schedule_in_force_and_its_age(tables) -> None:
    ev, rs = tables
    # at 00:25 the drift policy's latest attempt is 00:20; every-20's too; day-ahead's 00:00
    assert _row(ev, "one-wtg", "day-ahead")["schedule_age_min"] == 25.0
    assert _row(ev, "one-wtg", "day-ahead")["schedule.wind_speed.wtg1"] == 10.0
    assert _row(ev, "one-wtg", "fresh")["wind_speed.wtg1"] == 8.0
    assert bool(_row(ev, "one-wtg", "fresh")["online.wtg2"]) is False


def test_a_failed_reschedule_keeps_the_previous_schedule(tables) -> None:
    """With wtg2 offline at 00:20 no schedule covers the 0.6 MW worst case: the drift policy keeps
    its 00:10 schedule, every-20 its 00:00 one, and the event at 00:25 runs those."""
    ev, rs = tables
    failed = rs[(rs.clock == "00:20")]
    assert set(failed["status"]) == {"infeasible"} and not failed["produced"].any() and failed["kept_previous"].all()
    assert _row(ev, "one-wtg", "drift")["schedule_age_min"] == 15.0  # 00:10's
    assert _row(ev, "one-wtg", "every-20")["schedule_age_min"] == 25.0  # 00:00's
    assert _row(ev, "one-wtg", "fresh")["schedule_min"] is None or np.isnan(_row(ev, "one-wtg", "fresh")["schedule_min"])


def test_each_reschedule_is_warm_started_from_the_schedule_in_force(tables) -> None:
    """drift's attempts each start from the one before (00:30's from 00:20's, which kept 00:10's
    schedule); the day's first compile from none; the CPU time is in the table."""
    _, rs = tables
    drift = rs[rs.policy == "drift"]
    keys = list(drift["key"])
    assert drift["warm_from"].isna().iloc[0]
    assert list(drift["warm_from"].iloc[1:]) == keys[:-1]
    assert (rs["cpu_s"] > 0).all()


def test_a_small_step_does_not_trigger(tables) -> None:
    ev, _ = tables
    rows = ev[ev.name == "small"]
    assert not rows["fired"].any()
    # no schedule is applied: every policy sees the unsupported response
    assert len(set(rows["worst"])) == 1 and len(set(rows["nadir_hz"])) == 1
    big = ev[ev.name == "at-first-compile"]
    assert big["fired"].all() and (big["t_trigger"] > 0).all()


def test_no_support_is_the_unsupported_response(tables, inputs) -> None:
    from stlc import pipeline
    from stlc.replay.tasks import plant_at

    ev, _ = tables
    state = inputs.conditions.states[0]
    plant = plant_at(inputs.plant, state, load_step=0.6)
    zeros = np.zeros((len(plant.input_names), plant.steps))
    direct = pipeline.verify(inputs.spec, plant, zeros, "nonlinear").verification.verdicts["nonlinear"]
    row = _row(ev, "at-first-compile", "no-support")
    assert row["nadir_hz"] == pytest.approx(float(np.min(direct.sim.signals["df"])), abs=1e-12)
    for q, r in direct.monitor.requirements.items():
        assert row[f"rho.{q}"] == float(r.robustness)


BAD_CASES = [
    ("tiny.csv", "00:10,8.5", "00:30,8.5", "tiny.csv:4:1: error: time 00:20 is not after the previous row's 00:30 "
                                           "(line 3)"),
    ("tiny.csv", "dg_p,", "dgp,", "tiny.csv:1:38: error: unknown column 'dgp'; did you mean 'dg_p'?"),
    ("tiny.csv", "11.0,11.0,0.9", "11.0,11.0,-0.9", "tiny.csv:5:17: error: dg_p: must not be negative, got -0.9"),
    ("tiny_events.csv", "00:35,0.05", "00:45,0.05", "tiny_events.csv:4:1: error: event small at 00:45 is outside the day"),
    # was: every policy's row of the event an error, once the day had run (exit 0)
    ("tiny_events.csv", "00:35,0.05", "00:35,1e300", "tiny_events.csv:4:1: error: event small: a load step of 1e+300 MW "
                                                     "is 2e+299 pu of the DG base (5 MVA), too large to compute with"),
    ("tiny.toml", "every = 20", "every = 0", "tiny.toml: policy[1].every: error: must be positive, got 0"),
    ("tiny.toml", '"schedule.horizon" = 2.0', '"schedule.horizn" = 2.0', "schedule.horizn"),
]


@pytest.mark.parametrize(("name", "old", "new", "expected"), BAD_CASES)
def test_bad_input_is_refused_before_any_work(tmp_path, name, old, new, expected) -> None:
    for f in DATA.iterdir():
        shutil.copy(f, tmp_path / f.name)
    day = tmp_path / "tiny.toml"
    day.write_text(day.read_text().replace("../../../", str(Path(__file__).parents[2]) + "/"))
    target = tmp_path / name
    text = target.read_text()
    assert old in text
    target.write_text(text.replace(old, new))
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["replay", str(day), "-o", str(out)])
    assert res.exit_code == 2, res.output
    assert expected in res.output
    assert "Traceback" not in res.output
    assert "compiles and" not in res.output  # no cluster was started
    assert not out.exists() or not any(out.iterdir())
