"""`stlc compile --split-chain` and `CompileOptions(split_chain=True)`: the split along the
recovery's chain (stlc.solve.split) from the command line and the API, the same optimum as
the plain search; a spec without such a chain is solved plainly."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

import stlc
from stlc.cli import main
from stlc.plant.farm import farm_plant, farm_spec

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def farm(tmp_path_factory):
    """One WTG of the farm family over 1.6 s: a 7-literal settle chain, solved in a second."""
    d = tmp_path_factory.mktemp("farm")
    (d / "farm.toml").write_text(farm_plant(1, 1.6))
    (d / "farm.stl").write_text(farm_spec(1))
    return str(d / "farm.stl"), str(d / "farm.toml")


def _compile(*args):
    r = CliRunner().invoke(main, ["compile", *args, "--json", "--no-lns"])
    assert r.exit_code == 0, r.stderr
    return json.loads(r.stdout)


def test_cli_split_has_the_plain_optimum(farm):
    spec, plant = farm
    plain = _compile(spec, "--plant", plant)
    split = _compile(spec, "--plant", plant, "--split-chain")
    assert plain["status"] == split["status"] == "optimal"
    assert split["objective"] == plain["objective"] == 48.0
    assert split["solver"]["detail"].startswith("split on the 7-literal chain of recovery")
    assert "split" not in plain["solver"]["detail"]


def test_api_split(farm):
    spec_path, plant_path = farm
    plant = stlc.load_plant(plant_path)
    spec = stlc.load_spec(spec_path, plant)
    out = stlc.compile(spec, plant, stlc.CompileOptions(split_chain=True))
    assert out.status.value == "optimal" and out.schedule is not None and out.schedule.objective == 48.0
    assert "split on" in out.schedule.solver["detail"]


def test_no_chain_is_solved_plainly():
    """Case 1 has no unbounded temporal operator under a guard: no chain, the plain search."""
    data = _compile(str(ROOT / "specs" / "paper_no_tls.stl"), "--plant", str(ROOT / "plants" / "microgrid.toml"),
                    "--split-chain")
    assert data["status"] == "optimal" and data["objective"] == 87.0
    assert "split" not in data["solver"]["detail"]
