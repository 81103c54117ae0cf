"""The pipeline: CoreSpec + LinearPlant -> MILP IR -> backend -> checked Schedule.

Every schedule a backend returns is simulated on the plant (stlc.plant.model.simulate) and
monitored (stlc.monitor.evaluate) before it is handed out; a schedule whose monitored
robustness falls short of its margin is a bug, reported as a SolverError, never returned.
"""

from __future__ import annotations

import hashlib
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stlc.encode import GUARD, Encoding, build_model, schedule_cost
from stlc.errors import SolverError
from stlc.logic.formula import CoreSpec
from stlc.monitor import evaluate
from stlc.plant.model import LinearPlant, simulate
from stlc.schedule import Schedule
from stlc.solve import SolveResult, Status, backend
from stlc.solve.base import ProgressFn

DEFAULT_SOLVER = "highs"
CHECK_TOL = 1e-9  # float noise allowed between the MILP's rows and the monitor's arithmetic


@dataclass
class CompileResult:
    status: Status
    schedule: Schedule | None
    encoding: Encoding
    solve: SolveResult
    build_time_s: float

    @property
    def model(self) -> dict[str, int]:
        return self.encoding.model.stats().as_dict()


def file_sha256(path: str) -> str:
    try:
        return hashlib.sha256(Path(path).read_bytes()).hexdigest()
    except OSError:
        return ""


def check_schedule(spec: CoreSpec, plant: LinearPlant, b: np.ndarray) -> tuple[dict[str, list[float]], dict[str, float]]:
    """Simulate and monitor a (m, T) schedule: (signals, robustness per requirement)."""
    _, sig = simulate(plant, b)
    res = evaluate(spec, sig, ts=plant.ts)
    rob = {name: float(r.robustness) for name, r in res.requirements.items()}
    return {k: [float(x) for x in v] for k, v in sig.items()}, rob


def compile_schedule(
    spec: CoreSpec,
    plant: LinearPlant,
    *,
    solver: str = DEFAULT_SOLVER,
    time_limit_s: float | None = None,
    margins: dict[str, float] | float = 0.0,
    maximize_robustness: bool = False,
    cost_cap: float | None = None,
    progress: ProgressFn | None = None,
    threads: int = 2,
    symmetry: bool = True,
    spec_params: dict[str, Any] | None = None,
    plant_overrides: dict[str, Any] | None = None,
) -> CompileResult:
    """The cheapest schedule whose predicted response meets `spec` (robustness >= margins).

    With `maximize_robustness`, the schedule maximising the smallest (robustness - margin)
    over the requirements instead, optionally with cost <= `cost_cap`.
    """
    t0 = time.perf_counter()
    # n(j) aggregation shortens HiGHS's and SCIP's LPs; CP-SAT propagates better on the b's
    enc = build_model(spec, plant, margins=margins, maximize_robustness=maximize_robustness,
                      cost_cap=cost_cap, symmetry=symmetry, aggregate=solver != "cpsat")
    build_s = time.perf_counter() - t0
    res = backend(solver).solve(enc.model, time_limit_s=time_limit_s, threads=threads, progress=progress)
    if res.values is None:
        status = Status.INFEASIBLE if res.status is Status.INFEASIBLE else Status.TIMEOUT
        return CompileResult(status, None, enc, res, build_s)
    b = enc.schedule_from(res.values)
    signals, rob = check_schedule(spec, plant, b)
    if maximize_robustness:  # every requirement must exceed its margin by the r the MILP found
        need = {q: enc.margins[q] + float(res.objective or 0.0) + GUARD for q in rob}
    else:
        need = dict(enc.margins)
    short = {q: (rob[q], need[q]) for q in rob if rob[q] < need[q] - CHECK_TOL}
    if short:
        detail = ", ".join(f"{q}: {r:.9g} < {m:g}" for q, (r, m) in short.items())
        raise SolverError(f"{solver} returned a schedule that fails the floating-point re-check ({detail})")
    cost, effort, startups = schedule_cost(plant, b)
    names = [u.name for u in plant.inputs]
    sched = Schedule(
        status=res.status.value,
        objective=float(cost) if not maximize_robustness else min(rob[q] - enc.margins[q] for q in rob),
        effort=effort,
        startups=startups,
        ts=float(plant.ts),
        horizon=float(plant.horizon),
        inputs={n: [int(x) for x in b[i]] for i, n in enumerate(names)},
        signals=signals,
        robustness=rob,
        solver={"name": solver, "time_s": float(res.time_s), "gap": res.gap, "bound": res.bound,
                "build_s": float(build_s), "detail": res.detail},
        model=enc.model.stats().as_dict(),
        spec={"path": spec.path, "sha256": file_sha256(spec.path), "params": dict(spec_params or {})},
        plant={"path": plant.path, "sha256": plant.sha256 or file_sha256(plant.path),
               "overrides": dict(plant_overrides or {})},
        margins=dict(enc.margins),
        owners={u.name: u.owner for u in plant.inputs if u.owner},
        mode="max-robustness" if maximize_robustness else "min-cost",
    )
    if not maximize_robustness and res.objective is not None and abs(res.objective - cost) > 1e-6 * max(1.0, abs(cost)):
        raise SolverError(f"{solver} reported objective {res.objective} but the schedule costs {cost}")
    return CompileResult(res.status, sched, enc, res, build_s)
