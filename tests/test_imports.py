"""Each command imports only what it uses (issue 19): scipy, OR-Tools (and CP-SAT's pandas)
and matplotlib cost 0.3-1 s each to import, more than the work of `stlc --help`, `stlc lint`
or a `stlc monitor` run. Run in a fresh interpreter, since this one has imported everything."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("scipy", "ortools", "matplotlib", "pandas", "pyarrow", "numpy", "lark", "rich", "regex")
PROBE = """
import json, sys
heavy = set(json.loads(sys.argv[2]))
sys.argv = ["stlc", *json.loads(sys.argv[1])]
code = 0
from stlc.cli import main
try:
    main()
except SystemExit as exc:
    code = exc.code
print(json.dumps({"code": code, "loaded": sorted({m.split(".")[0] for m in sys.modules} & heavy),
                  "stlc": sorted(m for m in sys.modules if m.startswith("stlc.")), "modules": sorted(sys.modules)}))
"""


def loaded(*args: str | Path, key: str = "loaded", cache: Path | None = None) -> set[str]:
    """The heavy top-level packages `stlc ARGS` imported (it must exit 0 or 1); key="stlc": its
    own modules, key="modules": every module; `cache`: the STLC_CACHE_DIR to run it with."""
    env = None if cache is None else dict(os.environ, STLC_CACHE_DIR=str(cache))
    res = subprocess.run([sys.executable, "-c", PROBE, json.dumps([str(a) for a in args]), json.dumps(HEAVY)],
                         capture_output=True, text=True, cwd=ROOT, timeout=300, env=env)
    assert res.returncode == 0, res.stderr
    report = json.loads(res.stdout.strip().splitlines()[-1])
    assert report["code"] in (0, 1, None), res.stderr
    return set(report[key])


def test_help_and_lint_import_none_of_them():
    # listing the commands imports none of them: not even numpy, the DSL's lark or rich
    assert loaded("--help") == set()
    # on a pipe the summary line has no colour to give: plain text, no rich
    assert loaded("lint", ROOT / "specs" / "paper.stl") <= {"numpy", "lark"}
    assert loaded("fmt", ROOT / "specs" / "paper.stl") <= {"numpy", "lark", "rich"}


def test_the_listed_summaries_are_the_commands_own():
    """`stlc --help` lists COMMANDS' summaries without importing the commands: they must be the
    first lines of the commands' docstrings, and every registered command must be listed."""
    import importlib

    import click

    from stlc.cli import COMMANDS, main

    for module, _ in COMMANDS.values():
        importlib.import_module(module)
    assert set(main.commands) == set(COMMANDS)
    for name, (module, summary) in COMMANDS.items():
        cmd = main.commands[name]
        assert cmd.callback is not None and cmd.callback.__module__ == module, name
        assert click.utils.make_default_short_help(summary, 200) == cmd.get_short_help_str(200), name


