"""Fuzzing every command's entry point with mutated specs, plants, traces and schedules.

Each example copies real inputs into a fresh folder, mutates them as a careless or hostile user
(or a damaged disk) would, runs one `stlc` command in-process, and asserts the contract of
docs/cli.md: no traceback (the command ends through sys.exit), an exit code from the documented
set (0, 1, 2, 3), and no file in the folder created, changed or removed except the command's
named outputs. Hypothesis's `ci` profile (tests/conftest.py) is derandomised, so CI runs the same
examples every time; HYPOTHESIS_PROFILE=thorough runs many more by hand.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from click.testing import CliRunner, Result
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from stlc.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXIT_CODES = {0, 1, 2, 3}
# A compile on the microgrid at 20 steps: about 0.1 s, so a fuzzed solve costs little.
TINY = ("--set", "schedule.horizon=2", "--set", "schedule.ts=0.1")

# What a mutation splices in: numbers at the edges of floating point, brackets that nest or do
# not close, separators of other formats, bytes that are not UTF-8 or not text at all.
TOKENS = ["1e308", "1e308 * 10", "-1e308", "1e-320", "1e999", "nan", "inf", "-0", "0", "-1", "0.0001",
          "[", "]", "(", ")", "{", "}", "[" * 300, "(" * 300, "always[0, 0.02] " * 250, "|", "||",
          ",", ";", ":", "=", "\"", "'", "#", "\t", "\n", "\r\n", " ", "", "\x00", "\ufeff", "é", "\u2212",
          "df", "rocof", "wtg1.on", "param x = 1", "requirement r:", "always", "eventually[0, 1]", "not",
          "->", "<->", "until", "df(-1e9 s)", "Hz", "ms", "true", "false", "null", "[[input]]", "a.b.c",
          "horizon", "ts", "-1e9", "99999999999999999999", "0x10"]
BYTES = [b"\xff", b"\xfe\xff", b"\x80", b"\xc3", b"\xef\xbb\xbf", b"\x00" * 8]


@st.composite
def mutated(draw: st.DrawFn, seed: bytes) -> bytes:
    """`seed` with a few edits: insert, replace, delete or duplicate a slice; or cut short."""
    data = seed
    for _ in range(draw(st.integers(1, 4))):
        kind = draw(st.sampled_from(["insert", "replace", "delete", "duplicate", "truncate", "bytes"]))
        at = draw(st.integers(0, max(0, len(data))))
        width = draw(st.integers(0, 40))
        token = draw(st.sampled_from(TOKENS)).encode("utf-8")
        if kind == "insert":
            data = data[:at] + token + data[at:]
        elif kind == "replace":
            data = data[:at] + token + data[at + width:]
        elif kind == "delete":
            data = data[:at] + data[at + width:]
        elif kind == "duplicate":
            data = data[:at] + data[at:at + width] * draw(st.integers(2, 50)) + data[at:]
        elif kind == "truncate":
            data = data[:at]
        else:
            data = data[:at] + draw(st.sampled_from(BYTES)) + data[at:]
    return data


def _examples(n: int) -> int:
    """n examples under the 60 of the ci profile, scaled for other profiles (thorough: 2000)."""
    return max(1, n * settings.default.max_examples // 60)


def _fuzz(n: int) -> Callable[[Callable[..., None]], Callable[..., None]]:
    return settings(max_examples=_examples(n), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.filter_too_much])


def _snapshot(folder: Path) -> dict[str, tuple[int, int, int, bytes]]:
    """Every file under `folder`: kind and mode, size, mtime, and its bytes (small files only)."""
    out: dict[str, tuple[int, int, int, bytes]] = {}
    for dirpath, dirnames, filenames in os.walk(folder):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            st_ = p.lstat()
            body = p.read_bytes() if p.is_file() and not p.is_symlink() and st_.st_size < 1_000_000 else b""
            out[str(p.relative_to(folder))] = (st_.st_mode, st_.st_size, st_.st_mtime_ns, body)
    return out


@contextmanager
def workdir() -> Iterator[Path]:
    with tempfile.TemporaryDirectory(prefix="stlc-fuzz-") as d:
        yield Path(d)


def check(folder: Path, args: list[str], outputs: tuple[str, ...] = (), *, ok_codes: set[int] = EXIT_CODES) -> Result:
    """Run `stlc ARGS` in `folder`; assert the contract; return the result."""
    before = _snapshot(folder)
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        r = CliRunner().invoke(main, args)
    finally:
        os.chdir(cwd)
    if r.exception is not None and not isinstance(r.exception, SystemExit):
        import traceback

        tb = "".join(traceback.format_exception(type(r.exception), r.exception, r.exception.__traceback__))
        raise AssertionError(f"stlc {' '.join(args)} raised instead of exiting:\n{tb}")
    assert r.exit_code in ok_codes, f"stlc {' '.join(args)}: exit {r.exit_code}\n{r.output}"
    assert "Traceback" not in r.output, r.output
    after = _snapshot(folder)
    allowed = set(outputs)
    changed = {k for k in before.keys() | after.keys() if before.get(k) != after.get(k)} - allowed
    assert not changed, f"stlc {' '.join(args)} touched {sorted(changed)} (outputs: {sorted(allowed)})"
    return r


def _put(folder: Path, name: str, data: bytes) -> str:
    (folder / name).write_bytes(data)
    return name


SPECS = sorted((ROOT / "specs").glob("*.stl"))
SPEC_SEEDS = [p.read_bytes() for p in SPECS] + [b"requirement a: always |df| <= 0.5 Hz\n",
                                                b"always[0, 1] (df >= -0.5 -> eventually[0, 0.5] df >= -0.3)\n"]
MICROGRID = (ROOT / "plants" / "microgrid.toml").read_bytes()
PLANT_SEEDS = [MICROGRID, (ROOT / "plants" / "linear_example.toml").read_bytes()]
DFIG = (ROOT / "plants" / "microgrid_dfig.toml").read_bytes()
TRACE_SEED = ("t,df,rocof\n" + "".join(f"{k * 0.02:.2f},{-0.001 * k},{-0.05}\n" for k in range(60))).encode()


def spec_texts() -> st.SearchStrategy[bytes]:
    return st.sampled_from(SPEC_SEEDS).flatmap(mutated)


# ---- lint and fmt ------------------------------------------------------------------------------


@_fuzz(40)
@given(spec=spec_texts(), with_plant=st.booleans(), as_json=st.booleans())
def test_lint(spec: bytes, with_plant: bool, as_json: bool) -> None:
    with workdir() as d:
        args = ["lint", _put(d, "s.stl", spec)]
        if with_plant:
            args += ["--plant", _put(d, "p.toml", MICROGRID)]
        r = check(d, args + (["--json"] if as_json else []))
        if as_json and r.exit_code in (0, 1):
            json.loads(r.stdout)  # --json keeps stdout JSON whatever the spec


@_fuzz(40)
@given(spec=spec_texts(), mode=st.sampled_from(["print", "check", "write"]))
def test_fmt(spec: bytes, mode: str) -> None:
    with workdir() as d:
        name = _put(d, "s.stl", spec)
        flags = {"print": [], "check": ["--check"], "write": ["--write"]}[mode]
        r = check(d, ["fmt", name, *flags], outputs=(name,) if mode == "write" else ())
        if mode == "write" and r.exit_code == 0:
            again = check(d, ["fmt", "--check", name])  # what --write wrote is formatted
            assert again.exit_code == 0, again.output


# ---- plant show and reduce ---------------------------------------------------------------------


@_fuzz(10)
@given(plant=st.sampled_from(PLANT_SEEDS).flatmap(mutated), as_json=st.booleans())
def test_plant_show(plant: bytes, as_json: bool) -> None:
    with workdir() as d:
        check(d, ["plant", "show", _put(d, "p.toml", plant), *(["--json"] if as_json else [])])


@_fuzz(6)
@given(plant=mutated(DFIG))
def test_plant_reduce(plant: bytes) -> None:
    with workdir() as d:
        check(d, ["plant", "reduce", _put(d, "p.toml", plant)])


SET_VALUES = ["1e-300", "1e308", "0", "-1", "nan", "inf", "[1, 2]", "\"x\"", "true", "1e999", ""]
SET_KEYS = ["dg.H", "dg.D", "schedule.ts", "schedule.horizon", "trigger.threshold", "wtg[0].magnitude",
            "f_nominal", "eps", "nope", "schedule", "wtg[99].x"]


@_fuzz(10)
@given(key=st.sampled_from(SET_KEYS), value=st.sampled_from(SET_VALUES))
def test_plant_show_with_set(key: str, value: str) -> None:
    with workdir() as d:
        check(d, ["plant", "show", _put(d, "p.toml", MICROGRID), "--set", f"{key}={value}"])


# ---- monitor -----------------------------------------------------------------------------------


@_fuzz(30)
@given(spec=spec_texts(), trace=mutated(TRACE_SEED), resample=st.booleans())
def test_monitor(spec: bytes, trace: bytes, resample: bool) -> None:
    with workdir() as d:
        args = ["monitor", _put(d, "s.stl", spec), _put(d, "t.csv", trace)]
        check(d, args + (["--resample"] if resample else []))


# ---- compile and verify ------------------------------------------------------------------------


@_fuzz(8)
@given(spec=spec_texts(), plant_edit=st.booleans(), data=st.data())
def test_compile(spec: bytes, plant_edit: bool, data: st.DataObject) -> None:
    plant = data.draw(mutated(MICROGRID)) if plant_edit else MICROGRID
    with workdir() as d:
        args = ["compile", _put(d, "s.stl", spec), "--plant", _put(d, "p.toml", plant), *TINY,
                "--time-limit", "1", "-o", "out.json"]
        check(d, args, outputs=("out.json",))


@pytest.fixture(scope="module")
def compiled() -> dict[str, bytes]:
    """A schedule, and the spec and plant it names (relative paths: the folder moves)."""
    with workdir() as d:
        _put(d, "s.stl", b"requirement a: always |df| <= 0.5 Hz\n")
        _put(d, "p.toml", MICROGRID)
        r = check(d, ["compile", "s.stl", "--plant", "p.toml", *TINY, "-o", "sched.json"], outputs=("sched.json",),
                  ok_codes={0})
        assert r.exit_code == 0
        return {name: (d / name).read_bytes() for name in ("s.stl", "p.toml", "sched.json")}


@_fuzz(15)
@given(data=st.data(), which=st.sampled_from(["sched.json", "s.stl", "p.toml"]))
def test_verify(compiled: dict[str, bytes], data: st.DataObject, which: str) -> None:
    with workdir() as d:
        for name, body in compiled.items():
            _put(d, name, data.draw(mutated(body)) if name == which else body)
        check(d, ["verify", "sched.json", "--model", "afr"])


def test_fuzz_inputs_reach_past_the_first_check() -> None:
    """The seeds themselves pass, so mutations are tested against working commands, not a file
    that every example fails to read for the same reason."""
    with workdir() as d:
        shutil.copy(ROOT / "specs" / "paper.stl", d / "s.stl")
        assert check(d, ["lint", "s.stl", "--plant", _put(d, "p.toml", MICROGRID)]).exit_code == 0
        assert check(d, ["monitor", _put(d, "a.stl", SPEC_SEEDS[-1]), _put(d, "t.csv", TRACE_SEED)]).exit_code in (0, 1)
