"""The HiGHS backend never reports a feasible model infeasible.

tests/solve/data/highs_presolve_witness.json is a 45-row model that the HiGHS bundled with
OR-Tools 9.15 presolves to "infeasible" although a point satisfies it (the file says where it
came from). The backend confirms every infeasibility claim without presolve (stlc/solve/mathopt.py).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from stlc.milp import Model, Origin, VarKind
from stlc.solve import Status, backend

WITNESS = Path(__file__).parent / "data" / "highs_presolve_witness.json"


def witness() -> tuple[Model, dict]:
    data = json.loads(WITNESS.read_text())
    m = Model(name="highs-presolve-witness")
    for v in data["vars"]:
        m.add_var(v["name"], VarKind.INTEGER if v["integer"] else VarKind.CONTINUOUS, v["lo"], v["hi"])
    for i, r in enumerate(data["rows"]):
        m.add_row(f"r{i}", r["index"], r["coef"], r["lo"], math.inf if r["hi"] is None else r["hi"], origin=Origin("witness"))
    return m, data


def check_point(model: Model, x: np.ndarray, tol: float = 1e-9) -> None:
    for v, val in zip(model.vars, x):
        assert v.lo - tol <= val <= v.hi + tol
        if v.kind is not VarKind.CONTINUOUS:
            assert abs(val - round(val)) <= tol
    for r in model.rows:
        act = float(np.dot(r.coef, x[list(r.index)]))
        assert r.lo - tol <= act <= r.hi + tol, r.name


@pytest.mark.parametrize("name", ["highs", "scip"])
def test_witness_is_solved_feasible(name):
    model, _ = witness()
    res = backend(name).solve(model, time_limit_s=60, threads=1)
    assert res.status is Status.OPTIMAL, res.detail
    check_point(model, res.values)


def test_highs_flags_a_false_presolve_claim():
    """The confirmation is what found the point: the first (presolved) run said infeasible.
    When a newer OR-Tools ships a fixed HiGHS this test fails, and the workaround can go."""
    model, _ = witness()
    res = backend("highs").solve(model, time_limit_s=60, threads=1)
    assert res.extra.get("presolve_false_infeasible") is True


def test_a_highs_error_with_presolve_is_retried_without_it(monkeypatch):
    """HiGHS once raised kError [INTERNAL] in the brute force (not reproducible alone): the
    solve is retried without presolve, and an error there too reports the first one."""
    from stlc.errors import SolverError

    model, _ = witness()
    solver = backend("highs")
    real = type(solver)._solve
    calls: list[bool] = []

    def flaky(self, *args, presolve):
        calls.append(presolve)
        if presolve:
            raise SolverError("highs failed: HighsStatus: kError [INTERNAL]")
        return real(self, *args, presolve=presolve)

    monkeypatch.setattr(type(solver), "_solve", flaky)
    res = solver.solve(model, time_limit_s=60, threads=1)
    assert calls == [True, False]
    assert res.status is Status.OPTIMAL and "presolve failed" in res.detail
    check_point(model, res.values)

    def broken(self, *args, presolve):
        raise SolverError(f"highs failed: {'first' if presolve else 'second'}")

    monkeypatch.setattr(type(solver), "_solve", broken)
    with pytest.raises(SolverError, match="first"):
        solver.solve(model, time_limit_s=60, threads=1)
