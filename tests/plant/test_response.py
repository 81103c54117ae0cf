"""The unsupported response `stlc plant show` reports: nadir, its time, settling value."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate

from stlc.plant import load_plant
from stlc.plant.response import steady_state, unsupported_extrema
from tests.plant.helpers import LINEAR, MICROGRID


def test_paper_nadir_against_fine_integration() -> None:
    p = load_plant(MICROGRID)
    ext = {e.signal: e for e in unsupported_extrema(p)}
    df = ext["df"]
    w = p.E @ p.d
    t = np.linspace(0, 4, 40001)
    sol = scipy.integrate.solve_ivp(lambda s, z: p.A @ z + w, (0, 4), np.zeros(5), t_eval=t, rtol=1e-12, atol=1e-14)
    k = int(np.argmin(sol.y[0]))
    assert df.value == pytest.approx(sol.y[0, k], abs=1e-8)
    assert df.time == pytest.approx(t[k], abs=2e-4)
    assert df.value <= sol.y[0].min() + 1e-10  # refined: at least as deep as any grid sample
    assert df.settling == pytest.approx(-0.42)  # −f R k_d ΔP_d
    assert df.unit == "Hz"
    # the fact sheet's AFR nadir (same model): −0.6607 Hz at 1.030 s
    assert df.value == pytest.approx(-0.6607, abs=5e-5) and df.time == pytest.approx(1.030, abs=1e-3)
    # no support: the WTGs do nothing
    assert ext["wtg1.dPg"].value == 0.0 and ext["wtg1.dwr"].value == 0.0


def test_linear_monotone_response_peaks_at_the_end() -> None:
    p = load_plant(LINEAR)
    y = next(e for e in unsupported_extrema(p) if e.signal == "y")
    assert y.time == pytest.approx(2.0) and y.value == pytest.approx(-0.3 * (1 - np.exp(-2.0)))
    assert steady_state(p)[0] == pytest.approx(-0.3)


def test_integrator_has_no_settling_value() -> None:
    from stlc.plant import loads_plant

    p = loads_plant(
        'kind = "linear"\n[[state]]\nname = "x"\n[matrices]\nA = 0.0\nE = [[1.0]]\ndisturbance = 2.0\n'
        "[schedule]\nts = 0.1\nhorizon = 1.0\n"
    )
    (x,) = unsupported_extrema(p)
    assert x.settling is None and steady_state(p) is None
    assert x.value == pytest.approx(2.0) and x.time == pytest.approx(1.0)  # x(t) = 2 t


def test_unstable_plant_has_no_settling_value() -> None:
    # x' = x + d has the equilibrium x = -d but runs away from it: no "settling value" to report.
    from stlc.plant import loads_plant

    p = loads_plant(
        'kind = "linear"\n[[state]]\nname = "x"\n[matrices]\nA = 1.0\nE = [[1.0]]\ndisturbance = 2.0\n'
        "[schedule]\nts = 0.1\nhorizon = 1.0\n"
    )
    (x,) = unsupported_extrema(p)
    assert x.settling is None and steady_state(p) is None
    assert x.value == pytest.approx(2.0 * (np.e - 1.0))  # x(t) = 2 (e^t - 1), largest at t = 1


def test_a_long_horizon_keeps_the_nadir_on_the_fine_grid() -> None:
    # 400 000 s at ts/20 = 1 ms would be 4e8 grid points (149 GiB); a uniform coarse grid
    # instead missed the nadir at 1.03 s and reported the settling value as the extreme.
    p = load_plant(MICROGRID, overrides={"schedule.horizon": "400000"})
    df = next(e for e in unsupported_extrema(p) if e.signal == "df")
    assert df.value == pytest.approx(-0.660661, abs=1e-6) and df.time == pytest.approx(1.0304, abs=1e-3)
