"""Trigger alignment: x0 is the unsupported AFR state when |df| first reaches the threshold."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate

from stlc.errors import PlantError
from stlc.plant import load_plant
from stlc.plant.trigger import first_crossing
from tests.plant.helpers import LINEAR, MICROGRID


def _unsupported(p, t: float) -> np.ndarray:
    """The unsupported AFR state at t, by an independent numerical integration."""
    w = p.E @ p.d
    if t == 0:
        return np.zeros(len(p.states))
    sol = scipy.integrate.solve_ivp(lambda s, z: p.A @ z + w, (0, t), np.zeros(len(p.states)), rtol=1e-12, atol=1e-14)
    return sol.y[:, -1]


@pytest.mark.parametrize("threshold", [0.05, 0.1, 0.3, 0.6])
def test_trigger_state_is_on_the_threshold(threshold: float) -> None:
    p = load_plant(MICROGRID, overrides={"trigger.threshold": str(threshold)})
    t = p.trigger_time
    assert t is not None and p.trigger_threshold == threshold
    ref = _unsupported(p, t)
    np.testing.assert_allclose(p.x0, ref, atol=1e-9)
    assert abs(p.x0[0]) == pytest.approx(threshold, abs=1e-9)
    # it is the *first* crossing: strictly below the threshold a little earlier
    assert abs(_unsupported(p, t * (1 - 1e-6))[0]) < threshold
    # WTG states are untouched before the trigger (no support yet)
    assert np.all(p.x0[3:] == 0.0)


def test_trigger_never_reached_names_the_key() -> None:
    with pytest.raises(PlantError) as e:
        load_plant(MICROGRID, overrides={"trigger.threshold": "0.7"})  # nadir is 0.6607 Hz
    assert e.value.key == "trigger.threshold"
    assert "never reaches" in e.value.detail and "microgrid.toml" in str(e.value)


def test_trigger_on_the_linear_example_is_ln3() -> None:
    # y' = -y - 0.3 from 0: |y| = 0.3 (1 - e^{-t}) = 0.2 at t = ln 3
    p = load_plant(LINEAR, overrides={"trigger.threshold": "0.2", "trigger.signal": "y"})
    assert p.trigger_time == pytest.approx(math.log(3.0), abs=1e-10)
    assert p.x0[0] == pytest.approx(-0.2, abs=1e-12)


def test_trigger_already_met_at_start() -> None:
    A = np.array([[-1.0]])
    hit = first_crossing(A, np.array([0.0]), np.array([1.0]), np.array([0.5]), 0.4, 1.0, dt=0.01)
    assert hit is not None and hit.time == 0.0


def test_trigger_signal_must_exist() -> None:
    with pytest.raises(PlantError) as e:
        load_plant(MICROGRID, overrides={"trigger.threshold": "0.1", "trigger.signal": "dF"})
    assert e.value.key == "trigger.signal" and "did you mean 'df'" in str(e.value)


def test_discrete_only_plant_triggers_on_a_sample(tmp_path) -> None:
    text = LINEAR.read_text().replace("discrete", "x")
    text = text.replace('kind = "linear"', 'kind = "linear"\ndiscrete = true')
    text = text.replace("A = ", "Ad = ").replace("B = ", "Bd = ").replace("E = ", "Ed = ")
    text = text.replace("[[-1.0, 0.5],\n     [0.0, -2.0]]", "[[0.9, 0.0],\n     [0.0, 0.5]]")
    f = tmp_path / "d.toml"
    f.write_text(text + '\n[trigger]\nthreshold = 0.5\nsignal = "y"\n')
    p = load_plant(f)
    # y(k+1) = 0.9 y(k) - 0.3: |y| = 3 (1 - 0.9^k) first >= 0.5 at k = 2 (0.3, 0.57)
    assert p.trigger_time == pytest.approx(0.2)
    assert p.x0[0] == pytest.approx(-0.57)
