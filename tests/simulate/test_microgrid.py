"""The nonlinear microgrid against the fact sheet (../shared/docs/microgrid-parameters.md §3.3, §4, §8)."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import numpy as np
import pytest

from stlc.errors import PlantError, SimulationError
from stlc.plant.load import build_plant, load_plant
from stlc.simulate import AfrModel, Model, NonlinearMicrogrid
from stlc.simulate.build import build_microgrid
from stlc.simulate.ode import Counter, Segment

ROOT = Path(__file__).resolve().parents[2]
PLANT = ROOT / "plants" / "microgrid.toml"
PLANT_DFIG = ROOT / "plants" / "microgrid_dfig.toml"


@pytest.fixture(scope="module")
def plant6():
    return load_plant(PLANT, overrides={"schedule.horizon": "6"})


@pytest.fixture(scope="module")
def nl6(plant6):
    return NonlinearMicrogrid(plant6)


def nadir(res, key="signals"):
    sig = getattr(res, key)["df"]
    t = res.t if key == "signals" else res.sample_times
    k = int(np.argmin(sig))
    return float(sig[k]), float(t[k])


def test_equilibrium_residual_and_initial_values(nl6):
    assert nl6.equilibrium_residual < 1e-9
    v = nl6.mg.values
    # fact sheet §4, DG and network at t = 0-
    for key, val in dict(E_d=0.3087361, E_q=1.0157769, E_fd=1.3415167, T_e=0.2003632, V_d=0.3496115,
                         V_q=0.9368948, I_d=0.1959926, I_q=0.1403346, delta=0.3571564, V_ref=1.0268303,
                         x_e=0.0268303, P_load=0.5552).items():
        assert v[key] == pytest.approx(val, abs=2e-7), key
    assert v["P_wtg"] == pytest.approx(0.3552)
    assert v["Q_wtg"] == pytest.approx(-0.03456, abs=1e-5)


def test_network_jacobian_matches_finite_differences(nl6):
    mg = nl6.mg
    s = mg.system
    seg = Segment(s, np.full(s.n, -0.05), s.P_load + mg.load_step, mg.V0, Counter())
    y = mg.y0.copy()
    J = seg.jac(0.0, y)
    Jn = np.empty_like(J)
    for j in range(len(y)):
        h = 1e-6 * max(1.0, abs(y[j]))
        e = np.zeros_like(y)
        e[j] = h
        Jn[:, j] = (seg.rhs(0.0, y + e) - seg.rhs(0.0, y - e)) / (2 * h)
    scale = np.maximum(1.0, np.abs(J))
    assert np.max(np.abs(J - Jn) / scale) < 1e-5


def test_zero_schedule_without_disturbance_stays_at_rest(plant6, nl6):
    res = nl6.run(np.zeros((2, 50)), ts=0.02, disturbance=False)
    for name in ("df", "dPm", "dPv", "wtg1.dPg", "wtg2.dwr"):
        assert np.max(np.abs(res.signals[name])) < 1e-9, name
    assert np.max(np.abs(res.signals["vbus"] - 1.0)) < 1e-9


def test_no_support_nadir_matches_fact_sheet_and_afr(plant6, nl6):
    b = np.zeros((2, plant6.steps))
    res = nl6.run(b, ts=0.02)
    afr = AfrModel(plant6).run(b, ts=0.02)
    f, t = nadir(res)
    # fact sheet §8, Variant R case (a): -0.6459170 Hz at 1.025 s (on a 5 ms grid)
    assert f == pytest.approx(-0.6459170, abs=1e-5)
    assert t == pytest.approx(1.025, abs=1e-9)
    fa, ta = nadir(afr)
    assert fa == pytest.approx(-0.6607, abs=1e-4)
    assert ta == pytest.approx(1.030, abs=1e-9)
    np.testing.assert_allclose(res.t, afr.t)
    assert np.max(np.abs(res.signals["df"] - afr.signals["df"])) == pytest.approx(0.0156, abs=5e-4)
    assert res.signals["df"][-1] == pytest.approx(-0.4095, abs=5e-4)
    # the WTG's weak inertial response: small after the first 50 ms
    late = res.t >= 0.05
    assert np.max(np.abs(res.signals["wtg1.dPg"][late])) < 0.01


def test_support_case_b_matches_fact_sheet(plant6, nl6):
    b = np.zeros((2, plant6.steps))
    b[:, :100] = 1.0  # both WTGs u_s = -0.05 for 0 <= t < 2 s
    res = nl6.run(b, ts=0.02)
    f, t = nadir(res)
    assert f == pytest.approx(-0.5304966, abs=1e-5)
    assert t == pytest.approx(3.055, abs=1e-9)
    assert res.diagnostics["min_vbus"] == pytest.approx(0.9803, abs=1e-4)
    assert res.diagnostics["max_P_v"] == pytest.approx(0.3677, abs=1e-4)
    afr = AfrModel(plant6).run(b, ts=0.02)
    assert np.max(np.abs(res.signals["df"] - afr.signals["df"])) == pytest.approx(0.0330, abs=5e-4)
    # representative samples (fact sheet §8): t -> (df_NL, dPg_NL)
    for tq, df, pg in [(0.5, -0.286, 0.117), (1.0, -0.423, 0.096), (2.1, -0.365, -0.047), (3.0, -0.530, -0.040)]:
        k = int(np.argmin(np.abs(res.t - tq)))
        assert res.signals["df"][k] == pytest.approx(df, abs=1.5e-3)
        assert res.signals["wtg1.dPg"][k] == pytest.approx(pg, abs=1.5e-3)


def test_samples_are_the_fine_signals_at_sample_times(plant6, nl6):
    b = np.zeros((2, plant6.steps))
    b[0, 10:40] = 1.0
    res = nl6.run(b, ts=0.02)
    assert res.samples["df"].shape == (plant6.steps + 1,)
    idx = np.searchsorted(res.t, res.sample_times)
    np.testing.assert_allclose(res.t[idx], res.sample_times, atol=1e-12)
    for name in res.samples:
        np.testing.assert_allclose(res.samples[name], res.signals[name][idx], atol=1e-12)
    # at the switch-on sample dPg is the right limit: the instantaneous algebraic feed-through of
    # u_ie through v_qr (the current loop has not moved yet) lowers the rotor power ...
    assert res.samples["wtg1.dPg"][10] < res.samples["wtg1.dPg"][9] - 0.02
    # ... and one sample later the current loop has delivered the support
    assert res.samples["wtg1.dPg"][11] > 0.05
    assert abs(res.samples["wtg2.dPg"][10] - res.samples["wtg2.dPg"][9]) < 0.01


def test_tolerance_choice_fast(plant6, nl6):
    """A 10x tighter tolerance changes df by < 1e-4 Hz (the slow test compares with 1e-8)."""
    b = np.zeros((2, 100))
    b[0, 5:40] = 1.0
    b[1, 20:60] = 1.0
    plant = load_plant(PLANT, overrides={"schedule.horizon": "2"})
    base = NonlinearMicrogrid(plant).run(b, ts=0.02)
    tight = NonlinearMicrogrid(plant, rtol=nl6.rtol / 10, atol=nl6.atol / 10).run(b, ts=0.02)
    assert np.max(np.abs(base.signals["df"] - tight.signals["df"])) < 1e-4


@pytest.mark.slow
def test_tolerance_choice_against_tight_reference(plant6):
    for pattern in ("none", "b", "staggered"):
        b = np.zeros((2, plant6.steps))
        if pattern == "b":
            b[:, :100] = 1.0
        elif pattern == "staggered":
            b[0, 0:60] = b[0, 100:130] = 1.0
            b[1, 5:65] = b[1, 105:135] = 1.0
        base = NonlinearMicrogrid(plant6).run(b, ts=0.02)
        ref = NonlinearMicrogrid(plant6, rtol=1e-8, atol=1e-10).run(b, ts=0.02)
        assert np.max(np.abs(base.signals["df"] - ref.signals["df"])) < 1e-4, pattern


def test_trigger_starts_the_schedule_at_the_threshold(plant6, nl6):
    b = np.zeros((2, 100))
    b[:, :50] = 1.0
    res = nl6.run(b, ts=0.02, trigger=0.1)
    unsupported = nl6.run(np.zeros((2, 100)), ts=0.02)
    # the first instant the unsupported |df| reaches 0.1 Hz
    first = unsupported.t[np.argmax(np.abs(unsupported.signals["df"]) >= 0.1)]
    assert first - 0.005 <= res.t_trigger <= first
    assert res.samples["df"][0] == pytest.approx(-0.1, abs=1e-7)
    np.testing.assert_allclose(res.sample_times, res.t_trigger + 0.02 * np.arange(101))
    before = res.t < res.t_trigger
    assert np.max(np.abs(res.signals["df"][before] - np.interp(res.t[before], unsupported.t,
                                                               unsupported.signals["df"]))) < 1e-4
    assert res.samples["wtg1.dPg"][1] > 0.05  # support on from the trigger
    assert res.t[-1] == pytest.approx(res.t_trigger + 2.0)


def test_trigger_never_reached_is_an_error(nl6):
    with pytest.raises(SimulationError, match="never reaches"):
        nl6.run(np.zeros((2, 10)), ts=0.02, trigger=5.0)


def test_dwr_is_in_the_afr_state_unit():
    p_paper = load_plant(PLANT)
    p_dfig = load_plant(PLANT_DFIG)
    paper = NonlinearMicrogrid(p_paper)
    own = NonlinearMicrogrid(p_dfig)
    np.testing.assert_allclose(own.dwr_scale, 1.0)
    np.testing.assert_allclose(paper.dwr_scale, 2.5741 / 0.2836607, rtol=1e-6)
    b = np.zeros((2, 60))
    b[:, :30] = 1.0
    r_own = own.run(b, ts=0.02)
    r_afr = AfrModel(p_dfig).run(np.pad(b, ((0, 0), (0, p_dfig.steps - 60))), ts=0.02)
    # same unit: the nonlinear Δω_r follows the SMA model's state (the nonlinear WTG gives a
    # little more energy than the first-order model, fact sheet §8: within 25 %, not a factor 9)
    k = np.searchsorted(r_afr.t, 0.6)
    assert r_own.signals["wtg1.dwr"][k] == pytest.approx(r_afr.signals["wtg1.dwr"][k], rel=0.25)
    r_paper = paper.run(b, ts=0.02)
    np.testing.assert_allclose(r_paper.signals["wtg1.dwr"], paper.dwr_scale[0] * r_own.signals["wtg1.dwr"],
                               atol=1e-9)


def test_models_satisfy_the_protocol(plant6, nl6):
    assert isinstance(nl6, Model)
    assert isinstance(AfrModel(plant6), Model)
    assert set(AfrModel(plant6).signal_names()) <= set(nl6.signal_names())


def test_bad_schedule_shape(nl6):
    with pytest.raises(ValueError, match="shape"):
        nl6.run(np.zeros((3, 10)), ts=0.02)
    with pytest.raises(ValueError, match="0 and 1"):
        nl6.run(np.full((2, 10), 0.5), ts=0.02)


def _tree() -> dict:
    return tomllib.loads(PLANT.read_text())


def test_missing_nonlinear_table_is_a_plant_error():
    tree = _tree()
    del tree["nonlinear"]
    with pytest.raises(PlantError, match="nonlinear"):
        build_microgrid(build_plant(tree, path="x.toml").data, path="x.toml")


def test_missing_dfig_data_is_a_plant_error():
    tree = _tree()
    del tree["nonlinear"]["dfig"]
    with pytest.raises(PlantError) as info:
        build_microgrid(build_plant(tree, path="x.toml").data, path="x.toml")
    assert info.value.key == "wtg[0]"


def test_inconsistent_bus_voltage_is_a_plant_error():
    tree = _tree()
    tree["nonlinear"]["network"]["bus_voltage"] = 1.05
    with pytest.raises(PlantError) as info:
        build_microgrid(build_plant(tree, path="x.toml").data, path="x.toml")
    assert info.value.key == "nonlinear.network.bus_voltage"


def test_voltage_collapse_is_a_simulation_error():
    # ten full-size WTGs on the 5 MVA DG: the 0.7 MW step has no network solution at t = 0+
    tree = _tree()
    tree["wtg"] = [dict(copy.deepcopy(tree["wtg"][0]), name=f"wtg{i + 1}") for i in range(10)]
    nl = NonlinearMicrogrid(build_plant(tree, path="ten.toml"))
    assert nl.equilibrium_residual < 1e-9
    with pytest.raises(SimulationError, match="network"):
        nl.run(np.zeros((10, 5)), ts=0.02)


def test_many_wtgs_vectorised():
    tree = _tree()
    tree["wtg"] = [dict(copy.deepcopy(tree["wtg"][0]), name=f"wtg{i + 1}", base=2.22 / 5) for i in range(5)]
    plant = build_plant(tree, path="five.toml")
    nl = NonlinearMicrogrid(plant)
    assert nl.equilibrium_residual < 1e-9
    # five WTGs of a fifth of the capacity, all on: the same as the two-WTG plant, all on
    b5 = np.zeros((5, 50))
    b5[:, :25] = 1.0
    b2 = np.zeros((2, 50))
    b2[:, :25] = 1.0
    r5 = nl.run(b5, ts=0.02)
    r2 = NonlinearMicrogrid(load_plant(PLANT)).run(b2, ts=0.02)
    assert np.max(np.abs(r5.signals["df"] - r2.signals["df"])) < 1e-5
    np.testing.assert_allclose(r5.signals["wtg3.dPg"], r2.signals["wtg1.dPg"], atol=1e-4)


def test_linear_plant_has_no_nonlinear_model():
    plant = load_plant(ROOT / "plants" / "linear_example.toml")
    with pytest.raises(PlantError, match="microgrid"):
        NonlinearMicrogrid(plant)


def test_valve_limit_is_non_windup():
    plant = load_plant(PLANT, overrides={"nonlinear.dg.P_v_max": "0.3"})
    nl = NonlinearMicrogrid(plant)
    res = nl.run(np.zeros((2, plant.steps)), ts=0.02)
    P_v = res.signals["dPv"] + nl.mg.y0[4]
    # the clamp is not event-located: the valve may pass the limit within one step, by < 2e-4 pu
    assert 0.3 <= P_v.max() < 0.3 + 2e-4
    held = P_v > 0.2999
    assert held.sum() > 100  # it stays at the limit ...
    assert np.ptp(P_v[held]) < 2e-4  # ... without winding up
    assert res.signals["df"].min() < -1.0  # and the frequency falls further than with 0.4 pu
