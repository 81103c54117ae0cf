"""`stlc sweep show` on a results folder written row by row (no solver: the rows are made here)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from stlc.cli import main
from stlc.sweep import load_sweep
from stlc.sweep.file import SweepError
from stlc.sweep.point import tasks
from stlc.sweep.store import done_keys, open_results, read_table, schema, write_row

REQS = ("nadir", "wtg1_speed", "wtg2_speed", "recovery")
BODY = """
[[axis]]
key = "contingency.load_step"
values = [0.5, 0.7, 0.9]
[[axis]]
key = "eps"
values = [0, -0.015]
[[axis]]
key = "objective.startup"
values = [5, 10, 15, 20, 25, 30, 35]
"""


@pytest.fixture
def results(write_sweep, tmp_path: Path) -> Path:
    sweep = load_sweep(write_sweep(BODY))
    sch = schema(sweep, REQS)
    out = tmp_path / "out"
    open_results(out, sweep, REQS, sch)
    for t in tasks(sweep):
        p = dict(t.point)
        ok = p["contingency.load_step"] < 0.9
        row = {"key": t.key, "run": "r1", **p, "status": "optimal" if ok else "infeasible",
               "message": "" if ok else "no schedule", "objective": 100 * p["contingency.load_step"] if ok else None,
               "finished_at": time.time(), **{f"rho_afr.{q}": 0.01 for q in REQS},
               **{f"rho_nonlinear.{q}": 0.02 - p["contingency.load_step"] / 20 for q in REQS},
               "holds_nonlinear": ok and p["contingency.load_step"] < 0.6,
               "schedule": json.dumps({"status": "optimal"}) if ok else None}
        write_row(out, row, sch)
    return out


def test_rows_read_back_with_their_types(results: Path):
    df = pd.read_parquet(results)
    assert len(df) == 42 and df["key"].is_unique and len(done_keys(results)) == 42
    assert str(df["objective.startup"].dtype) == "int64" and str(df["eps"].dtype) == "float64"
    assert set(df["status"]) == {"optimal", "infeasible"}
    assert df.loc[df["status"] == "infeasible", "objective"].isna().all()


def test_show_the_table_and_filter_by_axis_values(results: Path):
    r = CliRunner().invoke(main, ["sweep", "show", str(results), "--point", "contingency.load_step=0.9",
                                  "--point", "objective.startup=10"])
    assert r.exit_code == 0, r.output
    assert "2 points of" in r.stdout and r.stdout.count("infeasible") == 2
    r = CliRunner().invoke(main, ["sweep", "show", str(results), "--point", "eps=0", "--point", "objective.startup=5",
                                  "--point", "contingency.load_step=0.9"])
    assert r.exit_code == 0 and "status infeasible: no schedule" in r.stdout  # one point: what it is


@pytest.mark.parametrize(("args", "what"), [
    (["--point", "eps"], "expected KEY=VALUE"),
    (["--point", "epz=0"], "did you mean 'eps'"),
    (["--point", "eps=0.5"], "no point of"),
    (["--export", "x.json"], "42 points match"),
    (["--point", "eps=0", "--point", "objective.startup=5", "--point", "contingency.load_step=0.9", "--export",
      "x.json"], "has no schedule"),
    (["--plot", "x.png"], "fix it with --point"),  # three varying axes: 7 panel rows is too many
    (["--plot", "x.gif"], ".png, .svg or .pdf"),
    (["--plot", "x.png", "--x", "epz"], "did you mean 'eps'"),
])
def test_show_refuses_what_it_cannot_do(results: Path, tmp_path: Path, args, what):
    args = [str(tmp_path / a) if a.endswith((".json", ".png", ".gif")) else a for a in args]
    r = CliRunner().invoke(main, ["sweep", "show", str(results), *args])
    assert r.exit_code == 2 and what in r.output and "Traceback" not in r.output, r.output
    assert not list(tmp_path.glob("x.*"))


def test_plots_over_two_axes_with_a_panel_row_per_value_of_the_third(results: Path, tmp_path: Path):
    r = CliRunner().invoke(main, ["sweep", "show", str(results), "--plot", str(tmp_path / "m.png"),
                                  "--x", "objective.startup", "--y", "contingency.load_step", "--point", "eps=0"])
    assert r.exit_code == 0, r.output
    assert (tmp_path / "m.png").stat().st_size > 10_000
    r = CliRunner().invoke(main, ["sweep", "show", str(results), "--plot", str(tmp_path / "c.svg"),
                                  "--point", "eps=0", "--point", "objective.startup=5"])  # one axis left: curves
    assert r.exit_code == 0 and (tmp_path / "c.svg").read_text().startswith("<?xml")


def test_a_folder_of_another_sweep_is_refused(results: Path, write_sweep):
    other = load_sweep(write_sweep(BODY + '[options]\ntime_limit = 7\n', "other.toml"))
    with pytest.raises(SweepError, match="another sweep"):
        open_results(results, other, REQS, schema(other, REQS))
    assert len(read_table(results)) == 42
    r = CliRunner().invoke(main, ["sweep", "show", str(results.parent)])
    assert r.exit_code == 2 and "not a sweep results folder" in r.output


def test_other_files_and_folders_in_the_results_are_not_rows(results: Path):
    """pyarrow read every file of the folder: a notes.txt beside the parts was a traceback."""
    (results / "notes.txt").write_text("run on the lab cluster\n")
    (results / "part-0000.parquet").mkdir()  # a folder of a part's name is no point either
    r = CliRunner().invoke(main, ["sweep", "show", str(results)])
    assert r.exit_code == 0, r.output
    assert len(read_table(results)) == 42 and len(done_keys(results)) == 42


@pytest.mark.parametrize("damage", ["truncated", "empty"])
def test_a_damaged_part_is_named(results: Path, damage: str):
    part = sorted(results.glob("part-*.parquet"))[3]
    part.write_bytes(part.read_bytes()[:200] if damage == "truncated" else b"")
    r = CliRunner().invoke(main, ["sweep", "show", str(results)])
    assert r.exit_code == 2 and "Traceback" not in r.output, r.output
    assert f"{part}: error: not a readable Parquet part" in r.output and "delete it" in r.output
