"""`stlc monitor` on real recordings: COMTRADE, Parquet and absolute-Hz CSV with --signal and
--nominal give the robustness of the .npz of deviations; wrong mappings list the channels."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from stlc.cli import main
from stlc.monitor.readers import comtrade

ROOT = Path(__file__).resolve().parents[2]
SPEC = """
requirement nadir: always |df| <= 0.5 Hz
requirement recovery: always (|df| >= 0.45 Hz -> eventually[0, 1 s] always |df| <= 0.45 Hz)
requirement band: eventually[0, 2 s] always[0, 1 s] |df| <= 0.1 Hz
"""


def run(*args: str | Path):
    return CliRunner().invoke(main, ["monitor", *map(str, args)])


@pytest.fixture
def spec(tmp_path: Path) -> Path:
    p = tmp_path / "s.stl"
    p.write_text(SPEC)
    return p


@pytest.fixture
def event(tmp_path: Path) -> tuple[np.ndarray, np.ndarray]:
    """An event recorded as ASCII COMTRADE (integers, a and b), and its deviations a x + b - 60."""
    t = np.arange(500) * 0.01
    f = 60.0 - 0.62 * np.exp(-t / 1.1) * np.sin(2.6 * t + 0.5) / np.sin(1.1)
    comtrade.write(tmp_path / "rec.cfg", t, [("FREQ-1", "Hz", f), ("IA", "kA", np.cos(t))], [("BRK", t > 2)])
    lines = (tmp_path / "rec.cfg").read_text().splitlines()
    a, b = float(lines[2].split(",")[5]), float(lines[2].split(",")[6])
    x = np.array([int(r.split(",")[2]) for r in (tmp_path / "rec.dat").read_text().splitlines()])
    return t, a * x + b - 60.0


def rho(res) -> dict[str, float]:  # type: ignore[no-untyped-def]
    assert res.exit_code in (0, 1), res.output
    return {name: r["robustness"] for name, r in json.loads(res.stdout).items()}


def test_every_format_gives_the_robustness_of_the_npz_of_deviations(spec, tmp_path, event):
    import pyarrow as pa
    import pyarrow.parquet as pq

    t, df = event
    np.savez(tmp_path / "dev.npz", t=t, df=df)
    want = rho(run(spec, tmp_path / "dev.npz", "--json"))
    assert want["nadir"] < 0 < want["band"]  # both verdicts occur
    (tmp_path / "hz.csv").write_text("time,Bus3 f [Hz]\n" + "".join(
        f"{a!r},{b!r}\n" for a, b in zip(t.tolist(), (60.0 + df).tolist(), strict=True)))
    stamps = np.datetime64("2026-01-02T03:04:05", "ns") + (np.arange(t.size) * 10_000_000).astype("timedelta64[ns]")
    pq.write_table(pa.table({"time": pa.array(stamps), "f": 60.0 + df}), tmp_path / "hist.parquet")
    for path, args in (
        (tmp_path / "rec.cfg", ["--signal", "df=FREQ-1", "--nominal", "df=60"]),
        (tmp_path / "rec.dat", ["--signal", "df=FREQ-1", "--nominal", "df=60"]),
        (tmp_path / "hz.csv", ["--time-column", "time", "--signal", "df=Bus3 f [Hz]", "--nominal", "df=60"]),
        (tmp_path / "hist.parquet", ["--time-column", "time", "--signal", "df=f", "--nominal", "df=60"]),
    ):
        got = rho(run(spec, path, "--json", *args))
        assert got.keys() == want.keys()
        assert all(abs(got[k] - want[k]) <= 1e-12 for k in want), (path, got, want)


def test_a_wrong_mapping_lists_the_channels_and_exits_2(spec, tmp_path, event):
    res = run(spec, tmp_path / "rec.cfg", "--signal", "df=FREQ")
    assert res.exit_code == 2 and "Traceback" not in res.output
    assert res.stderr.strip() == (f"{tmp_path / 'rec.cfg'}: error: no channel 'FREQ' (--signal df=FREQ) "
                                  "(did you mean 'FREQ-1'?); the file has FREQ-1 [Hz], IA [kA], BRK")
    res = run(spec, tmp_path / "rec.cfg")  # no mapping: the spec's df is not a channel
    assert res.exit_code == 2
    assert "signal 'df' (used by requirement nadir at" in res.stderr
    assert "the trace has BRK, FREQ-1 [Hz], IA [kA] (--signal df=CHANNEL reads it from another channel)" in res.stderr
    for bad, needle in ((["--signal", "df"], "expected SIGNAL=CHANNEL"), (["--nominal", "df=60 Hz"], "expected a number"),
                        (["--signal", "df=FREQ-1", "--signal", "df=IA"], "df given twice")):
        res = run(spec, tmp_path / "rec.cfg", *bad)
        assert res.exit_code == 2 and needle in res.output, res.output


def test_the_shipped_example_from_the_command_line():
    res = run(ROOT / "specs" / "paper.stl", ROOT / "traces" / "paper_event.cfg", "--json", "--signal", "df=FREQ",
              "--nominal", "df=60", "--signal", "wtg1.dwr=WTG1-DWR", "--signal", "wtg2.dwr=WTG2-DWR")
    assert res.exit_code == 1  # recovery fails on the nonlinear replay
    payload = json.loads(res.stdout)
    assert payload["nadir"]["satisfied"] and not payload["recovery"]["satisfied"]
    assert payload["nadir"]["robustness"] == pytest.approx(0.0241, abs=1e-4)


def test_prefix_and_signal_together(spec, tmp_path):
    t = np.arange(300) * 0.02
    df = 0.3 * np.exp(-t) * np.sin(3 * t)
    rows = "".join(f"{a!r},{b!r},{c!r}\n" for a, b, c in zip(t.tolist(), df.tolist(), (2 * df).tolist(), strict=True))
    (tmp_path / "v.csv").write_text("t,afr/df,nonlinear/df\n" + rows)
    a = rho(run(spec, tmp_path / "v.csv", "--json", "--prefix", "nonlinear/"))
    b = rho(run(spec, tmp_path / "v.csv", "--json", "--prefix", "nonlinear/", "--signal", "df=afr/df"))
    c = rho(run(spec, tmp_path / "v.csv", "--json", "--signal", "df=afr/df"))
    assert a["nadir"] == pytest.approx(0.5 - 2 * np.max(np.abs(df)))
    assert b == c and b["nadir"] == pytest.approx(0.5 - np.max(np.abs(df)))
