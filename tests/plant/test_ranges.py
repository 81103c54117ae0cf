"""Tiny or huge plant values (issue 13 item 2): a clear error naming the key (exit 2), never a
traceback, NaN handed to the solver, or a silently frozen response."""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from stlc.cli import main
from stlc.errors import PlantError
from stlc.plant import load_plant
from tests.plant.helpers import LINEAR, MICROGRID, ROOT

DFIG = ROOT / "plants" / "microgrid_dfig.toml"


def run(*args: str):
    r = CliRunner().invoke(main, list(args))
    assert "Traceback" not in r.output, r.output
    return r


@pytest.mark.parametrize(("setting", "key"), [
    ("dg.H=1e-300", "dg.H"),  # was a LinAlgError traceback
    ("dg.H=1e308", "dg.H"),  # was an all-zero response, no word
    ("dg.tau_g=1e-250", "dg.tau_g"),
    ("dg.droop=1e300", "dg.droop"),
    ("contingency.load_step=1e300", "contingency.load_step"),
    ("wtg[1].reduced.B=1e200", "wtg[1].reduced.B"),
    ("wtg[0].base=1e-300", "wtg[0].base"),
])
def test_plant_show_names_the_extreme_key(setting: str, key: str) -> None:
    r = run("plant", "show", str(MICROGRID), "--set", setting)
    assert r.exit_code == 2, r.output
    assert f"{key}: error:" in r.output and "to compute with" in r.output


def test_compile_refuses_before_the_solver_sees_nan() -> None:
    # was exit 3 with HiGHS internals ("Invalid NaN value; in: lower_bounds")
    r = run("compile", str(ROOT / "specs" / "paper.stl"), "--plant", str(MICROGRID), "--set", "dg.H=1e-300")
    assert r.exit_code == 2, r.output
    assert "dg.H: error:" in r.output and "NaN" not in r.output


@pytest.mark.parametrize("setting", ["wtg[0].dfig.H_T=1e-300", "wtg[0].dfig.H_T=1e300",
                                     "wtg[0].dfig.control.KI_T=1e-300", "wtg[0].dfig.L_m=1e300",
                                     # were ZeroDivisionError and OverflowError tracebacks (exit 1)
                                     "wtg[0].dfig.turbine.beta=1e300", "wtg[0].dfig.operating_point.v_wind=1e300",
                                     "wtg[0].dfig.operating_point.v_wind=1e-300", "wtg[0].dfig.operating_point.v_qs=0",
                                     "wtg[0].dfig.operating_point.v_ds=1e300"])
def test_extreme_dfig_values_name_the_dfig(setting: str) -> None:
    r = run("plant", "show", str(DFIG), "--set", setting)
    assert r.exit_code == 2, r.output
    assert "wtg[0].dfig" in r.output


def test_a_huge_linear_matrix_entry_is_named() -> None:
    assert load_plant(LINEAR).A.shape == (2, 2)  # the example is continuous, 2 states
    with pytest.raises(PlantError) as info:
        load_plant(LINEAR, overrides={"matrices.A": "[[-1e300, 0.5], [0, -2]]"})
    assert info.value.key == "matrices.A" and "too large" in str(info.value)


def test_ordinary_values_far_from_one_still_load() -> None:
    # the range is about what the arithmetic can carry, not about plausibility
    p = load_plant(MICROGRID, overrides={"dg.H": "1e-6", "contingency.load_step": "1e-9", "dg.droop": "1e6"})
    assert p.A[0, 1] == pytest.approx(60 / 2e-6)


@pytest.mark.parametrize("setting", ["objective.effort=1e308", "objective.startup=1e16"])
def test_an_objective_weight_too_large_to_sum_is_named(setting: str) -> None:
    # effort = 1e308 made the objective inf: HiGHS "model status Unknown", exit 3
    r = run("compile", str(ROOT / "specs" / "paper_no_tls.stl"), "--plant", str(MICROGRID), "--set", setting)
    assert r.exit_code == 2, r.output
    assert f"{setting.split('=')[0]}: error: must be at most 1e+15" in r.output
    assert load_plant(MICROGRID, overrides={"objective.startup": "1e15"}).startup_weight == 1e15