@pytest.mark.parametrize("suffix", [".npz", ".csv"])
def test_monitor_loads_no_solver_scipy_pandas_or_matplotlib(tmp_path, suffix):
    t = np.arange(1000) * 0.02
    df = 0.3 * np.exp(-t) * np.sin(3 * t)
    path = tmp_path / f"trace{suffix}"
    if suffix == ".npz":
        np.savez(path, t=t, df=df)
    else:
        path.write_text("t,df\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(t.tolist(), df.tolist(), strict=True)))
    spec = tmp_path / "s.stl"
    spec.write_text("requirement nadir: always |df| <= 0.5 Hz\n")
    # a CSV this small is numpy's to parse (csvfile.SMALL_BYTES); nothing else heavy
    assert loaded("monitor", spec, path) - {"numpy", "lark", "rich"} == set()
    # --json prints no table: the consoles are made at their first use (stlc.cli.common)
    assert loaded("monitor", spec, path, "--json") - {"numpy", "lark"} == set()


def test_a_spec_monitored_before_loads_no_lark_nor_openssl(tmp_path):
    """The second `stlc monitor` of a spec reads its parsed tree from the cache folder
    (stlc.dsl.ast_cache): no lark, no parser; the spec's sha256 is CPython's own (stlc.digest),
    not OpenSSL's through hashlib."""
    t = np.arange(1000) * 0.02
    path = tmp_path / "trace.npz"
    np.savez(path, t=t, df=0.3 * np.exp(-t) * np.sin(3 * t))
    spec = tmp_path / "s.stl"
    spec.write_text("requirement nadir: always |df| <= 0.5 Hz\n")
    cache = tmp_path / "cache"
    first = loaded("monitor", spec, path, "--json", cache=cache, key="modules")
    assert "lark" in first
    again = loaded("monitor", spec, path, "--json", cache=cache, key="modules")
    assert {m.split(".")[0] for m in again} & set(HEAVY) == {"numpy"}
    assert not again & {"lark", "hashlib", "_hashlib", "logging", "stlc.dsl.parse", "stlc.dsl.grammar"}, again


def test_a_large_csv_is_read_by_pyarrow(tmp_path):
    from stlc.monitor.readers.csvfile import SMALL_BYTES

    t = np.arange(SMALL_BYTES // 20) * 0.02
    rows = "".join(f"{a!r},{b!r}\n" for a, b in zip(t.tolist(), (0.3 * np.sin(t)).tolist(), strict=True))
    assert len(rows) > SMALL_BYTES
    path = tmp_path / "long.csv"
    path.write_text("t,df\n" + rows)
    spec = tmp_path / "s.stl"
    spec.write_text("requirement nadir: always |df| <= 0.5 Hz\n")
    assert loaded("monitor", spec, path, "--json") - {"numpy", "lark"} == {"pyarrow"}


def test_a_long_trace_on_a_pipe_draws_no_progress_bar(tmp_path):
    """From PROGRESS_SAMPLES on, the monitor shows a progress bar, on a terminal: on a pipe a
    transient bar leaves nothing, so it is not made, and rich is not imported for it."""
    from stlc.cli.monitor import PROGRESS_SAMPLES

    t = np.arange(PROGRESS_SAMPLES + 10) * 0.02
    path = tmp_path / "long.npz"
    np.savez(path, t=t, df=0.3 * np.sin(t))
    spec = tmp_path / "s.stl"
    spec.write_text("requirement nadir: always |df| <= 0.5 Hz\n")
    assert "rich" not in loaded("monitor", spec, path, "--json")


def test_lark_is_imported_without_regex():
    """lark imports the optional `regex` package (15-20 ms) only for an option stlc does not use;
    stlc.dsl.lark_import hides it while lark loads, and leaves it importable afterwards."""
    assert "regex" not in loaded("lint", ROOT / "specs" / "paper.stl")
    res = subprocess.run([sys.executable, "-c", "import stlc.dsl.parse, sys; assert 'regex' not in sys.modules; "
                          "import lark.utils; assert not lark.utils._has_regex; import regex"],
                         capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr


def test_compile_with_highs_and_no_plot_loads_neither_pandas_nor_matplotlib(tmp_path):
    modules = loaded("compile", ROOT / "specs" / "paper_no_tls.stl", "--plant", ROOT / "plants" / "microgrid.toml",
                     "-o", tmp_path / "s.json", key="modules")
    got = {m.split(".")[0] for m in modules} & set(HEAVY)
    assert "ortools" in got  # the solve did happen
    # nor scipy: the plant's exponential is stlc.plant.discretize.expm
    assert not got & {"pandas", "matplotlib", "pyarrow", "scipy"}, got
    # MathOpt's core and protos only, not its Python modelling layer (stlc.solve.mathopt builds
    # the proto itself; the initialiser it would take from there is an empty proto)
    assert not {m for m in modules if m.startswith("ortools.math_opt.python")}, modules
    # the spec's and the plant's sha256 are CPython's own (stlc.digest); a spec parsed before
    # (stlc.dsl.ast_cache) loads no lark, which would import hashlib: OpenSSL is not loaded
    cache = tmp_path / "cache"
    args = ("compile", ROOT / "specs" / "paper_no_tls.stl", "--plant", ROOT / "plants" / "microgrid.toml",
            "-o", tmp_path / "s.json")
    assert "lark" in loaded(*args, cache=cache, key="modules")
    again = loaded(*args, cache=cache, key="modules")
    assert not {"hashlib", "_hashlib", "lark"} & again, sorted(again)


def test_a_feasible_compile_imports_neither_explain_nor_margin(tmp_path):
    """What an infeasible spec (explain) and --auto-margin (margin) run is imported when they run."""
    got = loaded("compile", ROOT / "specs" / "paper_no_tls.stl", "--plant", ROOT / "plants" / "microgrid.toml",
                 "-o", tmp_path / "s.json", key="stlc")
    assert "stlc.pipeline.compiler" in got
    assert not got & {"stlc.pipeline.explain", "stlc.pipeline.margin", "stlc.cli.margin_table"}, got


def test_a_monitor_report_loads_no_matplotlib(tmp_path):
    """The monitor report's figure is SVG text (stlc.report.svgplot): a long recording's report
    costs no matplotlib import (about 1 s of CPU) beyond the monitor."""
    t = np.arange(1000) * 0.02
    path = tmp_path / "trace.npz"
    np.savez(path, t=t, df=-0.7 * np.sin(np.pi * t / 20.0))
    spec = tmp_path / "s.stl"
    spec.write_text("requirement nadir: always |df| <= 0.5 Hz\n")
    assert loaded("monitor", spec, path, "--report", tmp_path / "r.html") - {"numpy", "lark", "rich"} == set()
    page = (tmp_path / "r.html").read_text(encoding="utf-8")
    assert page.count("<svg") == 1 and "nadir fails" in page


def test_a_compile_without_verify_imports_no_nonlinear_model_dfig_or_live_display(tmp_path):
    """The schedule's re-check needs stlc.simulate.base and the plant's linear model only: not the
    nonlinear microgrid's equations and integrator, nor (for a plant without a DFIG) the DFIG's
    steady state and reduction, nor rich's live display (the spinner of a --verify replay)."""
    modules = set(loaded("compile", ROOT / "specs" / "paper_no_tls.stl", "--plant", ROOT / "plants" / "microgrid.toml",
                         "-o", tmp_path / "s.json", key="modules"))
    unwanted = {"stlc.simulate.microgrid", "stlc.simulate.ode", "stlc.simulate.equations", "stlc.simulate.build",
                "stlc.simulate.afr", "stlc.plant.sma", "stlc.plant.dfig_steady", "stlc.plant.dfig",
                "rich.live", "rich.status", "rich.spinner"}
    assert "stlc.simulate.base" in modules and "stlc.pipeline.replay" in modules  # the re-check ran
    assert not modules & unwanted, sorted(modules & unwanted)


def test_a_compile_that_starts_no_lns_worker_imports_no_subprocess(tmp_path):
    """Case 1 is proven before the LNS worker's start (stlc.solve.portfolio): the worker's
    process machinery is imported where it is started, not by every compile."""
    modules = set(loaded("compile", ROOT / "specs" / "paper_no_tls.stl", "--plant", ROOT / "plants" / "microgrid.toml",
                         "-o", tmp_path / "s.json", key="modules"))
    assert "stlc.solve.portfolio" in modules and "subprocess" not in modules


def test_a_path_is_printed_as_it_is_and_no_emoji_table_is_loaded(tmp_path):
    """rich's consoles are made with emoji=False (stlc.cli.common): `-o run:ok:1.json` is
    reported as written there, not as "run🆗1.json", and rich's table of emoji codes is not
    imported by a command that prints through rich."""
    target = tmp_path / "run:ok:1.json"
    modules = loaded("compile", ROOT / "specs" / "paper_no_tls.stl", "--plant", ROOT / "plants" / "microgrid.toml",
                     "-o", target, key="modules")
    assert "rich.console" in modules and "rich._emoji_codes" not in modules
    res = subprocess.run([sys.executable, "-m", "stlc", "compile", str(ROOT / "specs" / "paper_no_tls.stl"), "--plant",
                          str(ROOT / "plants" / "microgrid.toml"), "-o", str(target)],
                         capture_output=True, text=True, cwd=ROOT, timeout=300,
                         env={k: v for k, v in os.environ.items() if k != "COLUMNS"})  # a pipe's own width
    assert res.returncode == 0, res.stderr
    assert f"wrote {target}" in res.stdout and target.is_file()
