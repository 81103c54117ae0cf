"""The sweep file: what it reads, and the key-path errors of a bad one, before any work."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from stlc.cli import main
from stlc.sweep import SweepError, load_sweep, point_key
from stlc.sweep.point import check_axes, overrides, requirement_names

GRID = """
[set]
schedule.horizon = 2.0
"wtg[1].support" = -0.05

[options]
time_limit = 5
verify = "none"

[[axis]]
key = "contingency.load_step"
start = 0.4
stop = 0.9
step = 0.1

[[axis]]
key = "eps"
values = [0, -0.015]
"""


def test_a_grid_is_every_combination_with_values_as_typed(write_sweep):
    s = load_sweep(write_sweep(GRID))
    assert s.axes[0].values == (0.4, 0.5, 0.6, 0.7, 0.8, 0.9)  # 0.4 + 3 * 0.1 is 0.7 here, not 0.7000000000000001
    assert s.n_points == 12 and len(list(s.points())) == 12
    assert list(s.points())[:2] == [(("contingency.load_step", 0.4), ("eps", 0)),
                                    (("contingency.load_step", 0.4), ("eps", -0.015))]
    assert dict(s.fixed) == {"schedule.horizon": 2.0, "wtg[1].support": -0.05}
    assert s.options.time_limit_s == 5 and s.options.verify == "none"
    params, keys = overrides(s.fixed, next(s.points()))
    assert params == {"eps": "0"}
    assert keys == {"schedule.horizon": "2.0", "wtg[1].support": "-0.05", "contingency.load_step": "0.4"}
    assert requirement_names(s) == ("nadir", "wtg1_speed", "wtg2_speed", "recovery")
    check_axes(s)  # every value loads


def test_num_ranges_and_listed_points(write_sweep):
    s = load_sweep(write_sweep('[[axis]]\nkey = "contingency.load_step"\nstart = 0.4\nstop = 0.6\nnum = 5\n'))
    assert s.axes[0].values == (0.4, 0.45, 0.5, 0.55, 0.6)
    s = load_sweep(write_sweep('points = [[0.5, 0], [0.7, -0.015]]\n[[axis]]\nkey = "contingency.load_step"\n'
                               '[[axis]]\nkey = "eps"\n'))
    assert list(s.points()) == [(("contingency.load_step", 0.5), ("eps", 0)),
                                (("contingency.load_step", 0.7), ("eps", -0.015))]
    check_axes(s)


def test_point_keys_are_content_hashes(write_sweep, tmp_path: Path):
    a = load_sweep(write_sweep(GRID))
    p = next(a.points())
    assert point_key(a.base_hash, p) == point_key(a.base_hash, tuple(reversed(p)))  # axis order: no matter
    assert point_key(a.base_hash, (("eps", 0),)) == point_key(a.base_hash, (("eps", 0.0),))
    assert point_key(a.base_hash, (("eps", 0),)) != point_key(a.base_hash, (("eps", -0.015),))
    b = load_sweep(write_sweep(GRID.replace("time_limit = 5", "time_limit = 6"), "b.toml"))
    assert a.base_hash != b.base_hash  # the options are part of what a row is the answer to
    spec = tmp_path / "paper.stl"
    spec.write_text(a.spec_text + "\n# a comment\n", encoding="utf-8")
    c = load_sweep(write_sweep(GRID, "c.toml").parent / "c.toml")
    assert c.base_hash == a.base_hash
    text = (tmp_path / "c.toml").read_text().replace(f'spec = "{a.spec_path}"', f'spec = "{spec}"')
    (tmp_path / "c.toml").write_text(text)
    assert load_sweep(tmp_path / "c.toml").base_hash != a.base_hash  # another spec text, other keys


@pytest.mark.parametrize(("body", "where", "what"), [
    ("[[axis]]\nkey = \"eps\"\nvalues = [0]\nvalue = 1\n", "axis[0].value", "unknown key 'value'"),
    ("[[axis]]\nkey = \"eps\"\n", "axis[0].values", "give the axis its values"),
    ("[[axis]]\nkey = \"eps\"\nvalues = []\n", "axis[0].values", "non-empty"),
    ("[[axis]]\nkey = \"eps\"\nvalues = [0, \"a\"]\n", "axis[0].values", "one kind of value"),
    ("[[axis]]\nkey = \"eps\"\nvalues = [0, 0.0]\n", "axis[0].values", "given twice"),
    ("[[axis]]\nkey = \"eps\"\nvalues = [0, nan]\n", "axis[0].values[1]", "finite"),
    ("[[axis]]\nkey = \"eps\"\nstart = 0\nstop = 1\nstep = -0.1\n", "axis[0].step", "never goes"),
    ("[[axis]]\nkey = \"eps\"\nstart = 0\nstop = 1\n", "axis[0].step", "either `step` or `num`"),
    ("[[axis]]\nkey = \"wtg.1.x\"\nvalues = [0]\n", "axis[0].key", "malformed plant key"),
    ("[[axis]]\nkey = \"status\"\nvalues = [0]\n", "axis[0].key", "results column"),
    ("[[axis]]\nkey = \"eps\"\nvalues = [0]\n[[axis]]\nkey = \"eps\"\nvalues = [1]\n", "axis[1].key", "twice"),
    ("[options]\ntime_limt = 3\n[[axis]]\nkey = \"eps\"\nvalues = [0]\n", "options.time_limt", "did you mean 'time_limit'"),
    ("[options]\nverify = \"nonlinar\"\n[[axis]]\nkey = \"eps\"\nvalues = [0]\n", "options.verify", "did you mean 'nonlinear'"),
    ("[options]\nverify = \"none\"\nauto_margin = true\n[[axis]]\nkey = \"eps\"\nvalues = [0]\n",
     "options.auto_margin", "needs verify"),
    ("[options]\ntime_limit = 0\n[[axis]]\nkey = \"eps\"\nvalues = [0]\n", "options.time_limit", "positive"),
    ("points = [[0.5]]\n[[axis]]\nkey = \"eps\"\n[[axis]]\nkey = \"contingency.load_step\"\n", "points[0]",
     "2 values"),
    ("points = [[0.5], [0.5]]\n[[axis]]\nkey = \"eps\"\n", "points[1]", "same point as points[0]"),
    ("[[axis]]\nkey = \"eps\"\nvalues = [0]\n[set]\neps = 1\n", "axis[0].key", "an axis and in [set]"),
    ("", "axis", "at least one [[axis]]"),
])
def test_bad_sweep_files_get_key_path_errors(write_sweep, body, where, what):
    path = write_sweep(body)
    with pytest.raises(SweepError) as exc:
        load_sweep(path)
    assert f"{path}: {where}: error: " in str(exc.value) and what in str(exc.value), str(exc.value)


@pytest.mark.parametrize(("body", "where", "what"), [
    # each value is tried on the real loaders: a plant key's value, a misspelt key, a spec param's value
    ("[[axis]]\nkey = \"contingency.load_step\"\nvalues = [\"abc\"]\n", "axis[0].values[0]", "expected a number"),
    ("[[axis]]\nkey = \"contingency.lod_step\"\nvalues = [0.5]\n", "axis[0].values[0]", "did you mean 'load_step'"),
    ("[[axis]]\nkey = \"schedule.ts\"\nvalues = [0.02, 0.03]\n", "axis[0].values[1]", "whole number of steps"),
    ("[[axis]]\nkey = \"epz\"\nvalues = [0.5]\n", "axis[0].values[0]", "epz"),
    ("[[axis]]\nkey = \"wtg[2].support\"\nvalues = [0.5]\n", "axis[0].values[0]", "out of range"),
    # the bad value is a later axis's first: it is named, not the first axis (was axis[0].values[0])
    ("[[axis]]\nkey = \"contingency.load_step\"\nvalues = [0.5, 0.6]\n[[axis]]\nkey = \"eps\"\nvalues = [\"a\"]\n",
     "axis[1].values[0]", "eps=a"),
    ("[[axis]]\nkey = \"eps\"\nvalues = [0, -0.01]\n[[axis]]\nkey = \"contingency.lod_step\"\nvalues = [0.5]\n",
     "axis[1].values[0]", "did you mean 'load_step'"),
])
def test_every_axis_value_is_checked_before_any_work(write_sweep, body, where, what):
    path = write_sweep(body)
    with pytest.raises(SweepError) as exc:
        check_axes(load_sweep(path))
    assert f"{path}: {where}: error: " in str(exc.value) and what in str(exc.value), str(exc.value)


def test_the_cli_refuses_a_bad_sweep_file_before_any_work(write_sweep, tmp_path: Path):
    path = write_sweep("[[axis]]\nkey = \"contingency.load_step\"\nvalues = [0.5, true]\n")
    res = CliRunner().invoke(main, ["sweep", str(path), "-o", str(tmp_path / "out")])
    assert res.exit_code == 2, res.output
    assert f"{path}: axis[0].values: error: an axis holds one kind of value" in res.output
    assert "Traceback" not in res.output
    assert not (tmp_path / "out").exists()  # nothing was started, not even the results folder
    bad = tmp_path / "bad.toml"
    bad.write_text("spec = \n")
    res = CliRunner().invoke(main, ["sweep", str(bad), "-o", str(tmp_path / "out")])
    assert res.exit_code == 2 and f"{bad}:1:8: error: invalid TOML" in res.output and "^" in res.output, res.output


def test_stlc_help_does_not_import_dask():
    import subprocess
    import sys

    code = ("import sys; from click.testing import CliRunner; from stlc.cli import main; "
            "r = CliRunner().invoke(main, ['--help']); assert 'sweep' in r.output; "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed', 'pyarrow')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parents[2])
    assert out.stdout.strip() == "[]"


@pytest.mark.parametrize(("body", "where", "what"), [
    ('[options]\nverify = "none"\nverify_params = { eps = 0 }\n', "options.verify_params", "needs a verifying model"),
    ('[options]\nverify_params = { "a.b" = 0 }\n', "options.verify_params.a.b", "not a spec param name"),
])
def test_bad_verify_params(write_sweep, body, where, what):
    path = write_sweep(body + '[[axis]]\nkey = "eps"\nvalues = [0]\n')
    with pytest.raises(SweepError) as exc:
        load_sweep(path)
    assert f"{path}: {where}: error: " in str(exc.value) and what in str(exc.value), str(exc.value)


def test_a_verify_param_the_spec_lacks_is_refused_before_any_work(write_sweep):
    path = write_sweep('[options]\nverify_params = { epsilon = 0 }\n[[axis]]\nkey = "eps"\nvalues = [0]\n')
    with pytest.raises(SweepError) as exc:
        requirement_names(load_sweep(path))
    assert "epsilon" in str(exc.value) and "verify_params" in str(exc.value)


def test_verify_params_judge_the_schedule_against_the_spec_as_written(write_sweep):
    """eps = -0.015 tightens the compile's recovery threshold; with verify_params eps = 0 the
    nonlinear model judges the same schedule against 0.45 Hz, as `stlc verify --set eps=0`."""
    from stlc.sweep import evaluate_point
    from stlc.sweep.point import tasks

    body = ('[set]\nschedule.horizon = 2.0\n"contingency.load_step" = 0.3\n[options]\n{vp}'
            '[[axis]]\nkey = "eps"\nvalues = [-0.015]\n')
    plain = evaluate_point(tasks(load_sweep(write_sweep(body.format(vp=""), "a.toml")))[0])
    judged = evaluate_point(tasks(load_sweep(write_sweep(body.format(vp="verify_params = { eps = 0 }\n"),
                                                         "b.toml")))[0])
    assert plain["status"] == judged["status"] == "optimal"
    assert json.loads(plain["schedule"])["inputs"] == json.loads(judged["schedule"])["inputs"]
    # both sides of recovery's implication are distances to the threshold, which moves by 0.015 Hz
    assert judged["rho_nonlinear.recovery"] == pytest.approx(plain["rho_nonlinear.recovery"] + 0.015, abs=1e-9)
    assert judged["rho_nonlinear.nadir"] == plain["rho_nonlinear.nadir"]
    assert judged["rho_afr.recovery"] == plain["rho_afr.recovery"]  # the compile's own prediction, unchanged
