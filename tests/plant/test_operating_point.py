"""Operating points: a plant rebuilt at another wind speed, P_g, load step, dispatch or set of
online WTGs (`with_operating_point`), equal to loading its file with the matching `--set` keys;
the SMA coefficients there as `stlc plant reduce --set` prints them; the nonlinear model in
equilibrium there; cut-in, cut-out and rated handled as docs/plants.md says."""

from __future__ import annotations

import re

import numpy as np
import pytest
from click.testing import CliRunner

from stlc.cli import main
from stlc.errors import PlantError
from stlc.plant import load_plant
from stlc.plant.model import LinearPlant
from stlc.plant.operating_point import operating_point_overrides, with_operating_point
from stlc.simulate.microgrid import NonlinearMicrogrid
from tests.plant.helpers import MICROGRID, ROOT

DFIG = ROOT / "plants" / "microgrid_dfig.toml"


@pytest.fixture(scope="module")
def paper() -> LinearPlant:
    return load_plant(DFIG)


def afr_coefficients(p: LinearPlant, i: int) -> tuple[float, float, float, float]:
    """(A_rd, B_rd, C_rd, D_rd) of WTG i as the AFR holds them."""
    name = p.inputs[i].owner
    k = p.states.index(f"{name}.dwr")
    sig = p.signals[f"{name}.dPg"]
    return float(p.A[k, k]), float(p.B[k, i]), float(sig.c[k]), float(sig.d[i])


def reduce_output(*sets: str) -> list[tuple[float, float, float, float]]:
    """The SMA column of `stlc plant reduce PLANT --set ...`, per reduced DFIG."""
    args = ["plant", "reduce", str(DFIG)]
    for s in sets:
        args += ["--set", s]
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 0, r.output
    rows = {k: [float(v) for v in re.findall(rf"│\s+{k}_rd │\s+(-?[0-9.]+) │", r.stdout)] for k in "ABCD"}
    return list(zip(rows["A"], rows["B"], rows["C"], rows["D"]))


@pytest.mark.parametrize("speed", [8.0, 12.0])
def test_sma_coefficients_move_with_the_wind_as_plant_reduce_says(paper: LinearPlant, speed: float) -> None:
    moved = with_operating_point(paper, wind_speed=speed)
    printed = reduce_output(f"wind.speed={speed}")
    assert len(printed) == 2
    for i in range(2):
        got = afr_coefficients(moved, i)
        assert got == pytest.approx(printed[i], abs=6e-6)  # printed to 5 decimals
        base = afr_coefficients(paper, i)
        assert all(abs(g - b) > 1e-3 for g, b in zip(got, base)), (got, base)  # every coefficient moved


def test_per_wtg_wind_speed_key_moves_only_that_wtg(paper: LinearPlant) -> None:
    printed = reduce_output("wtg[1].wind_speed=8")
    moved = with_operating_point(paper, wind_speed={"wtg2": 8.0})
    assert afr_coefficients(moved, 0) == afr_coefficients(paper, 0)
    assert afr_coefficients(moved, 1) == pytest.approx(printed[1], abs=6e-6)
    assert printed[0] == pytest.approx(afr_coefficients(paper, 0), abs=6e-6)
    assert moved.identical_groups == () and paper.identical_groups == ((0, 1),)


def test_the_files_own_wind_speed_gives_back_the_files_operating_point(paper: LinearPlant) -> None:
    at10 = with_operating_point(paper, wind_speed=10.0)
    wtg = at10.data.microgrid.wtgs[0]  # type: ignore[union-attr]
    assert wtg.dfig.P_g == pytest.approx(0.8, abs=1e-12)  # type: ignore[union-attr]
    assert afr_coefficients(at10, 0) == pytest.approx(afr_coefficients(paper, 0), abs=1e-9)


@pytest.mark.parametrize("kw", [
    dict(wind_speed=8.0),
    dict(wind_speed={1: 9.0, "wtg1": 7.5}),
    dict(P_g={0: 0.6}),
    dict(load_step=0.5, dg_p=1.2),
    dict(online={"wtg2": False}),
    dict(wind_speed=11.5, load_step=0.9),
])
def test_with_operating_point_equals_loading_with_the_same_keys(paper: LinearPlant, kw: dict) -> None:
    built = with_operating_point(paper, **kw)
    loaded = load_plant(DFIG, overrides=operating_point_overrides(paper, **kw))
    for name in ("A", "B", "E", "d", "Ad", "Bd", "Ed", "x0"):
        np.testing.assert_array_equal(getattr(built, name), getattr(loaded, name), err_msg=name)
    assert built.inputs == loaded.inputs and built.identical_groups == loaded.identical_groups
    assert built.data == loaded.data
    assert paper.data != built.data  # the original is untouched (frozen, rebuilt)


