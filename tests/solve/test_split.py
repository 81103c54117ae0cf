"""The chain split (stlc.solve.split) is exact: on small random plants whose spec has a
recovery-shaped requirement, it ends at the plain search's optimal cost (or both infeasible);
its chain is found in the IR, its pieces partition the chain's positions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from stlc_fixtures import random_plant
from stlc_oracle import formulas

from stlc.encode import build_model
from stlc.logic.formula import Always, CoreSpec, Eventually, Or, Pred, Requirement
from stlc.milp.ir import Model, Origin
from stlc.solve import Status, backend
from stlc.solve.split import Chain, find_chain, first_pieces, piece, solve_split


def recovery(signal: str, fc: float, window: int, sign: float) -> Requirement:
    """`always (s >= fc -> eventually[0, window] always s <= fc)` (sign -1: of -s), in NNF."""
    below = Pred(((signal, -sign),), fc)  # fc - s >= 0
    return Requirement("recovery", Always(0, None, Or((Pred(((signal, -sign),), fc - 1e-6),
                                                       Eventually(0, window, Always(0, None, below))))))


@st.composite
def cases(draw):
    m = draw(st.sampled_from([2, 3]))
    T = draw(st.integers(8, 14))
    seed = draw(st.integers(0, 2**31 - 1))
    plant = random_plant(np.random.default_rng(seed), m, T)
    reqs = [recovery(draw(st.sampled_from(["y0", "y1"])), draw(st.floats(-0.3, 0.6).map(lambda x: round(x, 2))),
                     draw(st.integers(1, 4)), draw(st.sampled_from([-1.0, 1.0])))]
    if draw(st.booleans()):
        reqs.append(Requirement("other", draw(formulas(2))))
    return plant, CoreSpec(tuple(reqs), plant.ts)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases(), st.sampled_from([1, 2, 4]))
def test_split_has_the_plain_optimum(case, n_first):
    plant, spec = case
    model = build_model(spec, plant).model
    chain = find_chain(model)
    assume(chain is not None)
    assert chain.requirement in {r.name for r in spec.requirements}  # the longest chain: any requirement's
    highs = backend("highs")
    plain = highs.solve(model, time_limit_s=None, threads=1, progress=None)
    # a tiny first slice, so that pieces are also put back and split, not all solved at once
    split = solve_split(highs, model, chain, time_limit_s=None, threads=1, progress=None, first_slice_s=0.02,
                        first_pieces_n=n_first)
    assert split.status is plain.status
    if plain.status is Status.OPTIMAL:
        assert split.objective == pytest.approx(plain.objective, abs=1e-6)
        assert split.bound == pytest.approx(plain.objective, abs=1e-6)
        assert split.values is not None
        # the split's schedule is feasible for the whole model: every row holds
        x = split.values
        for row in model.rows:
            idx, coef, lo, hi = model.linearised(row)
            s = sum(c * x[i] for i, c in zip(idx, coef))
            assert lo - 1e-6 <= s <= hi + 1e-6, row.name


def _chain_model(forms: list[str]) -> Model:
    """Binaries x0..x5 with links x_i <= x_{i+1} written in the given forms, a branch x2 <= x9."""
    m = Model()
    for i in range(10):
        m.add_var(f"x{i}")
    o = Origin("clause", requirement="r")
    for i, form in enumerate(forms):
        if form == "enforced":  # x_i => x_{i+1}, as the STL encoder writes it
            m.add_row(f"c{i}", [i + 1], [1.0], lo=1.0, origin=o, enforce=((i, True),), big_m=1.0)
        elif form == "ge":
            m.add_row(f"c{i}", [i + 1, i], [2.0, -2.0], lo=0.0, origin=o)
        else:  # "le": x_i - x_{i+1} <= 0
            m.add_row(f"c{i}", [i, i + 1], [1.0, -1.0], hi=0.0, origin=o)
    m.add_row("branch", [9], [1.0], lo=1.0, origin=o, enforce=((2, True),), big_m=1.0)
    m.add_row("not a link", [7, 8], [1.0, -1.0], lo=0.5, origin=o)  # forces x7 = 1, x8 = 0: no implication
    m.add_row("encoder's own", [9, 8], [1.0, -1.0], lo=0.0, origin=Origin("symmetry"))  # not the STL encoder's
    return m


@pytest.mark.parametrize("forms", [["enforced"] * 5, ["ge", "le", "enforced", "ge", "le"]])
def test_find_chain_takes_the_longest_path_of_links(forms):
    chain = find_chain(_chain_model(forms))
    assert chain == Chain((0, 1, 2, 3, 4, 5), "r")
    assert chain.positions == 7


def test_no_chain_below_the_minimum_length():
    assert find_chain(_chain_model(["enforced"])) is None  # x0 <= x1, x2 <= x9: two links each
    assert find_chain(Model()) is None


def test_a_cycle_of_links_is_no_chain():
    m = Model()
    for i in range(5):
        m.add_var(f"x{i}")
    for i in range(5):
        m.add_row(f"c{i}", [(i + 1) % 5, i], [1.0, -1.0], lo=0.0, origin=Origin("clause", requirement="r"))
    assert find_chain(m) is None


def test_pieces_fix_the_chain_outside_them():
    m = _chain_model(["enforced"] * 5)
    chain = find_chain(m)
    sub = piece(m, chain, 2, 4)
    assert [(v.lo, v.hi) for v in sub.vars[:6]] == [(0, 0), (0, 0), (0, 1), (0, 1), (1, 1), (1, 1)]
    assert m.vars[0].hi == 1.0  # the model itself is untouched
    assert first_pieces(7, 3) == [(0, 1), (2, 4), (5, 6)]
    assert first_pieces(3, 16) == [(0, 0), (1, 1), (2, 2)]
    covered = [p for a, b in first_pieces(128, 16) for p in range(a, b + 1)]
    assert covered == list(range(128))


def test_split_of_a_tiny_model_by_hand():
    """Cost 5 - 4 x_p for the first position p at which the chain is 1 (x_i = [i >= p]): the
    cheapest is every link on, p = 0; with x0 forced off it is p = 1."""
    m = _chain_model(["enforced"] * 5)
    for i in range(6):
        m.add_objective(i, -1.0)
    highs = backend("highs")
    chain = find_chain(m)
    res = solve_split(highs, m, chain, time_limit_s=None, threads=1, progress=None, first_pieces_n=7)
    assert res.status is Status.OPTIMAL and res.objective == pytest.approx(-6.0)
    m.add_row("x0 off", [0], [1.0], hi=0.0, origin=Origin("test"))
    res = solve_split(highs, m, chain, time_limit_s=None, threads=1, progress=None, first_pieces_n=7)
    assert res.status is Status.OPTIMAL and res.objective == pytest.approx(-5.0)
    assert res.extra["split"]["chain"] == 6
    m.add_row("x9 off", [9], [1.0], hi=0.0, origin=Origin("test"))  # x2 => x9: x0..x2 off, p >= 3
    res = solve_split(highs, m, chain, time_limit_s=None, threads=1, progress=None, first_pieces_n=2)
    assert res.status is Status.OPTIMAL and res.objective == pytest.approx(-3.0)
    m.add_row("x5 off", [5], [1.0], hi=0.0, origin=Origin("test"))  # every link off: p = 6
    res = solve_split(highs, m, chain, time_limit_s=None, threads=1, progress=None, first_pieces_n=3)
    assert res.status is Status.OPTIMAL and res.objective == pytest.approx(0.0)
    m.add_row("x3 on", [3], [1.0], lo=1.0, origin=Origin("test"))
    res = solve_split(highs, m, chain, time_limit_s=None, threads=1, progress=None)
    assert res.status is Status.INFEASIBLE and res.values is None and res.bound is None


def test_cutoff_means_nothing_cheaper():
    m = _chain_model(["enforced"] * 5)
    for i in range(6):
        m.add_objective(i, 1.0)
    m.add_row("x3 on", [3], [1.0], lo=1.0, origin=Origin("test"))
    highs = backend("highs")
    assert highs.solve(m, time_limit_s=None, threads=1, progress=None).objective == pytest.approx(3.0)
    assert highs.solve(m, time_limit_s=None, threads=1, progress=None, cutoff=2.5).status is Status.INFEASIBLE
    res = highs.solve(m, time_limit_s=None, threads=1, progress=None, cutoff=3.5)
    assert res.status is Status.OPTIMAL and res.objective == pytest.approx(3.0)
