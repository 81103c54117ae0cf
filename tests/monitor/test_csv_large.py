"""A large CSV (above 2 * csvfile.SMALL_BYTES) is memory-mapped and parsed in place by pyarrow,
its closing blank lines and spaces trimmed first: the same arrays, line numbers and errors as
the readers that parse a small file (numpy's loadtxt, then row by row), on the edge cases of
real recorder exports, and no fall-back to the slow readers where none is needed."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stlc.errors import TraceError
from stlc.monitor.readers import csvfile
from stlc.monitor.trace import read_trace

ROOT = Path(__file__).resolve().parents[2]
TS = 0.02


def event(n: int) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(n) * TS
    return t, 60.0 - 0.48 * np.exp(-t / 1.2) * np.sin(2.5 * t + 0.6) + 0.01 * np.sin(7.0 * t)


def rows(n: int, fmt: str = "{t!r},{y!r}", end: str = "\n") -> str:
    t, y = event(n)
    return "".join(fmt.format(t=a, y=b) + end for a, b in zip(t.tolist(), y.tolist(), strict=True))


def outcome(path: Path, time_column: str = "t"):  # type: ignore[no-untyped-def]
    try:
        cols = csvfile.read(path, time_column)
    except TraceError as exc:
        return str(exc)
    return cols.t.tolist(), {k: v.tolist() for k, v in cols.columns.items()}, list(cols.lines)


# Each body is written after its header; "{rows}" is 300 well-formed rows.
CASES = {
    "crlf and closing blank lines": ("t,df\r\n", "{rows}\r\n\r\n \r\n"),
    "bom, quoted header with a unit, spaces": ("\ufeff\"t\", \"FREQ-1 [Hz]\"\n", "{rows}   \n\n\n"),
    "scientific notation": ("t,df\n", "{rows}"),
    "no line feed at the end": ("t,df\n", "{rows}"),
    "a blank line inside, then a bad field": ("t,df\n", "{rows}\n0.5,x\n"),
    "nan in the last row, blank lines after": ("t,df\n", "{rows}6,nan\n\n"),
    "a ragged row before the closing blank lines": ("t,df\n", "{rows}6,1,2\n\n"),
    "classic Mac line ends": ("t,df\r", "{rows}"),
    "a header and blank lines only": ("t,df\n", "\n\n  \n"),
    "time going backwards near the end": ("t,df\n", "{rows}0,1\n\n"),
    "not UTF-8 near the end": ("t,df\n", "{rows}6,\xff\n"),
    "empty lines inside": ("t,df\n", "{rows}"),
    "empty lines inside, crlf": ("t,df\r\n", "{rows}"),
    "a line of spaces inside": ("t,df\n", "{rows}"),
    "a lone carriage return inside": ("t,df\n", "{rows}"),
}


def write(path: Path, case: str) -> Path:
    header, body = CASES[case]
    fmt = {"scientific notation": "{t:.6e},{y:.9E}", "classic Mac line ends": "{t!r},{y!r}\r"}.get(case, "{t!r},{y!r}")
    end = "" if "\r" in fmt else ("\r\n" if header.endswith("\r\n") else "\n")
    text = body.format(rows=rows(300, fmt, end))
    if case == "no line feed at the end":
        text = text.rstrip("\n")
    if case == "a blank line inside, then a bad field":
        text = text.replace("\n", "\n\n", 7).replace("\n\n", "\n", 6)  # one blank line, after row 1
    data = (header + text).encode("utf-8")
    if case.startswith("empty lines inside"):
        nl = "\r\n" if "crlf" in case else "\n"
        parts = text.split(nl)
        for at in (150, 40, 3, 3):  # four empty lines, two of them together
            parts.insert(at, "")
        text = nl.join(parts)
    if case == "a line of spaces inside":
        text = text.replace("\n", "\n  \n", 1)
    if case == "a lone carriage return inside":
        text = text.replace("\n", "\r", 5).replace("\r", "\n", 4)
    if case == "not UTF-8 near the end":
        data = data.replace("\xff".encode(), b"\xff")
    path.write_bytes(data)
    return path


@pytest.mark.parametrize("case", list(CASES))
def test_the_mapped_file_reads_as_the_small_file_readers_read_it(tmp_path, monkeypatch, case):
    path = write(tmp_path / "r.csv", case)
    column = "t"
    small = outcome(path, column)
    monkeypatch.setattr(csvfile, "SMALL_BYTES", -1)  # memory-mapped, pyarrow first, as for a large file
    assert outcome(path, column) == small


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("parts", [2, 3, 7])
def test_a_body_parsed_in_parts_reads_as_one_part(tmp_path, monkeypatch, case, parts):
    """A large body is split at line feeds into parts parsed side by side (csvfile.PART_BYTES):
    the arrays, lines and errors of the whole body read as one part, wherever the cuts fall
    (inside a run of empty lines, next to a bad field or a carriage return)."""
    path = write(tmp_path / "r.csv", case)
    monkeypatch.setattr(csvfile, "SMALL_BYTES", -1)
    whole = outcome(path)
    cuts: list[list[int]] = []
    real = csvfile._cuts

    def counted(*args):  # type: ignore[no-untyped-def]
        cuts.append(real(*args))
        return cuts[-1]

    monkeypatch.setattr(csvfile, "cpus", lambda: parts)
    monkeypatch.setattr(csvfile, "PART_BYTES", 1)
    monkeypatch.setattr(csvfile, "_cuts", counted)
    assert outcome(path) == whole
    if case not in ("classic Mac line ends", "a header and blank lines only"):  # no line feed to cut at / no body
        assert max(len(c) for c in cuts) == parts + 1


def test_parts_of_a_body_start_at_lines(monkeypatch):
    monkeypatch.setattr(csvfile, "cpus", lambda: 4)
    monkeypatch.setattr(csvfile, "PART_BYTES", 100)
    data = b"t,df\n" + b"".join(b"%d,%d\n" % (i, i * i) for i in range(1000))
    cuts = csvfile._cuts(data, 5, len(data))
    assert len(cuts) == 5
    assert cuts[0] == 5 and cuts[-1] == len(data) and cuts == sorted(set(cuts))
    assert all(data[c - 1:c] == b"\n" for c in cuts[1:-1])


@pytest.mark.parametrize("case", ["crlf and closing blank lines", "bom, quoted header with a unit, spaces",
                                  "scientific notation", "no line feed at the end",
                                  "nan in the last row, blank lines after", "time going backwards near the end",
                                  "empty lines inside", "empty lines inside, crlf"])
def test_closing_blank_lines_and_spaces_need_no_slow_reader(tmp_path, monkeypatch, case):
    """Before, a blank last line made pyarrow refuse the whole file, and loadtxt and then the
    row-by-row reader (8.6 s of CPU at 1e6 rows) parsed it again; empty lines inside the body
    are pyarrow's too, their line numbers found from the line feeds."""
    path = write(tmp_path / "r.csv", case)
    expected = outcome(path)
    monkeypatch.setattr(csvfile, "SMALL_BYTES", -1)

    def refused(*_args):  # type: ignore[no-untyped-def]
        raise AssertionError("fell back to a slow reader")

    monkeypatch.setattr(csvfile, "_fast_rows", refused)
    monkeypatch.setattr(csvfile, "_slow_rows", refused)
    assert outcome(path) == expected


