"""The `kind = "linear"` format: named states, Boolean and continuous inputs, signals, discrete."""

from __future__ import annotations

import numpy as np
import pytest

from stlc.errors import PlantError
from stlc.plant import load_plant, loads_plant, simulate
from stlc.plant.discretize import zoh
from tests.plant.helpers import LINEAR

TEXT = LINEAR.read_text(encoding="utf-8")


def test_linear_example_fields() -> None:
    p = load_plant(LINEAR)
    assert p.states == ("y", "z") and p.state_units == ("Hz", "pu")
    a, v = p.inputs
    assert (a.name, a.boolean, a.magnitude, a.owner) == ("a.on", True, 0.5, "a")
    assert (v.name, v.boolean, v.lo, v.hi) == ("v", False, -1.0, 1.0)
    assert p.boolean_inputs == (0,)
    np.testing.assert_array_equal(p.A, [[-1.0, 0.5], [0.0, -2.0]])
    np.testing.assert_array_equal(p.E, [[-1.0], [0.0]])
    assert p.d.tolist() == [0.3]
    Ad, Bd, Ed = zoh(p.A, p.B, p.E, 0.1)
    np.testing.assert_allclose(p.Ad, Ad)
    np.testing.assert_allclose(p.Bd, Bd)
    np.testing.assert_allclose(p.Ed, Ed)
    assert p.steps == 20 and (p.effort_weight, p.startup_weight) == (1.0, 2.0)
    assert set(p.signals) == {"y", "z", "out"}
    out = p.signals["out"]
    assert out.c.tolist() == [1.0, 0.0] and out.d.tolist() == [0.5, 0.0] and out.unit == "Hz"


def test_signal_with_feedthrough_in_simulate() -> None:
    p = load_plant(LINEAR)
    sched = np.zeros((2, p.steps))
    sched[0, :] = 1.0
    X, sig = simulate(p, sched)
    np.testing.assert_allclose(sig["out"], X[:, 0] + 0.5 * 0.5)


def _discrete_text() -> str:
    text = TEXT.replace('kind = "linear"', 'kind = "linear"\ndiscrete = true')
    return text.replace("A = [[", "Ad = [[").replace("B = [[", "Bd = [[").replace("E = [[", "Ed = [[")


def test_discrete_matrices_are_used_as_given() -> None:
    p = loads_plant(_discrete_text())
    np.testing.assert_array_equal(p.Ad, [[-1.0, 0.5], [0.0, -2.0]])
    np.testing.assert_array_equal(p.Bd, [[0.0, 0.2], [1.0, 0.0]])
    assert p.A.size == 0  # no continuous model
    X, _ = simulate(p, np.zeros((2, p.steps)))
    assert X[1].tolist() == pytest.approx([-0.3, 0.0])


def test_initial_state() -> None:
    p = loads_plant(TEXT.replace("initial = 0.0", "initial = 0.25", 1))
    assert p.x0.tolist() == [0.25, 0.0]


def test_no_inputs_no_disturbance_minimal_plant() -> None:
    p = loads_plant(
        'kind = "linear"\n[[state]]\nname = "x"\n[matrices]\nA = [[-1.0]]\n[schedule]\nts = 0.5\nhorizon = 1.0\n'
    )
    assert p.B.shape == (1, 0) and p.Bd.shape == (1, 0) and p.Ed.shape == (1, 0) and p.d.shape == (0,)
    X, _ = simulate(p, np.zeros((0, 2)))
    assert X.shape == (3, 1)


@pytest.mark.parametrize(
    "old,new,key,words",
    [
        ("B = [[0.0, 0.2],\n     [1.0, 0.0]]", "B = [[0.0],\n     [1.0]]", "matrices.B", ["shape 2 x 2", "2 x 1"]),
        ("disturbance = [0.3]", "disturbance = [0.3, 1.0]", "matrices.disturbance", ["1 value(s), one per column of E,"]),
        ("lo = -1.0\nhi = 1.0", "lo = 1.0\nhi = -1.0", "input[1].hi", [">= lo"]),
        ('name = "z"', 'name = "y"', "state[1].name", ["duplicate name 'y'"]),
        ('name = "out"', 'name = "bad name"', "signal[0].name", ["identifier"]),
        ('name = "a.on"', 'name = "a on"', "input[0].name", ["an input name must be an identifier"]),
        ("C = [[1.0, 0.0]]", "C = [[1.0, 0.0], [0.0, 1.0]]", "matrices.C", ["shape 1 x 2"]),
        ("boolean = true", "boolean = 1", "input[0].boolean", ["expected a boolean"]),
        ("magnitude = 0.5", "magnitud = 0.5", "input[0].magnitud", ["did you mean 'magnitude'"]),
    ],
)
def test_linear_errors(old: str, new: str, key: str, words: list[str]) -> None:
    assert old in TEXT
    with pytest.raises(PlantError) as e:
        loads_plant(TEXT.replace(old, new, 1), path="lin.toml")
    assert e.value.key == key, str(e.value)
    assert str(e.value).startswith(f"lin.toml: {key}: error:")
    for w in words:
        assert w in str(e.value)


def test_discrete_file_may_not_give_continuous_matrices() -> None:
    with pytest.raises(PlantError) as e:
        loads_plant(_discrete_text().replace("Ad = [[", "A = [[", 1), path="d.toml")
    assert e.value.key == "matrices.Ad" and "missing key" in str(e.value)

