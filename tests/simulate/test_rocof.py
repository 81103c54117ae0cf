"""The nonlinear model's `rocof` output: f_nominal dω_d/dt from the right-hand side, right limit at a switch."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from stlc.plant.load import load_plant
from stlc.simulate import AfrModel, NonlinearMicrogrid

PLANT = Path(__file__).resolve().parents[2] / "plants" / "microgrid.toml"


@pytest.fixture(scope="module")
def plant():
    return load_plant(PLANT, overrides={"schedule.horizon": "0.5"})  # 25 steps of 20 ms


def off_at(T: int, k: int) -> np.ndarray:
    """wtg1 on for the first k steps, wtg2 never: a switch-on at 0 and a switch-off at k."""
    b = np.zeros((2, T))
    b[0, :k] = 1
    return b


def test_rocof_integrates_to_df_between_samples(plant) -> None:
    nl = NonlinearMicrogrid(plant, plot_step=1e-3)
    res = nl.run(off_at(plant.steps, 21), ts=plant.ts)
    assert res.units["rocof"] == "Hz/s"
    t, f, r = res.t, res.signals["df"], res.signals["rocof"]
    edges = np.searchsorted(t, res.sample_times - 1e-9)
    errors = []
    for k in range(plant.steps):
        a, b = edges[k], edges[k + 1]
        # t[a] .. t[b-1] lie in step k's piece (t[b] is the next sample, the right limit if it switches)
        errors.append(abs(np.trapezoid(r[a:b], t[a:b]) - (f[b - 1] - f[a])))
    assert max(errors) < 1e-4  # measured 2e-5 Hz; df moves by ~0.017 Hz per step here
    # loose, on the samples alone: the step's difference quotient against the trapezoid of its ends,
    # away from the start and the switch-off (where the electrical transient of ~5 ms lives)
    s = res.samples
    quotient = np.diff(s["df"]) / plant.ts
    trapezoid = 0.5 * (s["rocof"][:-1] + s["rocof"][1:])
    calm = [k for k in range(2, plant.steps) if k not in (20, 21)]
    assert np.max(np.abs(quotient - trapezoid)[calm]) < 0.01
    # and a central difference on the fine grid, away from the transients
    mid = t[1:-1]
    central = (f[2:] - f[:-2]) / (t[2:] - t[:-2])
    away = (mid > 0.05) & (np.abs(mid - 0.42) > 0.01)
    assert np.max(np.abs(central - r[1:-1])[away]) < 0.005


@pytest.mark.parametrize("before, after", [(1.0, 0.0), (0.0, 1.0)])
def test_a_switch_sample_takes_the_right_derivative(before: float, after: float) -> None:
    p = load_plant(PLANT, overrides={"schedule.horizon": "0.1"})
    b = np.array([[before] * 2 + [after] * 3] * 2)  # both WTGs switch at k = 2 (0.04 s)
    h = 1e-5
    res = NonlinearMicrogrid(p, plot_step=h).run(b, ts=p.ts)
    t, f = res.t, res.signals["df"]
    i, j, g = (int(np.argmin(np.abs(t - tt))) for tt in (0.04, 0.04 + h, 0.04 - h))
    right = (f[j] - f[i]) / (t[j] - t[i])
    left = (f[i] - f[g]) / (t[i] - t[g])
    sample = res.samples["rocof"][2]
    assert sample == pytest.approx(right, abs=0.02)  # dense output's slope at a piece start: ~0.01 off
    assert abs(sample - left) > 0.1  # the derivative jumps at the switch (by ~0.13-0.16 Hz/s here)


def test_afr_and_nonlinear_rocof_agree_without_support(plant) -> None:
    zero = np.zeros((2, plant.steps))
    afr = AfrModel(plant).run(zero, ts=plant.ts).samples["rocof"]
    nl = NonlinearMicrogrid(plant).run(zero, ts=plant.ts).samples["rocof"]
    assert afr[0] == pytest.approx(-1.05)
    # t = 0+: the nonlinear model's bus voltage dips with the step and the WTGs' power with it (-1.11 Hz/s)
    assert abs(nl[0] - afr[0]) < 0.1
    assert np.max(np.abs(nl[1:] - afr[1:])) < 0.05  # measured 0.028 Hz/s


def test_at_a_switch_on_the_nonlinear_rocof_first_moves_the_other_way(plant) -> None:
    """docs/plants.md: the DFIG's power dips for a few ms at switch-on, so the nonlinear right derivative
    there is *more* negative than the AFR's; one step later the two agree again."""
    b = off_at(plant.steps, 21)
    afr = AfrModel(plant).run(b, ts=plant.ts).samples["rocof"]
    nl = NonlinearMicrogrid(plant).run(b, ts=plant.ts).samples["rocof"]
    assert nl[0] < afr[0] - 0.2  # measured -1.185 against -0.856 Hz/s
    calm = [k for k in range(1, plant.steps + 1) if k != 21]
    assert np.max(np.abs(nl[calm] - afr[calm])) < 0.06
