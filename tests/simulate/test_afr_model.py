"""The AFR adapter behind the model protocol, and a user-defined model."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from stlc.errors import SimulationError
from stlc.plant.load import load_plant
from stlc.plant.model import simulate
from stlc.simulate import AfrModel, Model, SimResult, make_model
from stlc.simulate.base import sample_grid

ROOT = Path(__file__).resolve().parents[2]
PLANT = ROOT / "plants" / "microgrid.toml"


def schedule(m: int, T: int) -> np.ndarray:
    b = np.zeros((m, T))
    b[0, 3:40] = 1.0
    b[1, 20:90] = 1.0
    return b


def test_samples_are_the_discrete_plant():
    plant = load_plant(PLANT)
    b = schedule(2, plant.steps)
    res = AfrModel(plant).run(b, ts=plant.ts)
    _, expected = simulate(plant, b)
    for name, sig in expected.items():
        np.testing.assert_array_equal(res.samples[name], sig)
    assert res.t_trigger == 0.0
    np.testing.assert_allclose(res.sample_times, plant.ts * np.arange(plant.steps + 1))


def test_fine_grid_is_the_exact_continuous_response():
    plant = load_plant(PLANT, overrides={"schedule.horizon": "2"})
    fine = load_plant(PLANT, overrides={"schedule.horizon": "2", "schedule.ts": "0.005"})
    b = schedule(2, plant.steps)
    res = AfrModel(plant, plot_step=0.005).run(b, ts=plant.ts)
    _, ref = simulate(fine, np.repeat(b, 4, axis=1))  # the same input, held over four fine steps
    np.testing.assert_allclose(res.t, 0.005 * np.arange(fine.steps + 1), atol=1e-12)
    for name in ("df", "dPm", "wtg1.dwr", "wtg2.dPg"):
        np.testing.assert_allclose(res.signals[name], ref[name], atol=1e-12)


def test_trigger_aligned_plant():
    plant = load_plant(PLANT, overrides={"trigger.threshold": "0.1"})
    assert plant.trigger_time is not None
    model = AfrModel(plant)
    res = model.run(np.zeros((2, plant.steps)), ts=plant.ts, trigger=0.1)
    assert res.t_trigger == pytest.approx(plant.trigger_time)
    assert res.samples["df"][0] == pytest.approx(-0.1, abs=1e-9)
    # before the trigger: the unsupported response from rest, continuous into the first sample
    before = res.t < res.t_trigger
    assert before.sum() > 3
    assert res.signals["df"][0] == 0.0
    assert abs(res.signals["df"][before][-1]) < 0.1
    with pytest.raises(SimulationError, match="trigger"):
        model.run(np.zeros((2, plant.steps)), ts=plant.ts)


def test_no_disturbance_zero_schedule_is_zero():
    plant = load_plant(PLANT)
    res = AfrModel(plant).run(np.zeros((2, plant.steps)), ts=plant.ts, disturbance=False)
    for sig in res.signals.values():
        assert np.max(np.abs(sig)) == 0.0


def test_wrong_ts_or_length():
    plant = load_plant(PLANT)
    with pytest.raises(SimulationError, match="ts"):
        AfrModel(plant).run(np.zeros((2, plant.steps)), ts=0.01)
    with pytest.raises(SimulationError, match="steps"):
        AfrModel(plant).run(np.zeros((2, 5)), ts=plant.ts)


class Static:
    """A user model: frequency follows the total support instantly (docs/nonlinear.md example)."""

    name = "static"

    def signal_names(self) -> tuple[str, ...]:
        return ("df",)

    def run(self, inputs: np.ndarray, *, ts: float, trigger: float | None = None) -> SimResult:
        b = np.asarray(inputs, dtype=float)
        T = b.shape[1]
        t = sample_grid(0.0, ts, T)
        df = -0.5 + 0.1 * np.append(b.sum(axis=0), b[:, -1].sum())
        return SimResult(model=self.name, t_trigger=0.0, ts=ts, t=t, signals={"df": df}, sample_times=t,
                         samples={"df": df}, units={"df": "Hz"})


def test_a_user_model_satisfies_the_protocol():
    m = Static()
    assert isinstance(m, Model)
    res = m.run(np.ones((2, 4)), ts=0.1)
    assert res.steps == 4
    np.testing.assert_allclose(res.samples["df"], -0.3)


def test_make_model():
    plant = load_plant(PLANT)
    assert make_model("afr", plant).name == "afr"
    assert make_model("nonlinear", plant).name == "nonlinear"
    with pytest.raises(ValueError, match="unknown model"):
        make_model("spice", plant)


def test_linear_plant_with_a_continuous_input():
    plant = load_plant(ROOT / "plants" / "linear_example.toml")
    b = np.zeros((2, plant.steps))
    b[0, :3] = 1.0
    b[1, 5:10] = -0.7  # the continuous input takes its value, not 0/1
    res = AfrModel(plant, plot_step=plant.ts / 4).run(b, ts=plant.ts)
    _, expected = simulate(plant, b)
    for name, sig in expected.items():
        np.testing.assert_allclose(res.samples[name], sig, atol=1e-15)
        np.testing.assert_allclose(res.signals[name][::4], sig, atol=1e-12)
    with pytest.raises(ValueError, match="0 and 1"):
        AfrModel(plant).run(np.full((2, plant.steps), 0.5), ts=plant.ts)