def test_values_and_lines_are_exact_in_a_file_above_the_threshold(tmp_path):
    """A real file past 2 * SMALL_BYTES (no monkeypatching): the floats are the ones Python
    parses from the text, and an error late in the file names its line."""
    n = 2 * csvfile.SMALL_BYTES // 15
    text = rows(n, "{t:.10g},{y:.9g}", "\r\n")
    assert len(text) > 2 * csvfile.SMALL_BYTES
    path = tmp_path / "pmu.csv"
    path.write_bytes(("time,\"FREQ-1\"\r\n" + text + "\r\n\r\n").encode())
    cols = csvfile.read(path, "time")
    t = [float(line.split(",")[0]) for line in text.splitlines()]
    f = [float(line.split(",")[1]) for line in text.splitlines()]
    assert cols.t.tolist() == t and cols.columns["FREQ-1"].tolist() == f
    assert cols.lines == range(2, n + 2)
    lines = text.splitlines()
    lines[n - 3] = lines[n - 3].split(",")[0] + ",1e999"
    path.write_text("time,FREQ-1\n" + "\n".join(lines) + "\n\n")
    with pytest.raises(TraceError, match=rf"pmu.csv:{n - 1}: error: column 'FREQ-1' is inf"):
        csvfile.read(path, "time")
    lines[n - 3] = lines[n - 3].split(",")[0] + ", 0x1p3"
    path.write_text("time,FREQ-1\n" + "\n".join(lines) + "\n")
    with pytest.raises(TraceError, match=rf"pmu.csv:{n - 1}:\d+: error: '0x1p3' in column 'FREQ-1' is not a number"):
        csvfile.read(path, "time")


def test_a_non_uniform_step_late_in_a_large_file_names_its_line(tmp_path):
    n = 2 * csvfile.SMALL_BYTES // 20 + 1000
    t, y = event(n)
    t[n - 10:] += 0.005
    path = tmp_path / "late.csv"
    path.write_text("t,df\n" + "".join(f"{a!r},{b!r}\n" for a, b in zip(t.tolist(), y.tolist(), strict=True)) + "\n")
    with pytest.raises(TraceError, match=rf"late.csv:{n - 10 + 2}: error: non-uniform sampling"):
        read_trace(path)


def test_a_large_csv_does_not_import_pyarrow_compute(tmp_path):
    """pyarrow's cast imports pyarrow.compute (0.1-0.3 s, a third of a 1e6-row read): the CSV's
    float64 columns need none."""
    n = 2 * csvfile.SMALL_BYTES // 20 + 1000
    path = tmp_path / "long.csv"
    path.write_text("t,df\n" + rows(n))
    probe = ("import json, sys; from stlc.monitor.trace import read_trace; tr = read_trace(sys.argv[1]); "
             "print(json.dumps([tr.samples, 'pyarrow.csv' in sys.modules, 'pyarrow.compute' in sys.modules]))")
    res = subprocess.run([sys.executable, "-c", probe, str(path)], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert res.returncode == 0, res.stderr
    assert json.loads(res.stdout) == [n, True, False]
