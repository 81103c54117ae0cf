"""MathOpt backends (HiGHS, SCIP): the IR linearised with its big-Ms, sent as one ModelProto.

The proto is built from flat lists (no per-term Python objects), which keeps model transfer
well under the solve time. Progress comes from the solver log: HiGHS and SCIP print a row per
improvement with the dual bound and the incumbent; we parse those rows.
"""

from __future__ import annotations

import math
import re
import time
from dataclasses import replace
from datetime import timedelta
from typing import Any

import numpy as np
from ortools.math_opt import (
    callback_pb2,
    model_parameters_pb2,
    model_pb2,
    parameters_pb2,
    result_pb2,
    solution_pb2,
    sparse_containers_pb2,
)
from ortools.math_opt.core.python import solver as core_solver

from stlc.errors import SolverError
from stlc.milp.ir import Hint, Model, VarKind
from stlc.solve.base import Progress, ProgressFn, SolveResult, Status, out_of_time, register

FEAS_TOL = 1e-9  # see stlc.encode.build.GUARD


def to_proto(model: Model) -> model_pb2.ModelProto:
    p = model_pb2.ModelProto(name=model.name)
    n = len(model.vars)
    v = p.variables
    v.ids.extend(range(n))
    v.lower_bounds.extend(x.lo for x in model.vars)
    v.upper_bounds.extend(x.hi for x in model.vars)
    v.integers.extend(x.kind is not VarKind.CONTINUOUS for x in model.vars)
    v.names.extend(x.name for x in model.vars)
    obj: dict[int, float] = {}
    for i, c in zip(model.obj_index, model.obj_coef):
        obj[i] = obj.get(i, 0.0) + c
    p.objective.maximize = model.maximize
    p.objective.offset = model.obj_const
    keys = sorted(obj)
    p.objective.linear_coefficients.ids.extend(keys)
    p.objective.linear_coefficients.values.extend(obj[i] for i in keys)
    rows_lo: list[float] = []
    rows_hi: list[float] = []
    r_ids: list[int] = []
    c_ids: list[int] = []
    vals: list[float] = []
    for rid, row in enumerate(model.rows):
        idx, coef, lo, hi = model.linearised(row)
        order = sorted(range(len(idx)), key=idx.__getitem__)
        r_ids.extend([rid] * len(idx))
        c_ids.extend(idx[o] for o in order)
        vals.extend(coef[o] for o in order)
        rows_lo.append(lo)
        rows_hi.append(hi)
    lc = p.linear_constraints
    lc.ids.extend(range(len(model.rows)))
    lc.lower_bounds.extend(rows_lo)
    lc.upper_bounds.extend(rows_hi)
    mat = p.linear_constraint_matrix
    mat.row_ids.extend(r_ids)
    mat.column_ids.extend(c_ids)
    mat.coefficients.extend(vals)
    return p


_NUM = r"(-?inf|[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?)"
_HIGHS_ROW = re.compile(rf"^\s*\S?\s+\d+\s+\d+\s+\d+\s+[\d.]+%\s+{_NUM}\s+{_NUM}\s+(?:[\d.]+%|Large|inf)\s+.*?([\d.]+)s\s*$")
# SCIP's first column is an optional heuristic letter and the time, which it prints as "99.9s",
# then "100s", then in minutes, hours and days ("167m"): the letter is never a digit.
_SCIP_ROW = re.compile(r"^\s*[^\d\s|]?\s*([\d.]+)([smhd])\|.*\|\s*([-+\de.]+|--)\s*\|\s*([-+\de.]+|--)\s*\|\s*[\d.%Inf]+\s*\|")
_SCIP_UNIT = {"s": 1.0, "m": 60.0, "h": 3600.0, "d": 86400.0}


def parse_log_row(solver: str, line: str) -> Progress | None:
    """A progress row of a HiGHS or SCIP log as (time, incumbent, bound); None for other lines."""
    if solver == "highs":
        mt = _HIGHS_ROW.match(line)
        return None if mt is None else Progress(float(mt.group(3)), _num(mt.group(2)), _num(mt.group(1)))
    mt = _SCIP_ROW.match(line)
    if mt is None:
        return None
    return Progress(float(mt.group(1)) * _SCIP_UNIT[mt.group(2)], _num(mt.group(4)), _num(mt.group(3)))


def hint_parameters(hint: Hint | None) -> model_parameters_pb2.ModelSolveParametersProto:
    """The model parameters carrying `hint` as MathOpt's solution hint (ids sorted, as MathOpt wants)."""
    params = model_parameters_pb2.ModelSolveParametersProto()
    if hint:
        order = sorted(range(len(hint.index)), key=hint.index.__getitem__)
        values = sparse_containers_pb2.SparseDoubleVectorProto(
            ids=[hint.index[o] for o in order], values=[hint.value[o] for o in order])
        params.solution_hints.append(model_parameters_pb2.SolutionHintProto(variable_values=values))
    return params


