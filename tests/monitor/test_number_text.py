"""A field holds a number only as a recorder writes one: Python's own float extensions (digit
underscores, non-ASCII digits) are refused by every reader alike, with the field's line and
column, whichever reader reaches it (before, the row reader took '1_0' as 10, and an ASCII
COMTRADE .dat holding one ended in pyarrow's traceback)."""

from __future__ import annotations

import numpy as np
import pytest

from stlc.errors import TraceError
from stlc.monitor.readers import csvfile
from stlc.monitor.readers.comtrade import write
from stlc.monitor.trace import read_trace
from stlc.numtext import number, whole

ODD = ["1_0", "0.0_1", "\u0661\u0662", "1e1_0"]


@pytest.mark.parametrize("text", ODD)
def test_python_only_spellings_are_not_numbers(text):
    with pytest.raises(ValueError):
        number(text)
    with pytest.raises(ValueError):
        whole(text)


@pytest.mark.parametrize("text, value", [(" 1.5 ", 1.5), ("-.5e-3", -0.0005), ("+2", 2.0), ("5.", 5.0)])
def test_plain_spellings_are(text, value):
    assert number(text) == value


@pytest.mark.parametrize("large", [False, True])
@pytest.mark.parametrize("text", ODD)
def test_a_csv_field_names_its_line_and_column(tmp_path, monkeypatch, large, text):
    if large:
        monkeypatch.setattr(csvfile, "SMALL_BYTES", -1)  # pyarrow first, as for a large file
    rows = [f"{k * 0.01!r},{0.001 * k!r}" for k in range(40)]
    rows[10] = f"0.1,{text}"
    path = tmp_path / "r.csv"
    path.write_text("t,df\n" + "\n".join(rows) + "\n", encoding="utf-8")
    with pytest.raises(TraceError, match=rf"r\.csv:12:5: error: '{text}' in column 'df' is not a number"):
        read_trace(path)


def _record(tmp_path):
    t = np.arange(50) * 0.02
    cfg = tmp_path / "e.cfg"
    write(cfg, t, [("FREQ", "Hz", 60.0 - 0.1 * np.sin(t))])
    return cfg


def test_an_ascii_comtrade_sample_names_its_line(tmp_path):
    cfg = _record(tmp_path)
    dat = cfg.with_suffix(".dat")
    lines = dat.read_text().splitlines()
    fields = lines[7].split(",")
    fields[2] = fields[2][:2] + "_" + fields[2][2:]
    lines[7] = ",".join(fields)
    dat.write_text("\n".join(lines) + "\n")
    with pytest.raises(TraceError, match=r"e\.dat:8:\d+: error: .* in channel 'FREQ' is not a number"):
        read_trace(cfg)


def test_a_cfg_count_with_an_underscore_is_refused(tmp_path):
    cfg = _record(tmp_path)
    text = cfg.read_text().splitlines()
    nrates = next(i for i, line in enumerate(text) if line.strip() == "1" and i > 2)  # nrates follows the line frequency
    text[nrates] = "0_1"
    cfg.write_text("\n".join(text) + "\n")
    with pytest.raises(TraceError, match=r"e\.cfg:\d+:1: error: nrates .* is '0_1'; expected a whole number"):
        read_trace(cfg)
