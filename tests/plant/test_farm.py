"""The heterogeneous wind-farm family (stlc.plant.farm, issue 19 item 3): valid plants whose
groups of copies are exactly the WTGs of one row and one class, and a spec that loads on them."""

from __future__ import annotations

import numpy as np

from stlc.dsl import lower_text
from stlc.plant.farm import farm_plant, farm_spec, groups, layout, row_winds, speed_limits
from stlc.plant.load import loads_plant
from stlc.plant.model import simulate


def test_wakes_slow_every_row_behind_the_first() -> None:
    v = row_winds(6)
    assert v[0] == 12.0 and all(a > b for a, b in zip(v, v[1:]))
    assert 0.8 * v[0] < v[-1]  # Jensen deficits of a few rows: 12 -> 10.42 -> 10.28 ... (no collapse)


def test_the_family_is_deterministic() -> None:
    assert farm_plant(10) == farm_plant(10) and farm_spec(10) == farm_spec(10)


def test_copies_are_the_wtgs_of_one_row_and_class() -> None:
    p = loads_plant(farm_plant(10))
    names = [u.owner for u in p.inputs]
    found = {tuple(names[i] for i in g) for g in p.identical_groups}
    assert found == {g for g in groups(10) if len(g) > 1}
    assert len({w.wind for w in layout(10)}) == 2 and len({w.base for w in layout(10)}) == 3


def test_the_spec_is_neither_trivial_nor_infeasible_at_the_extremes() -> None:
    """With no support the nadir fails; with every WTG on it holds, but the rotor limits fail:
    a WTG cannot stay on for the whole horizon, so the limits bind."""
    n = 15
    p = loads_plant(farm_plant(n))
    spec = lower_text(farm_spec(n), ts=p.ts)
    assert len(spec.requirements) == 2 + n
    _, off = simulate(p, np.zeros((n, p.steps)))
    _, on = simulate(p, np.ones((n, p.steps)))
    assert off["df"].min() < -0.5 < on["df"].min()
    lim = speed_limits(n)
    assert all(on[f"{w}.dwr"].min() < lim[w] < 0 for w in lim)
    assert len(set(lim.values())) == 2  # the third row's WTGs, below rated, turn slower: less headroom