def _num(text: str) -> float | None:
    try:
        x = float(text)
    except ValueError:
        return None
    return x if math.isfinite(x) else None


# A time limit this long is no limit (a century; `--time-limit 1e308` overflowed the protobuf
# Duration inside OR-Tools with a traceback): the solver is given none.
NO_LIMIT_S = 100 * 365.25 * 86400


class MathOptBackend:
    def __init__(self, name: str, solver_type: int):
        self.name = name
        self.solver_type = solver_type
        # `solve(cutoff=...)`: HiGHS's objective_bound (MathOpt's cutoff_limit is refused for HiGHS)
        self.takes_cutoff = name == "highs"

    def params(self, time_limit_s: float | None, threads: int, log: bool,
               solution_limit: int | None = None, cutoff: float | None = None) -> parameters_pb2.SolveParametersProto:
        p = parameters_pb2.SolveParametersProto(enable_output=log, relative_gap_tolerance=1e-9, absolute_gap_tolerance=1e-7)
        if time_limit_s is not None and time_limit_s < NO_LIMIT_S:
            p.time_limit.FromTimedelta(timedelta(seconds=float(time_limit_s)))
        if solution_limit is not None:
            p.solution_limit = solution_limit
        if self.name == "highs":
            opts = p.highs
            opts.double_options["mip_feasibility_tolerance"] = FEAS_TOL
            opts.double_options["primal_feasibility_tolerance"] = FEAS_TOL
            # HiGHS fixes its thread pool once per process (changing it later is an error),
            # and its MIP search is serial anyway: leave "threads" at its default.
            opts.bool_options["output_flag"] = log
            if cutoff is not None:
                # no schedule as good as this: "infeasible", which a caller that set it reads as
                # "nothing cheaper" (stlc.solve.split); the objective is minimised here
                opts.double_options["objective_bound"] = float(cutoff)
        elif self.name == "scip":
            p.threads = 1  # SCIP is single-threaded
            g = p.gscip
            g.real_params["numerics/feastol"] = FEAS_TOL
            g.real_params["numerics/lpfeastolfactor"] = 1.0
        return p

    def solve(self, model: Model, *, time_limit_s: float | None = None, threads: int = 2,
              progress: ProgressFn | None = None, hint: Hint | None = None,
              solution_limit: int | None = None, cutoff: float | None = None,
              confirm_infeasible: bool = True) -> SolveResult:
        """As Backend.solve; `solution_limit` ends the search at that many improving schedules
        (a count, not a clock: the budget search's first schedule, the same at any load).
        `cutoff` (HiGHS, a minimisation: `takes_cutoff`) makes the search look only for
        schedules no costlier than it (HiGHS may return one equal to it); none is status INFEASIBLE.
        `confirm_infeasible` False takes HiGHS's presolved "infeasible" as it is (below): for a
        caller to whom a wrong "infeasible" only loses a schedule it did not need (the
        neighbourhood search's sub-MILPs, stlc.solve.lns), never for an answer to the user."""
        if cutoff is not None and (not self.takes_cutoff or model.maximize):
            raise ValueError(f"{self.name}: a cutoff needs HiGHS and a minimisation")
        t0 = time.perf_counter()
        proto = to_proto(model)
        model_params = hint_parameters(None if hint is None else hint.valid_for(model))
        handed = time.perf_counter() - t0  # part of the time limit: seconds for a large model
        if time_limit_s is not None and time_limit_s - handed <= 0:
            return out_of_time(self.name, handed)
        limit = None if time_limit_s is None else time_limit_s - handed
        # only when asked for, so that _solve's signature is the plain one otherwise
        extra: dict[str, Any] = {} if solution_limit is None else {"solution_limit": solution_limit}
        if cutoff is not None:
            extra["cutoff"] = cutoff
        try:
            res = self._solve(proto, len(model.vars), limit, threads, progress, model_params, presolve=True, **extra)
        except SolverError as first:
            if self.name != "highs":
                raise
            # HiGHS's presolve also fails outright now and then (kError [INTERNAL]: once in the
            # brute force, on a near-tie model it solved when run again): once more without
            # presolve, and the first error is what is reported when that fails too
            try:
                res = self._solve(proto, len(model.vars), limit, threads, progress, model_params, presolve=False,
                                  **extra)
            except SolverError:
                raise first from None
            res = replace(res, detail=f"presolve failed ({first}); solved without presolve. {res.detail}".strip())
        res = replace(res, time_s=res.time_s + handed)
        if self.name != "highs" or res.status is not Status.INFEASIBLE or not confirm_infeasible:
            return res
        # The HiGHS bundled with OR-Tools 9.15 has a presolve bug: on some thin models (a
        # tightened margin, the --maximize-robustness tie-break) it declares a feasible model
        # infeasible (tests/solve/test_highs_presolve.py holds a 45-row witness; HiGHS 1.16
        # solves it). Without presolve HiGHS is right, and its infeasibility proofs on our
        # models take tens of ms, so every infeasibility claim is confirmed that way.
        left = None if time_limit_s is None else max(0.0, time_limit_s - res.time_s)
        again = self._solve(proto, len(model.vars), left, threads, progress, model_params, presolve=False, **extra)
        if again.status is Status.INFEASIBLE:
            return replace(again, time_s=res.time_s + again.time_s)
        note = f"presolve claimed infeasible; without presolve: {again.status.value}"
        return replace(again, time_s=res.time_s + again.time_s, detail=f"{note}. {again.detail}".strip(),
                       extra={**again.extra, "presolve_false_infeasible": True})

    def _solve(self, proto: model_pb2.ModelProto, n: int, time_limit_s: float | None, threads: int,
               progress: ProgressFn | None, model_params: model_parameters_pb2.ModelSolveParametersProto, *,
               presolve: bool, solution_limit: int | None = None, cutoff: float | None = None) -> SolveResult:
        t0 = time.perf_counter()

        def on_log(lines: list[str]) -> None:
            if progress is None:
                return
            for line in lines:
                row = parse_log_row(self.name, line)
                if row is not None:
                    progress(row)

        # The log is asked for even when no progress is shown: the solve stays in C++ on the main
        # thread, where Python runs a signal's handler only at a callback, and HiGHS ignores
        # MathOpt's interrupter. Without it, Ctrl-C in a notebook waited for the time limit.
        params = self.params(time_limit_s, threads, log=True, solution_limit=solution_limit, cutoff=cutoff)
        if not presolve:
            params.highs.string_options["presolve"] = "off"
        try:
            # no solver-specific initialiser: the empty proto that ortools.math_opt.python's
            # StreamableSolverInitArguments().to_proto() gives, without importing that module's
            # 11 dataclasses (0.01-0.02 s at every compile; tests/solve/test_mathopt_init.py)
            res = core_solver.solve(
                proto, self.solver_type, parameters_pb2.SolverInitializerProto(), params,
                model_params, on_log,
                callback_pb2.CallbackRegistrationProto(), None, None,
            )
        except Exception as exc:  # the pybind layer raises its own status type
            raise SolverError(f"{self.name} failed: {exc}") from None
        return _parse(res, n, self.name, time.perf_counter() - t0)


