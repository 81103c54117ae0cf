"""schema.Table: each accessor checks type and range and names the key path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stlc.errors import PlantError
from stlc.plant.schema import Table


def t(**data) -> Table:
    return Table(data, path="f.toml", key="sec")


def err(fn) -> PlantError:
    with pytest.raises(PlantError) as e:
        fn()
    return e.value


def test_float_accepts_ints_not_bools_or_strings() -> None:
    assert t(x=3).float("x") == 3.0 and isinstance(t(x=3).float("x"), float)
    assert "expected a number, got boolean true" in str(err(lambda: t(x=True).float("x")))
    e = err(lambda: t(x="abc").float("x"))
    assert str(e) == "f.toml: sec.x: error: expected a number, got string 'abc'"
    assert (e.path, e.key) == ("f.toml", "sec.x")


def test_float_ranges_and_finiteness() -> None:
    assert "must be positive" in str(err(lambda: t(x=0).float("x", positive=True)))
    assert t(x=0).float("x", nonneg=True) == 0.0
    assert "non-negative" in str(err(lambda: t(x=-1e-9).float("x", nonneg=True)))
    assert "finite" in str(err(lambda: t(x=math.nan).float("x")))
    assert "finite" in str(err(lambda: t(x=-math.inf).float("x")))
    assert t(x=math.inf).float("x", finite=False) == math.inf


def test_missing_and_default() -> None:
    assert str(err(lambda: t().float("x"))) == "f.toml: sec.x: error: missing key"
    assert t().float("x", default=None) is None
    assert t().int("n", default=3) == 3 and t().str("s", default="a") == "a" and t().bool("b", default=False) is False


def test_missing_key_points_at_a_misspelling_of_it() -> None:
    # A misspelt required key was reported as missing, with no word about the typo beside it.
    assert str(err(lambda: t(tau_dd=1).float("tau_d"))) == (
        "f.toml: sec.tau_d: error: missing key (the table has 'tau_dd': a misspelling?)")
    table = t(tau_d=1, H=2)
    table.float("tau_d")
    assert str(err(lambda: table.float("tau_g"))) == "f.toml: sec.tau_g: error: missing key"  # tau_d was read


def test_int_str_bool() -> None:
    assert t(n=2).int("n") == 2
    assert "expected an integer, got number 2.0" in str(err(lambda: t(n=2.0).int("n")))
    assert "must be positive" in str(err(lambda: t(n=0).int("n", positive=True)))
    assert "did you mean 'linear'" in str(err(lambda: t(k="lineer").str("k", choices=("microgrid", "linear"))))
    assert "expected a boolean" in str(err(lambda: t(b=1).bool("b")))


def test_tables_key_paths() -> None:
    root = Table({"w": [{"x": 1}, {"x": "no"}]}, path="f.toml")
    ws = root.tables("w")
    assert [w.key for w in ws] == ["w[0]", "w[1]"]
    assert ws[0].key_of("x") == "w[0].x"
    assert err(lambda: ws[1].float("x")).key == "w[1].x"
    assert "write [[w]]" in str(err(lambda: Table({"w": {"x": 1}}, path="f").tables("w")))
    assert root.tables("none", optional=True) == [] and root.table("none", optional=True) is None
    assert "missing key" in str(err(lambda: root.table("none")))


def test_array_shapes() -> None:
    np.testing.assert_array_equal(t(m=[[1, 2], [3, 4]]).array("m", shape=(2, None)), [[1, 2], [3, 4]])
    assert t(a=-0.5).array("a", shape=(1, 1)).tolist() == [[-0.5]]
    assert t(e=[]).array("e", shape=(3, 0)).shape == (3, 0)
    assert "shape 3 x 3, got shape 2 x 2" in str(err(lambda: t(m=[[1, 2], [3, 4]]).array("m", shape=(3, 3))))
    assert "entry [1][0]: expected a number, got string 'x'" in str(err(lambda: t(m=[[1], ["x"]]).array("m")))
    assert "entry [1]: expected a finite number" in str(err(lambda: t(m=[1, math.nan]).array("m")))
    assert "rows of different lengths" in str(err(lambda: t(m=[[1, 2], [3]]).array("m")))


def test_done_reports_unread_keys_recursively() -> None:
    root = Table({"schedule": {"ts": 0.1, "horizn": 1}, "kind": "x"}, path="f.toml")
    root.str("kind")
    sch = root.table("schedule")
    sch.float("ts")
    sch.float("horizon", default=1.0)
    e = err(root.done)
    assert str(e) == "f.toml: schedule.horizn: error: unknown key 'horizn'; did you mean 'horizon'?"
    top = Table({"kind": "x", "Kind": 1, "zzz": 2}, path="f.toml")
    top.str("kind")
    msg = str(err(top.done))
    assert "unknown key 'Kind'" in msg and "did you mean 'kind'" in msg and "1 more unknown key" in msg


def test_raw_marks_read() -> None:
    tab = t(blob={"anything": [1, "x"]})
    assert tab.raw("blob") == {"anything": [1, "x"]}
    tab.done()
