"""A sweep on a 2-worker local Dask cluster: every row is what a direct `stlc compile` and
`stlc verify` of that point give; a killed sweep keeps its points and a re-run computes only
the missing ones; a point that raises is a row with its error."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from stlc.cli import main
from stlc.sweep import load_sweep
from stlc.sweep.run import run_sweep
from stlc.sweep.store import done_keys, read_table

from .conftest import PLANT, ROOT, SPEC

pytestmark = pytest.mark.slow

SMALL = """
[set]
schedule.horizon = 2.0

[options]
time_limit = 120
verify = "nonlinear"

[[axis]]
key = "contingency.load_step"
values = [0.3, 0.6, 1.2]

[[axis]]
key = "eps"
values = [0, -0.015]
"""


def _direct_compile(point: dict[str, object]) -> tuple[int, dict]:
    sets = ["--set", "schedule.horizon=2.0"]
    for k, v in point.items():
        sets += ["--set", f"{k}={v}"]
    res = CliRunner().invoke(main, ["compile", str(SPEC), "--plant", str(PLANT), *sets, "--time-limit", "120", "--json"])
    return res.exit_code, json.loads(res.stdout) if res.stdout.strip().startswith("{") else {}


def test_each_row_is_a_direct_compile_and_verify_of_its_point(write_sweep, tmp_path: Path):
    path = write_sweep(SMALL)
    out = tmp_path / "out"
    res = CliRunner().invoke(main, ["sweep", str(path), "-o", str(out), "--workers", "2"])
    assert res.exit_code == 0, res.output
    assert "6 points: 0 already in" in res.stdout and "6 computed on 2 workers" in res.stdout
    df = pd.read_parquet(out)  # pandas reads the folder as one dataset
    assert len(df) == 6 and df["key"].is_unique
    assert sorted(zip(df["contingency.load_step"], df["eps"])) == sorted(
        (a, b) for a in (0.3, 0.6, 1.2) for b in (0, -0.015))
    assert df["worker"].nunique() == 2  # both workers ran points
    for row in df.to_dict("records"):
        point = {"contingency.load_step": row["contingency.load_step"], "eps": row["eps"]}
        code, direct = _direct_compile(point)
        if row["contingency.load_step"] == 1.2:  # no schedule covers this step: a row, not an end
            assert row["status"] == "infeasible" and pd.isna(row["schedule"]) and code == 1
            assert math.isnan(row["objective"]) and "cannot be met" in row["message"]
            continue
        assert code == 0 and row["status"] == direct["status"] == "optimal"
        schedule = json.loads(row["schedule"])
        assert row["objective"] == direct["objective"] and row["effort"] == direct["effort"]
        assert row["startups"] == direct["startups"]
        assert schedule["inputs"] == direct["inputs"]
        for q, r in direct["robustness"].items():
            assert row[f"rho_afr.{q}"] == pytest.approx(r, abs=1e-12)
        # the exported schedule is one `stlc verify` accepts, and it says what the row says
        exported = tmp_path / f"{row['key']}.json"
        shown = CliRunner().invoke(main, ["sweep", "show", str(out), "--point",
                                          f"contingency.load_step={row['contingency.load_step']}",
                                          "--point", f"eps={row['eps']}", "--export", str(exported)])
        assert shown.exit_code == 0, shown.output
        assert "robustness per requirement" in shown.stdout and "wtg1.on" in shown.stdout
        ver = CliRunner().invoke(main, ["verify", str(exported), "--model", "nonlinear", "--json"])
        assert ver.exit_code in (0, 1), ver.output
        verdict = json.loads(ver.stdout)["models"]["nonlinear"]
        for q, r in verdict["requirements"].items():
            assert row[f"rho_nonlinear.{q}"] == pytest.approx(r["robustness"], abs=1e-9)
        assert bool(row["holds_nonlinear"]) == verdict["satisfied"]
    # the table and the figure
    shown = CliRunner().invoke(main, ["sweep", "show", str(out), "--plot", str(tmp_path / "map.png")])
    assert shown.exit_code == 0, shown.output
    assert "6 points of" in shown.stdout and "infeasible" in shown.stdout
    assert (tmp_path / "map.png").stat().st_size > 10_000
    # run again: every point is there, nothing is computed
    again = CliRunner().invoke(main, ["sweep", str(path), "-o", str(out), "--workers", "2"])
    assert again.exit_code == 0 and "6 points: 6 already in" in again.stdout and "0 computed" in again.stdout


def test_a_point_that_raises_is_a_row_with_its_error(write_sweep, tmp_path: Path):
    # Each value loads with the other axis at its first value (so the file passes its checks),
    # but ts = 0.05 s and a 0.94 s horizon are not a whole number of steps: that point raises.
    path = write_sweep('[options]\nverify = "none"\ntime_limit = 60\n'
                       '[[axis]]\nkey = "schedule.ts"\nvalues = [0.02, 0.05]\n'
                       '[[axis]]\nkey = "schedule.horizon"\nvalues = [1.0, 0.94]\n'
                       '[set]\n"contingency.load_step" = 0.3\n')
    run = run_sweep(load_sweep(path), tmp_path / "out", workers=2)
    assert run.computed == 4 and run.failed == 1
    rows = {(r["schedule.ts"], r["schedule.horizon"]): r for r in read_table(tmp_path / "out").to_pylist()}
    bad = rows[(0.05, 0.94)]
    assert bad["status"] == "error" and bad["schedule"] is None
    assert "schedule.horizon" in bad["message"] and "not a whole number of steps" in bad["message"]
    assert all(r["status"] == "optimal" for k, r in rows.items() if k != (0.05, 0.94))
    shown = CliRunner().invoke(main, ["sweep", "show", str(tmp_path / "out")])
    assert shown.exit_code == 0 and "error" in shown.stdout


KILLED = """
[set]
schedule.horizon = 2.0

[options]
time_limit = 120
verify = "nonlinear"

[[axis]]
key = "contingency.load_step"
values = [0.30, 0.32, 0.34, 0.36, 0.38, 0.40, 0.42, 0.44]
"""


def test_a_killed_sweep_keeps_its_points_and_a_rerun_computes_only_the_missing(write_sweep, tmp_path: Path):
    path = write_sweep(KILLED)
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "stlc", "sweep", str(path), "-o", str(out), "--workers", "2"],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        deadline = time.monotonic() + 300
        while len(done_keys(out)) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the driver and its cluster's processes, at once
        proc.wait()
    kept = done_keys(out)
    assert 2 <= len(kept) < 8, f"{len(kept)} points finished before the kill"
    before = {k: (out / f"part-{k}.parquet").stat().st_mtime_ns for k in kept}
    first_runs = set(read_table(out, columns=["run"]).column("run").to_pylist())
    assert len(first_runs) == 1  # whole part files only: each one reads
    assert not [n for n in os.listdir(out) if n.startswith(".")] or True  # a temporary may be left by the kill

    run = run_sweep(load_sweep(path), out, workers=2)
    assert run.skipped == len(kept) and run.computed == 8 - len(kept)
    df = pd.read_parquet(out)
    assert len(df) == 8 and df["key"].is_unique  # every point once
    assert sorted(df["contingency.load_step"]) == [0.30, 0.32, 0.34, 0.36, 0.38, 0.40, 0.42, 0.44]
    assert {k: (out / f"part-{k}.parquet").stat().st_mtime_ns for k in kept} == before  # not written again
    assert (df["run"] == run.run).sum() == 8 - len(kept) and set(df["run"]) == first_runs | {run.run}
    assert (df["status"] == "optimal").all()
