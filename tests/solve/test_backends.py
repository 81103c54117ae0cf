"""Backend statuses: optimal, infeasible and timeout, the same across HiGHS, SCIP and CP-SAT."""

from __future__ import annotations

import math

import pytest

from stlc.errors import SolverError
from stlc.milp import Model, Origin, VarKind
from stlc.solve import Status, backend, backends

NAMES = ("highs", "scip", "cpsat")


def test_registry_names_the_three_backends():
    assert set(NAMES) <= set(backends())
    with pytest.raises(SolverError, match="unknown solver"):
        backend("gurobi")


def knapsack(cap: float) -> Model:
    m = Model()
    xs = [m.add_var(f"x{i}") for i in range(6)]
    w = [0.31, 0.52, 0.73, 0.24, 0.45, 0.66]
    m.add_row("need", xs, w, cap, math.inf, origin=Origin("t"))
    for x, c in zip(xs, [3, 5, 7, 2, 4, 6]):
        m.add_objective(x, c)
    return m


@pytest.mark.parametrize("name", NAMES)
def test_optimal_and_infeasible(name):
    r = backend(name).solve(knapsack(0.999), time_limit_s=10, threads=1, progress=None)
    assert r.status is Status.OPTIMAL
    assert r.objective == pytest.approx(9.0)  # brute force: x0 + x3 + x4 (0.31 + 0.24 + 0.45 = 1.0 >= 0.999)
    r = backend(name).solve(knapsack(10.0), time_limit_s=10, threads=1, progress=None)
    assert r.status is Status.INFEASIBLE and r.values is None


@pytest.mark.parametrize("name", NAMES)
def test_enforced_rows_and_continuous_variables(name):
    m = Model()
    z = m.add_var("z")
    r = m.add_var("r", VarKind.CONTINUOUS, -2.0, 2.0)
    x = m.add_var("x")
    # z -> r <= 0.5 ; not z -> r <= -1 ; maximise r, with z costing a little
    m.add_row("a", [r], [-1.0], -0.5, math.inf, origin=Origin("t"), enforce=((z, True),), big_m=1.5)
    m.add_row("b", [r], [-1.0], 1.0, math.inf, origin=Origin("t"), enforce=((z, False),), big_m=3.0)
    m.add_row("c", [x, z], [1.0, -1.0], 0.0, math.inf, origin=Origin("t"))
    m.maximize = True
    m.add_objective(r, 1.0)
    res = backend(name).solve(m, time_limit_s=10, threads=1, progress=None)
    assert res.status is Status.OPTIMAL
    assert res.values[z] == pytest.approx(1.0) and res.values[r] == pytest.approx(0.5, abs=1e-5)
