"""`--set dotted.key=value`: overrides change the plant and are validated like the file."""

from __future__ import annotations

import json

import numpy as np
import pytest
from click.testing import CliRunner

from stlc.cli import main
from stlc.errors import PlantError
from stlc.plant import load_plant
from stlc.plant.overrides import apply_overrides, parse_value, split_key
from tests.plant.helpers import MICROGRID


def test_parse_value_is_toml_with_bare_string_fallback() -> None:
    assert parse_value("0.8") == 0.8 and parse_value("6") == 6 and parse_value("true") is True
    assert parse_value('"x"') == "x" and parse_value("abc") == "abc"
    assert parse_value("[[1, 2], [3, 4]]") == [[1, 2], [3, 4]]


def test_split_key() -> None:
    assert split_key("wtg[1].reduced.B", path="f") == [("wtg", 1), ("reduced", None), ("B", None)]
    with pytest.raises(PlantError, match=r"wtg\[0\]"):
        split_key("wtg.0.support", path="f")


def test_apply_overrides_copies_and_creates_tables() -> None:
    tree = {"a": {"b": 1}, "w": [{"x": 1}, {"x": 2}]}
    out = apply_overrides(tree, {"a.b": "2", "w[1].x": "5", "t.threshold": "0.1"}, path="f")
    assert out == {"a": {"b": 2}, "w": [{"x": 1}, {"x": 5}], "t": {"threshold": 0.1}}
    assert tree == {"a": {"b": 1}, "w": [{"x": 1}, {"x": 2}]}  # untouched


def test_load_step_override_scales_the_disturbance() -> None:
    p = load_plant(MICROGRID, overrides={"contingency.load_step": "0.8"})
    assert p.d.tolist() == pytest.approx([0.8 / 5.0])
    assert p.data is not None and p.data.microgrid is not None
    assert p.data.microgrid.load_step == 0.8  # the typed data is the file after overrides


def test_horizon_override_changes_steps() -> None:
    assert load_plant(MICROGRID, overrides={"schedule.horizon": "6"}).steps == 300


def test_wtg_override_changes_one_unit_only() -> None:
    p = load_plant(MICROGRID, overrides={"wtg[1].support": "-0.04", "wtg[0].reduced.B": "3.0"})
    assert [u.magnitude for u in p.inputs] == [-0.05, -0.04]
    assert p.B[3, 0] == 3.0 and p.B[4, 1] == 2.5741
    assert p.identical_groups == ()


def test_droop_override_changes_the_governor_row() -> None:
    p = load_plant(MICROGRID, overrides={"dg.droop": "0.1"})
    assert p.A[2, 0] == pytest.approx(-1.0 / (60.0 * 0.1 * 0.5))


def test_cli_set_reaches_the_json() -> None:
    r = CliRunner().invoke(
        main, ["plant", "show", str(MICROGRID), "--json", "--set", "schedule.ts=0.05", "--set", "f_nominal=50"]
    )
    assert r.exit_code == 0, r.output
    data = json.loads(r.stdout)
    assert data["ts"] == 0.05 and data["steps"] == 80
    assert data["A"][0][1] == pytest.approx(50.0 / 8.0)
    np.testing.assert_allclose(np.array(data["Ad"]), load_plant(MICROGRID, overrides={"schedule.ts": "0.05", "f_nominal": "50"}).Ad)
