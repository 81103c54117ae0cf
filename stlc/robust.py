"""Compile, verify on the nonlinear model, tighten: the automatic robust margin, end to end.

`stlc.margin.search_margin` is the search; this module gives it the real compile step
(`stlc.compiler.compile_schedule` with per-requirement margins) and the real verify step
(the schedule replayed on a `stlc.simulate` model and monitored against the original spec).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from stlc.compiler import CompileResult, compile_schedule
from stlc.logic import CoreSpec
from stlc.margin import MarginResult, Step, search_margin
from stlc.monitor import evaluate
from stlc.plant.model import LinearPlant
from stlc.simulate import make_model
from stlc.solve import Status


def verified_robustness(spec: CoreSpec, plant: LinearPlant, inputs: np.ndarray, model: Any) -> dict[str, float]:
    """Each requirement's robustness when `inputs` (m, T) is replayed on `model`."""
    sim = model.run(np.asarray(inputs, dtype=float), ts=plant.ts, trigger=plant.trigger_threshold)
    result = evaluate(spec, sim.samples, ts=plant.ts, t0=sim.t_trigger)
    return {name: float(r.robustness) for name, r in result.requirements.items()}


def auto_margin(
    spec: CoreSpec,
    plant: LinearPlant,
    *,
    model: str = "nonlinear",
    tol: float = 1e-3,
    max_iter: int = 20,
    on_step: Callable[[Step], None] | None = None,
    **compile_options: Any,
) -> MarginResult[CompileResult]:
    """The smallest margins for which the compiled schedule meets `spec` on `model`."""
    sim_model = make_model(model, plant)
    names = [u.name for u in plant.inputs]

    def compile_fn(margins: dict[str, float]) -> tuple[CompileResult | None, float | None, str]:
        res = compile_schedule(spec, plant, margins=margins, **compile_options)
        if res.schedule is None or res.status is Status.INFEASIBLE:
            return None, None, res.status.value
        return res, res.schedule.objective, res.status.value

    def verify_fn(res: CompileResult) -> dict[str, float]:
        assert res.schedule is not None
        return verified_robustness(spec, plant, res.schedule.matrix(names), sim_model)

    return search_margin([r.name for r in spec.requirements], compile_fn, verify_fn,
                         tol=tol, max_iter=max_iter, on_step=on_step)