def test_an_offline_wtg_leaves_both_models(paper: LinearPlant) -> None:
    p = with_operating_point(paper, online={0: False})
    assert [u.name for u in p.inputs] == ["wtg2.on"] and "wtg1.dwr" not in p.states
    assert NonlinearMicrogrid(p).mg.n == 1
    with pytest.raises(PlantError) as info:
        with_operating_point(paper, online={0: False, 1: False})
    assert info.value.key == "wtg"


@pytest.mark.parametrize("kw", [dict(wind_speed=7.0), dict(wind_speed=12.0), dict(wind_speed={0: 7.0, 1: 11.0})])
def test_the_nonlinear_model_starts_in_equilibrium_at_the_new_point(paper: LinearPlant, kw: dict) -> None:
    p = with_operating_point(paper, **kw)
    nl = NonlinearMicrogrid(p)
    assert nl.equilibrium_residual < 1e-9
    # the same DFIG equilibrium the AFR's SMA model was reduced at
    for w, d in zip(nl.mg.wtgs, p.data.microgrid.online):  # type: ignore[union-attr]
        assert w.params == d.dfig
        assert w.sma == pytest.approx(afr_coefficients(p, p.states.index(f"{w.name}.dwr") - 3), abs=0)


def test_unsupported_run_stays_at_rest_without_the_step(paper: LinearPlant) -> None:
    nl = NonlinearMicrogrid(with_operating_point(paper, wind_speed=8.5))
    r = nl.run(np.zeros((2, 50)), ts=0.02, disturbance=False)
    assert np.max(np.abs(r.signals["df"])) < 1e-6


def test_above_rated_caps_power_and_pitches(paper: LinearPlant) -> None:
    p = with_operating_point(paper, wind_speed=13.0)
    d = p.data.microgrid.wtgs[0].dfig  # type: ignore[union-attr]
    assert d.P_g == 0.9 and d.beta > 0  # rated_power in the file: 1 MW on 1.11 MVA
    assert NonlinearMicrogrid(p).equilibrium_residual < 1e-9


@pytest.mark.parametrize(("kw", "key", "words"), [
    (dict(wind_speed={1: 2.0}), "wtg[1].wind_speed", "below cut-in"),
    (dict(wind_speed=30.0), "wtg[0].wind_speed", "cut-out"),
    (dict(wind_speed={0: -1.0}), "wtg[0].wind_speed", "positive"),
    (dict(wind_speed={0: float("nan")}), "wtg[0].wind_speed", "finite"),
    (dict(wind_speed={"wtg9": 8.0}), "wtg", "no WTG named"),
    (dict(wind_speed={0: 8.0}, P_g={0: 0.5}), "wtg[0].wind_speed", "not both"),
    (dict(dg_p=float("inf")), "nonlinear.network.dg_p", "finite"),
    (dict(load_p=2.0), "nonlinear.network.load_p", "fixes dg_p"),
])
def test_bad_operating_points_name_the_key(paper: LinearPlant, kw: dict, key: str, words: str) -> None:
    with pytest.raises(PlantError) as info:
        with_operating_point(paper, **kw)
    assert info.value.key == key and words in str(info.value)


def test_a_printed_reduced_model_cannot_follow_the_wind() -> None:
    p = load_plant(MICROGRID)
    with pytest.raises(PlantError) as info:
        with_operating_point(p, wind_speed=8.0)
    assert info.value.key == "wtg[0].wind_speed" and "[wtg[0].reduced]" in str(info.value)
    with pytest.raises(PlantError) as info:
        load_plant(MICROGRID, overrides={"wind.speed": "8"})
    assert info.value.key == "wind.speed"


def test_a_linear_plant_has_no_operating_point() -> None:
    p = load_plant(ROOT / "plants" / "linear_example.toml")
    with pytest.raises(PlantError) as info:
        with_operating_point(p, load_step=1.0)
    assert info.value.key == "kind"


@pytest.mark.parametrize(("cmd", "extra"), [
    ("plant show", ()), ("plant reduce", ()),
])
def test_wind_speed_below_cut_in_is_a_key_path_error_in_the_cli(cmd: str, extra: tuple[str, ...]) -> None:
    r = CliRunner().invoke(main, [*cmd.split(), str(DFIG), "--set", "wtg[1].wind_speed=2", *extra])
    assert r.exit_code == 2 and "Traceback" not in r.output
    assert "wtg[1].wind_speed" in r.output and "below cut-in" in r.output


def test_plant_reduce_prints_the_operating_point_and_the_nonlinear_residual() -> None:
    r = CliRunner().invoke(main, ["plant", "reduce", str(DFIG), "--set", "wind.speed=8"])
    assert r.exit_code == 0, r.output
    assert r.stdout.count("operating point: v_wind = 8 m/s") == 2
    m = re.search(r"equilibrium residual max\|dy/dt\| = (\S+)", r.stdout)
    assert m is not None and float(m.group(1)) < 1e-9
    p = with_operating_point(load_plant(DFIG), wind_speed=8.0)
    P_g = p.data.microgrid.wtgs[0].dfig.P_g  # type: ignore[union-attr]
    assert f"P_g = {P_g:.6g} pu" in r.stdout
