"""Chain enumeration (stlc.solve.chain) gives the same optimum as the whole MILP."""

from __future__ import annotations

import math

import numpy as np
import pytest

from stlc.encode import build_model
from stlc.logic.formula import Always, CoreSpec, Eventually, Or, Pred, Requirement
from stlc.milp import Model, Origin
from stlc.solve import Status, backend
from chain import find_chain, fixed, objective_step, solve_by_chain  # bench/case3/chain.py
from stlc_fixtures import afr_plant, paper_spec, random_plant


def chain_model(need: float) -> Model:
    """z0 => z1 => z2; z_i => x_i >= 1 ... a chain that the cheapest point sets late."""
    m = Model()
    z = [m.add_var(f"z{i}") for i in range(3)]
    x = [m.add_var(f"x{i}") for i in range(4)]
    for a, b in zip(z, z[1:]):
        m.add_row("or", [b], [1.0], 1.0, math.inf, origin=Origin("clause"), enforce=((a, True),), big_m=1.0)
    # not z0 => x0 + x1 >= 1 ; z2 => x2 + x3 >= need ; x costs 1..4
    m.add_row("p", [x[0], x[1]], [1.0, 1.0], 1.0, math.inf, origin=Origin("pred"), enforce=((z[0], False),), big_m=1.0)
    m.add_row("q", [x[2], x[3]], [1.0, 1.0], need, math.inf, origin=Origin("pred"), enforce=((z[2], True),), big_m=need)
    m.add_row("r", [z[2]], [1.0], 1.0, math.inf, origin=Origin("pred"))  # the chain must end true
    for i, xi in enumerate(x):
        m.add_objective(xi, float(i + 1))
    return m


def test_find_chain_and_fixing():
    m = chain_model(1.0)
    ch = find_chain(m)
    assert [m.vars[i].name for i in ch] == ["z0", "z1", "z2"]
    assert objective_step(m) == 1.0
    f = fixed(m, ch, 1, cap=5.0)
    assert [(f.vars[i].lo, f.vars[i].hi) for i in ch] == [(0, 0), (1, 1), (1, 1)]
    assert f.rows[-1].name == "chain.cap" and f.rows[-1].hi == 5.0
    assert len(m.rows) == len(f.rows) - 1  # the original is untouched


@pytest.mark.parametrize("need,opt", [(1.0, 3.0), (2.0, 7.0)])
def test_toy_chain_matches_direct(need, opt):
    m = chain_model(need)
    hi = backend("highs")
    direct = hi.solve(m, time_limit_s=10, threads=1, progress=None)
    res = solve_by_chain(m, hi, time_limit_s=10)
    assert direct.status is Status.OPTIMAL and res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(direct.objective) == pytest.approx(opt)


def test_toy_chain_infeasible():
    m = chain_model(3.0)  # x2 + x3 >= 3 cannot hold, and z2 is forced
    res = solve_by_chain(m, backend("highs"), time_limit_s=10)
    assert res.status is Status.INFEASIBLE and res.values is None


def test_no_chain_means_none():
    m = Model()
    x = m.add_var("x")
    m.add_row("a", [x], [1.0], 1.0, math.inf, origin=Origin("t"))
    m.add_objective(x, 1.0)
    assert find_chain(m) == [] and solve_by_chain(m, backend("highs"), time_limit_s=5) is None


@pytest.mark.parametrize("horizon,eps", [(1.6, -0.015), (2.0, 0.0)])
def test_paper_spec_same_optimum(horizon, eps):
    plant = afr_plant(horizon=horizon)
    enc = build_model(paper_spec(eps=eps), plant)
    ch = find_chain(enc.model)
    assert len(ch) >= 2  # the settle chain S(k) => S(k+1)
    hi = backend("highs")
    direct = hi.solve(enc.model, time_limit_s=60, threads=1, progress=None)
    res = solve_by_chain(enc.model, hi, time_limit_s=60)
    assert direct.status is Status.OPTIMAL and res.status is Status.OPTIMAL
    assert res.objective == pytest.approx(direct.objective, abs=1e-6)
    # the returned point satisfies every row of the original model
    x = res.values
    for r in enc.model.rows:
        idx, coef, lo, hiv = enc.model.linearised(r)
        val = float(np.dot(coef, x[list(idx)])) if idx else 0.0
        assert lo - 1e-6 <= val <= hiv + 1e-6, r.name


def recovery(sig: str, bound: float, within: int) -> Requirement:
    q = Pred(((sig, 1.0),), bound)
    return Requirement("rec", Always(0, None, Or((q, Eventually(0, within, Always(0, None, q))))))


def test_random_plants_same_optimum():
    hi = backend("highs")
    compared = 0
    for seed in range(30):
        rng = np.random.default_rng(seed)
        plant = random_plant(rng, 2, 10)
        spec = CoreSpec((recovery("y1", float(rng.uniform(-0.2, 0.6)), 2),), plant.ts)
        enc = build_model(spec, plant)
        res = solve_by_chain(enc.model, hi, time_limit_s=20)
        if res is None:  # no chain left after folding: nothing to compare
            assert find_chain(enc.model) == []
            continue
        direct = hi.solve(enc.model, time_limit_s=20, threads=1, progress=None)
        assert res.status is direct.status, seed
        if direct.status is Status.OPTIMAL:
            assert res.objective == pytest.approx(direct.objective, abs=1e-6), seed
        compared += 1
    assert compared >= 5  # the comparison is not vacuous
