"""Exact ZOH discretisation: against scipy.signal.cont2discrete and a fine-step integration."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate
import scipy.signal
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from stlc.plant import load_plant, simulate
from stlc.plant.discretize import affine_grid, affine_state, zoh
from tests.plant.helpers import LINEAR, MICROGRID


def test_zoh_matches_cont2discrete_on_the_paper_plant() -> None:
    p = load_plant(MICROGRID)
    BE = np.hstack([p.B, p.E])
    Ad, BEd, *_ = scipy.signal.cont2discrete((p.A, BE, np.eye(5), np.zeros((5, 3))), p.ts, method="zoh")
    np.testing.assert_allclose(p.Ad, Ad, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(p.Bd, BEd[:, :2], rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(p.Ed, BEd[:, 2:], rtol=1e-10, atol=1e-13)


@given(
    A=arrays(np.float64, (3, 3), elements=st.floats(-3, 3)),
    B=arrays(np.float64, (3, 2), elements=st.floats(-2, 2)),
    ts=st.floats(0.01, 0.5),
)
def test_zoh_matches_cont2discrete_random(A: np.ndarray, B: np.ndarray, ts: float) -> None:
    E = B[:, :1] * 0.5 + 0.1
    Ad, Bd, Ed = zoh(A, B, E, ts)
    ref = scipy.signal.cont2discrete((A, np.hstack([B, E]), np.eye(3), np.zeros((3, 3))), ts, method="zoh")
    scale = max(1.0, float(np.abs(ref[0]).max()))
    np.testing.assert_allclose(Ad, ref[0], rtol=1e-9, atol=1e-11 * scale)
    np.testing.assert_allclose(np.hstack([Bd, Ed]), ref[1], rtol=1e-9, atol=1e-11 * scale)


def test_zoh_with_singular_A_is_the_integral() -> None:
    # ẋ = u (A = 0): Bd must be ts, which the A^{-1}(e^{A ts} − I) formula cannot give.
    Ad, Bd, Ed = zoh(np.zeros((1, 1)), np.ones((1, 1)), 2 * np.ones((1, 1)), 0.3)
    assert Ad.item() == pytest.approx(1.0) and Bd.item() == pytest.approx(0.3) and Ed.item() == pytest.approx(0.6)


def test_zoh_is_not_euler() -> None:
    p = load_plant(MICROGRID)
    euler = np.eye(5) + p.A * p.ts
    assert np.abs(p.Ad - euler).max() > 1e-3  # the exact map differs visibly from Euler at 20 ms


def _piecewise_ivp(p, schedule: np.ndarray) -> np.ndarray:
    """x(k ts) by integrating the continuous AFR step by step with tight tolerances."""
    u = p.input_values(schedule)
    w = p.E @ p.d
    xs = [p.x0.copy()]
    x = p.x0.copy()
    for k in range(p.steps):
        rhs = lambda t, z, uk=u[:, k]: p.A @ z + p.B @ uk + w  # noqa: E731
        sol = scipy.integrate.solve_ivp(rhs, (0.0, p.ts), x, method="DOP853", rtol=1e-12, atol=1e-14)
        x = sol.y[:, -1]
        xs.append(x)
    return np.array(xs)


def test_discrete_plant_matches_fine_integration_with_switching_support() -> None:
    p = load_plant(MICROGRID, overrides={"schedule.horizon": "1.0"})
    rng = np.random.default_rng(7)
    schedule = (rng.random((2, p.steps)) < 0.4).astype(float)
    X, signals = simulate(p, schedule)
    ref = _piecewise_ivp(p, schedule)
    np.testing.assert_allclose(X, ref, rtol=0, atol=1e-9)
    # and the frequency itself moved: the check is not vacuous
    assert np.abs(signals["df"]).max() > 0.1


def test_linear_example_matches_fine_integration() -> None:
    p = load_plant(LINEAR)
    schedule = np.vstack([np.r_[np.ones(8), np.zeros(12)], np.linspace(-1, 1, 20)])
    X, _ = simulate(p, schedule)
    np.testing.assert_allclose(X, _piecewise_ivp(p, schedule), rtol=0, atol=1e-10)


def test_affine_grid_and_state_agree() -> None:
    p = load_plant(MICROGRID)
    w = p.E @ p.d
    xs = affine_grid(p.A, w, np.zeros(5), 0.01, 150)
    np.testing.assert_allclose(xs[150], affine_state(p.A, w, np.zeros(5), 1.5), atol=1e-12)
    sol = scipy.integrate.solve_ivp(lambda t, z: p.A @ z + w, (0, 1.5), np.zeros(5), rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(xs[150], sol.y[:, -1], atol=1e-10)
