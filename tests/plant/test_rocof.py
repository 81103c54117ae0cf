"""The AFR's `rocof` signal: d(df)/dt of the continuous response, the right derivative at a switch."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from click.testing import CliRunner

from stlc.cli import main
from stlc.plant import load_plant
from stlc.plant.model import simulate
from tests.plant.helpers import MICROGRID, THREE_WTG

H = 1e-4  # s, central-difference step
H_FWD = 1e-6  # s, one-sided step at a switch (error O(h) there)


@pytest.fixture(scope="module")
def plant():
    return load_plant(MICROGRID, overrides={"schedule.horizon": "1"})  # 50 steps of 20 ms


def switching_schedule(T: int) -> np.ndarray:
    b = np.zeros((2, T))
    b[0, :10] = 1  # wtg1 on 0 .. 0.2 s, again from 0.6 s
    b[0, 30:] = 1
    b[1, 5:20] = 1  # wtg2 on 0.1 .. 0.4 s
    return b


def flow(A: np.ndarray, x: np.ndarray, w: np.ndarray, h: float) -> np.ndarray:
    """x(h) of ẋ = A x + w from x (the augmented matrix exponential; independent of stlc's zoh)."""
    n = len(x)
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = w
    return (scipy.linalg.expm(M * h) @ np.append(x, 1.0))[:n]


def continuous_states(p, u: np.ndarray) -> np.ndarray:
    """x(k ts), k = 0..T, of the continuous AFR under the held inputs u (m, T)."""
    xs = [np.zeros(len(p.states))]
    for k in range(p.steps):
        xs.append(flow(p.A, xs[-1], p.B @ u[:, k] + p.E @ p.d, p.ts))
    return np.array(xs)


def test_unit_and_initial_value_follow_the_swing_equation(plant) -> None:
    sig = plant.signals["rocof"]
    assert sig.unit == "Hz/s"
    assert plant.signals["df"].unit == "Hz"
    # At 0+ with no support: -f̄ ΔP_d / (2 H_d S_d) = -60 * 0.7 / (2 * 4 * 5) Hz/s (df in Hz, as f̄ multiplies).
    _, y = simulate(plant, np.zeros((2, plant.steps)))
    assert y["rocof"][0] == pytest.approx(-60 * 0.7 / (2 * 4 * 5), rel=1e-12)


def test_rocof_is_the_derivative_of_df_between_and_at_switches(plant) -> None:
    p = plant
    T = p.steps
    b = switching_schedule(T)
    u = p.input_values(b)
    _, y = simulate(p, b)
    xs = continuous_states(p, u)
    c = p.signals["df"].c
    assert np.allclose(xs @ c, y["df"], atol=1e-12)  # the samples are the continuous solution's
    w = [p.B @ u[:, k] + p.E @ p.d for k in range(T)]
    switches = [k for k in range(1, T) if np.any(b[:, k] != b[:, k - 1])]
    assert switches == [5, 10, 20, 30]
    for k in range(1, T):
        if k in switches:
            continue
        ahead = c @ flow(p.A, xs[k], w[k], H)
        behind = c @ flow(p.A, xs[k - 1], w[k - 1], p.ts - H)
        assert y["rocof"][k] == pytest.approx((ahead - behind) / (2 * H), abs=1e-6), k
    for k in switches:
        right = (c @ flow(p.A, xs[k], w[k], H_FWD) - c @ xs[k]) / H_FWD
        left = (c @ xs[k] - c @ flow(p.A, xs[k - 1], w[k - 1], p.ts - H_FWD)) / H_FWD
        assert y["rocof"][k] == pytest.approx(right, abs=1e-5), k
        # the derivative jumps by B[df] (u(k) - u(k-1)): about 0.19 Hz/s per WTG switched
        assert abs(y["rocof"][k] - left) > 0.1, k
        assert y["rocof"][k] - left == pytest.approx(p.B[0] @ (u[:, k] - u[:, k - 1]), abs=1e-4)
    # k = T: the last input is held (as for any feed-through signal)
    right = (c @ flow(p.A, xs[T], w[T - 1], H_FWD) - c @ xs[T]) / H_FWD
    assert y["rocof"][T] == pytest.approx(right, abs=1e-5)


def test_every_wtg_enters_rocof_through_its_own_coefficients() -> None:
    from stlc.plant.load import loads_plant

    p = loads_plant(THREE_WTG)
    sig = p.signals["rocof"]
    assert np.array_equal(sig.c, p.A[0]) and np.array_equal(sig.d, p.B[0])
    assert sig.offset == pytest.approx(float(p.E[0] @ p.d))
    assert np.count_nonzero(sig.d) == len(p.inputs)


def test_rocof_settles_to_zero_and_plant_show_lists_it() -> None:
    r = CliRunner().invoke(main, ["plant", "show", str(MICROGRID)])
    assert r.exit_code == 0, r.output
    row = next(line for line in r.stdout.splitlines() if line.startswith("│ rocof") and "-1.05" in line)
    assert "Hz/s" in row
    cells = [c.strip() for c in row.strip("│").split("│")]
    assert cells[2:5] == ["-1.05", "0", "0"]  # extreme at t = 0+, settling value 0 (a derivative)
