"""The DFIG model and its SMA reduction against the fact sheet (../shared/docs/microgrid-parameters.md)."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from stlc.errors import PlantError
from stlc.plant import dfig
from stlc.plant.dfig_params import DfigParams, parse_dfig
from stlc.plant.schema import Table
from stlc.plant.sma import participation_share, reduce, sma

ROOT = Path(__file__).resolve().parents[2]
DFIG_PLANT = ROOT / "plants" / "microgrid_dfig.toml"


def dfig_tree() -> dict:
    tree = tomllib.loads(DFIG_PLANT.read_text())
    return copy.deepcopy(tree["wtg"][0]["dfig"])


def params(tree: dict | None = None, **kw) -> DfigParams:
    return parse_dfig(Table(tree if tree is not None else dfig_tree(), path="t.toml", key="wtg[0].dfig"),
                           base_mva=1.11, **kw)


@pytest.fixture(scope="module")
def red():
    return reduce(params())


def test_sma_coefficients_variant_r(red):
    # fact sheet §1, Variant R: A -0.27703, B 0.28366, C 2.31521, D -2.33455
    assert red.A == pytest.approx(-0.27703, abs=1e-5)
    assert red.B == pytest.approx(0.28366, abs=1e-5)
    assert red.C == pytest.approx(2.31521, abs=1e-5)
    assert red.D == pytest.approx(-2.33455, abs=1e-5)
    assert red.B * red.C == pytest.approx(0.65673, abs=1e-5)


def test_selected_mode_is_largest_rotor_speed_participation(red):
    assert red.participation.sum() == pytest.approx(1.0)
    assert red.selected == int(np.argmax(red.participation))
    assert red.participation[red.selected] == pytest.approx(0.989, abs=1e-3)
    # A_rd = λ_r identically (λ_r is an eigenvalue of A)
    assert red.A == pytest.approx(red.lambda_r.real, rel=1e-10)


def test_eigenvalues_variant_r(red):
    expected = [-783.64, -580.55, -10.015 + 0.874j, -10.015 - 0.874j, -10.000, -9.921,
                -8.669 + 365.07j, -8.669 - 365.07j, -3.633, -0.27703]
    got = sorted(red.eigenvalues, key=lambda z: (z.real, z.imag))
    for e in sorted(expected, key=lambda z: (complex(z).real, complex(z).imag)):
        assert min(abs(g - e) for g in got) < 2e-3 + 1e-4 * abs(e), e  # printed to 3-5 digits


def test_d_identity_independent_of_machine(red):
    p = params()
    eta, P = p.eta, p.P_g
    assert red.D == pytest.approx(-1.0 / (eta * (1.42 - 1.34 * eta * P)), rel=1e-9)


def test_equilibrium_matches_fact_sheet(red):
    eq = red.equilibrium
    assert eq.residual < 1e-9
    expect_x = [0.0017904, 1.0158839, 0.2435528, 1.0446933, 1.1698195, 1.1698195, -0.6911849, 0.2676311,
                0.0092056, 0.0045684]
    np.testing.assert_allclose(eq.x, expect_x, atol=2e-7)
    v = eq.values
    for key, val in dict(i_qs=-0.6906037, i_ds=0.0778421, i_qr=0.7340861, i_dr=0.2676311, v_qr=-0.1656639,
                         v_dr=0.0456421, T_e=0.7017125, P_m=0.8208770, P_s=0.6906037, P_r=0.1093963).items():
        assert v[key] == pytest.approx(val, abs=2e-7), key
    assert eq.turbine.radius == pytest.approx(31.4085, abs=1e-3)
    assert eq.turbine.gear_ratio == pytest.approx(57.0012, abs=1e-3)
    assert eq.turbine.cp == pytest.approx(0.48001, abs=1e-5)


def test_complex_step_jacobian_matches_finite_differences(red):
    p = params()
    c = dfig.coeffs([(p, red.equilibrium.turbine)])
    x0 = red.equilibrium.x
    J = np.empty((10, 10))
    for j in range(10):
        h = 1e-6 * max(1.0, abs(x0[j]))
        e = np.zeros(10)
        e[j] = h
        fp = dfig.state_derivative(c, (x0 + e)[:, None], p.v_ds, p.v_qs, p.omega_s, 0.0)[:, 0]
        fm = dfig.state_derivative(c, (x0 - e)[:, None], p.v_ds, p.v_qs, p.omega_s, 0.0)[:, 0]
        J[:, j] = (fp - fm) / (2 * h)
    np.testing.assert_allclose(red.A_sys, J, rtol=1e-5, atol=1e-4)


def step_full(red, u: float, t: np.ndarray) -> np.ndarray:
    """ΔP_g of the full linear model for a step u at t = 0, exactly (matrix exponential)."""
    n = red.A_sys.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = red.A_sys
    M[:n, n] = red.B_sys[:, 0] * u
    out = []
    for tk in t:
        x = scipy.linalg.expm(M * tk)[:n, n]
        out.append(float(red.C_sys[0] @ x + red.D_sys[0, 0] * u))
    return np.array(out)


def test_reduced_step_response_follows_full_linear_model(red):
    u = -0.05
    t = np.linspace(0.0, 6.0, 121)
    full = step_full(red, u, t)
    reduced = red.D * u + red.C * red.B * u / red.A * (np.exp(red.A * t) - 1.0)
    late = t >= 0.05
    err = np.max(np.abs(full[late] - reduced[late]))
    # fact sheet §1: max error 0.0035 pu for t >= 50 ms
    assert err < 0.004
    assert np.max(np.abs(full[late])) > 0.05  # the response is not trivially small


def test_sma_formulas_on_a_hand_example():
    # two states, r = 0: z is a single state; A_rd must equal the eigenvalue that is used
    A = np.array([[-1.0, 0.5], [0.2, -10.0]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 2.0]])
    D = np.array([[0.5]])
    lam, share = participation_share(A, 0)
    k = int(np.argmax(share))
    a, b, c, d = sma(A, B, C, D, float(lam[k].real), r=0)
    assert a == pytest.approx(lam[k].real, rel=1e-12)
    assert b == pytest.approx(0.5 * (1 / 10.0))
    assert d == pytest.approx(0.5 + 2.0 / 10.0)
    assert c == pytest.approx(1.0 + 2.0 * 0.2 / (lam[k].real + 10.0))


def test_variant_p_slowest_real_mode():
    tree = dfig_tree()
    tree["H_T"] = 0.4066
    tree["control"].update(KP_T=0.5, KI_T=0.2595)
    tree["turbine"]["tsr_ratio"] = 1.0074
    tree["mode_selection"] = "slowest_real"
    r = reduce(params(tree))
    assert r.coefficients == pytest.approx((-0.27701, 2.57429, 0.25470, -2.33455), abs=2e-5)
    assert r.participation[r.selected] == pytest.approx(0.169, abs=2e-3)


def test_given_radius_and_gear_must_be_consistent():
    red = reduce(params())
    tree = dfig_tree()
    tree["turbine"].update(radius=red.equilibrium.turbine.radius, gear_ratio=red.equilibrium.turbine.gear_ratio)
    again = reduce(params(tree))
    assert again.coefficients == pytest.approx(red.coefficients, rel=1e-8)
    tree["turbine"]["radius"] = 30.0
    with pytest.raises(PlantError, match="wtg\\[0\\].dfig.turbine.radius"):
        reduce(params(tree))


@pytest.mark.parametrize(
    ("edit", "key", "message"),
    [
        (lambda t: t.pop("H_T"), "wtg[0].dfig.H_T", "missing key"),
        (lambda t: t.update(H_T=-1.0), "wtg[0].dfig.H_T", "positive"),
        (lambda t: t.update(H_t=3.0), "wtg[0].dfig.H_t", "did you mean 'H_T'"),
        (lambda t: t["control"].update(KI_T="x"), "wtg[0].dfig.control.KI_T", "expected a number"),
        (lambda t: t["turbine"].update(radius=31.0), "wtg[0].dfig.turbine.gear_ratio", "both"),
        (lambda t: t["turbine"].update(cp=[1.0, 2.0]), "wtg[0].dfig.turbine.cp", "shape"),
        (lambda t: t.update(mode_selection="slowest"), "wtg[0].dfig.mode_selection", "expected one of"),
        (lambda t: t["operating_point"].update(P_g=5.0), "wtg[0].dfig.operating_point.P_g", "MPPT"),
        (lambda t: t.pop("control"), "wtg[0].dfig.control", "missing key"),
    ],
)
def test_bad_dfig_tables(edit, key, message):
    tree = dfig_tree()
    edit(tree)
    with pytest.raises(PlantError) as info:
        params(tree)
    assert info.value.key == key
    assert message in str(info.value)