_R = result_pb2.TerminationReasonProto


def _parse(res: result_pb2.SolveResultProto, n: int, name: str, elapsed: float) -> SolveResult:
    term = res.termination
    values = None
    objective = None
    for sol in res.solutions:
        if sol.HasField("primal_solution") and sol.primal_solution.feasibility_status == solution_pb2.SOLUTION_STATUS_FEASIBLE:
            vv = sol.primal_solution.variable_values
            values = np.zeros(n)
            values[np.asarray(vv.ids, dtype=int)] = np.asarray(vv.values)
            objective = sol.primal_solution.objective_value
            break
    bound = term.objective_bounds.dual_bound if term.HasField("objective_bounds") else None
    if bound is not None and not math.isfinite(bound):
        bound = None
    reason = term.reason
    if reason == _R.TERMINATION_REASON_OPTIMAL:
        status = Status.OPTIMAL
    elif reason in (_R.TERMINATION_REASON_INFEASIBLE,):
        status = Status.INFEASIBLE
    elif reason in (_R.TERMINATION_REASON_FEASIBLE, _R.TERMINATION_REASON_NO_SOLUTION_FOUND):
        status = Status.TIMEOUT if term.limit == result_pb2.LIMIT_TIME else Status.FEASIBLE
    elif reason == _R.TERMINATION_REASON_INFEASIBLE_OR_UNBOUNDED:
        status = Status.INFEASIBLE  # every variable is bounded, so never unbounded
    else:
        raise SolverError(f"{name} stopped: {_R.Name(reason)} {term.detail}")
    if status is Status.OPTIMAL and values is None:
        raise SolverError(f"{name} reported optimal without a solution")
    return SolveResult(status, name, values, objective, bound, elapsed, term.detail)


register("highs", lambda: MathOptBackend("highs", parameters_pb2.SOLVER_TYPE_HIGHS))
register("scip", lambda: MathOptBackend("scip", parameters_pb2.SOLVER_TYPE_GSCIP))
