"""CP-SAT backend: the IR with every variable integer and every row scaled to integers.

States never appear (the encoder writes signals as affine functions of the binaries), start-up
indicators and aggregated counts become integers (IR `implied_int`), and the robustness variable r (for
--maximize-robustness) is an integer multiple of R_QUANTUM. Rows are rounded conservatively
(stlc.solve.scaling): a CP-SAT solution satisfies the real rows, and the compiler re-checks
every schedule in floating point (simulate + monitor) regardless. Enforced rows keep their
literals (CP-SAT's enforcement), so no big-M enters.
"""

from __future__ import annotations

import math
import time

import numpy as np
from ortools.sat.python import cp_model

from stlc.errors import SolverError
from stlc.milp.ir import Hint, Model, VarKind
from stlc.solve.base import Progress, ProgressFn, SolveResult, Status, out_of_time, register
from stlc.solve.interrupt import run_stoppable
from stlc.solve.scaling import scale_row

R_QUANTUM = 2.0**-20  # resolution of the robustness variable (about 1e-6)
OBJ_SCALE = 2**20  # objective weights that are not integers are rounded at this scale


def _domain(model: Model, i: int) -> tuple[int, int, float]:
    """Integer domain of IR variable i and its unit (value = unit * integer)."""
    v = model.vars[i]
    if v.kind is VarKind.CONTINUOUS:
        if v.implied_int:  # start-up indicators, aggregated counts
            return math.ceil(v.lo), math.floor(v.hi), 1.0
        return math.ceil(v.lo / R_QUANTUM), math.floor(v.hi / R_QUANTUM), R_QUANTUM
    return math.ceil(v.lo), math.floor(v.hi), 1.0


def build_cp(model: Model) -> tuple[cp_model.CpModel, list[float], float]:
    cp = cp_model.CpModel()
    pr = cp.proto
    units: list[float] = []
    los, his = [], []
    for i in range(len(model.vars)):
        lo, hi, unit = _domain(model, i)
        var = pr.variables.add()
        var.domain.extend([lo, hi])
        units.append(unit)
        los.append(lo)
        his.append(hi)
    worst = 0.0
    for row in model.rows:
        coef = tuple(c * units[j] for j, c in zip(row.index, row.coef))
        lo_x = tuple(float(los[j]) for j in row.index)
        hi_x = tuple(float(his[j]) for j in row.index)
        ir = scale_row(coef, lo_x, hi_x, row.lo, row.hi)
        worst = max(worst, ir.err)
        c = pr.constraints.add()
        if row.enforce:
            c.enforcement_literal.extend(v if pos else -v - 1 for v, pos in row.enforce)
        c.linear.vars.extend(row.index)
        c.linear.coeffs.extend(ir.coef)
        c.linear.domain.extend([ir.lo if ir.lo is not None else -(2**62), ir.hi if ir.hi is not None else 2**62])
    weights = [c * units[i] for i, c in zip(model.obj_index, model.obj_coef)]
    integral = all(float(w).is_integer() for w in weights)
    scale = 1 if integral else OBJ_SCALE
    obj = pr.objective
    obj.vars.extend(model.obj_index)
    obj.coeffs.extend(int(round(w * scale)) * (-1 if model.maximize else 1) for w in weights)
    obj.scaling_factor = (-1.0 if model.maximize else 1.0) / scale
    return cp, units, worst


def add_hint(cp: cp_model.CpModel, model: Model, units: list[float], hint: Hint) -> None:
    """`hint` as CP-SAT's solution hint, each value in its variable's integer units (inside its
    domain: a real value between two multiples of R_QUANTUM goes to the nearer one in range)."""
    pr = cp.proto
    for i, v in zip(hint.index, hint.value):
        dom = list(pr.variables[i].domain)  # (the proto's repeated fields take no negative index)
        lo, hi = dom[0], dom[-1]
        pr.solution_hint.vars.append(i)
        pr.solution_hint.values.append(int(min(max(round(v / units[i]), lo), hi)))


class _Watcher(cp_model.CpSolverSolutionCallback):
    def __init__(self, progress: ProgressFn | None):
        super().__init__()
        self.progress = progress

    def on_solution_callback(self) -> None:
        if self.progress is not None:
            self.progress(Progress(self.WallTime(), self.ObjectiveValue(), self.BestObjectiveBound()))


class CpSatBackend:
    name = "cpsat"

    def solve(self, model: Model, *, time_limit_s: float | None = None, threads: int = 2,
              progress: ProgressFn | None = None, hint: Hint | None = None) -> SolveResult:
        t0 = time.perf_counter()
        try:
            cp, units, worst = build_cp(model)
        except OverflowError as exc:
            raise SolverError(f"cpsat: {exc}") from None
        if hint is not None:
            add_hint(cp, model, units, hint.valid_for(model))
        left = None if time_limit_s is None else time_limit_s - (time.perf_counter() - t0)  # translating counts
        if left is not None and left <= 0:
            return out_of_time(self.name, time.perf_counter() - t0)
        solver = cp_model.CpSolver()
        solver.parameters.num_workers = max(1, threads)
        if left is not None:
            solver.parameters.max_time_in_seconds = float(left)
        solver.parameters.relative_gap_limit = 0.0
        # CP-SAT's own SIGINT handler ends the search as if out of time (a schedule file, exit 1);
        # Ctrl-C and SIGTERM stop it as they stop HiGHS instead (stlc.solve.interrupt)
        solver.parameters.catch_sigint_signal = False
        code = run_stoppable(lambda: solver.Solve(cp, _Watcher(progress)), solver.StopSearch)
        elapsed = time.perf_counter() - t0
        values = None
        objective = bound = None
        if code in (cp_model.OPTIMAL, cp_model.FEASIBLE):
            raw = np.array([solver.Value(cp.get_int_var_from_proto_index(i)) for i in range(len(units))], dtype=float)
            values = raw * np.asarray(units)
            objective = float(solver.ObjectiveValue()) if model.obj_index else 0.0
            bound = float(solver.BestObjectiveBound()) if model.obj_index else 0.0
        if code == cp_model.OPTIMAL:
            status = Status.OPTIMAL
        elif code == cp_model.INFEASIBLE:
            status = Status.INFEASIBLE
        elif code in (cp_model.FEASIBLE, cp_model.UNKNOWN):
            hit_limit = left is not None and solver.WallTime() >= 0.95 * left
            status = Status.TIMEOUT if hit_limit or code == cp_model.UNKNOWN else Status.FEASIBLE
        else:
            raise SolverError(f"cpsat: {solver.StatusName(code)} {cp.validate()}")
        return SolveResult(status, self.name, values, objective, bound, elapsed,
                           f"rows rounded to integers, each tightened by <= {worst:.3g}", {"rounding_error": worst})


register("cpsat", lambda: CpSatBackend())
