"""Validation of the [nonlinear] table through the plant loader (bad input names the key)."""

from __future__ import annotations

import tomllib
from pathlib import Path

import pytest

from stlc.errors import PlantError
from stlc.plant.load import build_plant
from stlc.plant.nonlinear_params import parse_nonlinear
from stlc.plant.schema import Table

ROOT = Path(__file__).resolve().parents[2]
PLANT = ROOT / "plants" / "microgrid.toml"


def tree() -> dict:
    return tomllib.loads(PLANT.read_text())


def test_shipped_nonlinear_table_parses():
    nl = parse_nonlinear(Table(tree()["nonlinear"], path="m.toml", key="nonlinear"))
    assert nl.dg.Xd_p == 0.398
    assert nl.exciter.K_A == 50.0
    assert nl.network.dg_p == 1.0 and nl.network.load_p is None
    assert nl.dfig is not None and nl.dfig.H_T == 3.69


@pytest.mark.parametrize(
    ("edit", "key", "message"),
    [
        (lambda t: t["nonlinear"]["dg"].update(Xd_pp=0.2), "nonlinear.dg.Xd_pp", "unknown key"),
        (lambda t: t["nonlinear"]["dg"].pop("Td0_p"), "nonlinear.dg.Td0_p", "missing key"),
        (lambda t: t["nonlinear"]["dg"].update(Tq0_p=0.0), "nonlinear.dg.Tq0_p", "positive"),
        (lambda t: t["nonlinear"]["dg"].update(P_v_max=-1.0), "nonlinear.dg.P_v_max", "exceed"),
        (lambda t: t["nonlinear"]["dg"].update(Xd_p=3.0), "nonlinear.dg.Xd_p", "transient"),
        (lambda t: t["nonlinear"]["exciter"].update(E_min=5.0), "nonlinear.exciter.E_max", "exceed"),
        (lambda t: t["nonlinear"].pop("exciter"), "nonlinear.exciter", "missing key"),
        (lambda t: t["nonlinear"]["network"].update(load_p=2.7), "nonlinear.network.dg_p", "exactly one"),
        (lambda t: t["nonlinear"]["network"].update(bus_voltage=float("nan")), "nonlinear.network.bus_voltage",
         "finite"),
        (lambda t: t["nonlinear"]["dfig"]["control"].update(eta="0.86"), "nonlinear.dfig.control.eta",
         "expected a number"),
    ],
)
def test_bad_nonlinear_tables(edit, key, message):
    t = tree()
    edit(t)
    with pytest.raises(PlantError) as info:
        build_plant(t, path="m.toml")
    assert info.value.key == key
    assert message in str(info.value)
    assert str(info.value).startswith("m.toml: ")


def test_an_operating_point_the_exciter_cannot_reach_names_the_operating_point():
    # Efd follows from P and Q together; the error used to point at load_q alone.
    from stlc.plant.load import load_plant
    from stlc.simulate import make_model

    plant = load_plant(PLANT, overrides={"nonlinear.network.dg_p": "100"})
    with pytest.raises(PlantError) as info:
        make_model("nonlinear", plant)
    assert info.value.key == "nonlinear.network"
    assert "outside [E_min, E_max] = [-3, 3] pu" in str(info.value) and "P = 100 MW" in str(info.value)


def test_a_collapsing_bus_says_when_and_why():
    # The network solve's error reached the user as a bare "did not converge", with no time or model.
    import numpy as np

    from stlc.errors import SimulationError
    from stlc.plant.load import load_plant
    from stlc.simulate import make_model

    plant = load_plant(PLANT, overrides={"contingency.load_step": "30", "schedule.horizon": "0.4"})
    model = make_model("nonlinear", plant)
    with pytest.raises(SimulationError) as info:
        model.run(np.zeros((len(plant.inputs), plant.steps)), ts=plant.ts)
    text = str(info.value)
    assert text.startswith("nonlinear model: error: between t = 0 s and 0.4 s, the network equations did not converge")
    assert "the bus has collapsed" in text
