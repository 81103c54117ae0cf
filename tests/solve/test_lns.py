"""The budget search (stlc.solve.lns): short exact search, neighbourhood search, exact search again.

Tested on case 3's family at a 1.6 s horizon (T = 80, each proven optimal in seconds): case 3
itself (eps = -0.015), a tighter band (eps = -0.02), a shorter recovery window (ta = 0.8 s)
and cheaper start-ups (objective.startup = 5). The optima are computed here by the plain
exact search; no figure is hard-coded. No test times anything against a clock: the time
limit is checked on what the method asks of its backend (bench/budget.py measures times).
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np
import pytest

from stlc.dsl import load_spec
from stlc.encode import build_model, schedule_cost
from stlc.milp.ir import Model
from stlc.pipeline.compiler import check_schedule, compile_schedule, schedule_steps
from stlc.plant.load import load_plant
from stlc.solve import Status, backend
from stlc.solve.base import SolveResult
from stlc.solve.lns import (
    PACE_MAX,
    LnsOptions,
    load_pace,
    neighbourhood,
    objective_step,
    pick_windows,
    polish,
    solve_within_budget,
    stretched,
)

ROOT = Path(__file__).resolve().parents[2]
PLANT = str(ROOT / "plants" / "microgrid.toml")
PAPER = str(ROOT / "specs" / "paper.stl")
OFF = LnsOptions(enabled=False)

FAMILY = {  # name: (spec params, plant overrides)
    "case3": ({"eps": "-0.015"}, {}),
    "tighter": ({"eps": "-0.02"}, {}),
    "window": ({"eps": "-0.015", "ta": "0.8"}, {}),
    "startups": ({"eps": "-0.015"}, {"objective.startup": "5"}),
}


def setting(name: str, horizon: float = 1.6):
    params, over = FAMILY[name]
    plant = load_plant(PLANT, overrides={"schedule.horizon": str(horizon), **over})
    spec = load_spec(PAPER, ts=plant.ts, params=params, signal_units={n: s.unit for n, s in plant.signals.items()})
    return spec, plant


@pytest.fixture(scope="module")
def optima():
    """Each member's optimum by the plain exact search (proven)."""
    out = {}
    for name in FAMILY:
        spec, plant = setting(name)
        r = compile_schedule(spec, plant, lns=OFF)
        assert r.status is Status.OPTIMAL
        out[name] = r.schedule.objective
    return out


def all_on(model: Model, enc, steps) -> np.ndarray:
    """A full feasible assignment: every unit on at every step (the most support there is),
    completed by the solver with the schedule fixed."""
    x = np.zeros(len(model.vars))
    for idx in steps:
        for i in idx:
            x[i] = model.vars[i].hi
    res = backend("highs").solve(neighbourhood(model, steps, x, set(), math.inf), time_limit_s=None, threads=1,
                                 progress=None)
    assert res.status is Status.OPTIMAL
    return res.values


@pytest.mark.parametrize("name", list(FAMILY))
def test_the_budget_search_reaches_the_optimum(name, optima):
    """The whole method, its neighbourhood search made to run (a first exact search too short
    to prove anything, with every unit on as its hint so that it has an incumbent at any
    load), ends at the optimum the plain search proved, proven again."""
    spec, plant = setting(name)
    on = np.ones((len(plant.inputs), plant.steps), dtype=int)
    r = compile_schedule(spec, plant, hint=on, lns=LnsOptions(first_s=0.2, lns_s=2.0, sub_s=0.5, pace=1.0))
    assert r.solve.extra.get("lns_rounds", 0) >= 1
    assert r.status is Status.OPTIMAL and r.schedule.objective == pytest.approx(optima[name])
    assert r.solve.bound == pytest.approx(optima[name], abs=1e-6)


@pytest.mark.parametrize("name", list(FAMILY))
def test_rounds_from_the_dearest_schedule_only_get_cheaper(name, optima):
    """From every unit on at every step, each round's schedule is the whole model's, cheaper
    than the last, re-checked by simulation and the monitor, and never below the optimum."""
    spec, plant = setting(name)
    enc = build_model(spec, plant)
    steps = schedule_steps(enc)
    x = all_on(enc.model, enc, steps)
    start = float(np.dot(enc.model.obj_coef, x[enc.model.obj_index]))
    costs: list[float] = []
    done = polish(backend("highs"), enc.model, steps, x, start, end=time.perf_counter() + 60.0,
                  options=LnsOptions(sub_s=0.5), max_rounds=8, on_improve=costs.append)
    b = enc.schedule_from(done.values)
    cost = schedule_cost(plant, b)[0]
    assert done.improvements >= 1 and costs == sorted(costs, reverse=True) and costs[0] < start
    assert cost == pytest.approx(done.objective) and optima[name] - 1e-6 <= cost < start
    _, rob = check_schedule(spec, plant, b)
    assert min(rob.values()) >= 0.0


class Recording:
    """A backend that passes every solve to HiGHS and keeps what it was asked and answered."""

    name = "highs"

    def __init__(self) -> None:
        self.calls: list[tuple[float, float | None, SolveResult, Model]] = []
        self.inner = backend("highs")

    def solve(self, model, *, time_limit_s, threads, progress, hint=None):
        t = time.perf_counter()
        res = self.inner.solve(model, time_limit_s=time_limit_s, threads=threads, progress=progress, hint=hint)
        self.calls.append((t, time_limit_s, res, model))
        return res


def test_never_dearer_than_the_exact_search_it_starts_from():
    """The first call is the plain exact search with the caller's hint; the answer is a
    schedule of the whole model, re-checked, and no dearer than that search's incumbent."""
    spec, plant = setting("case3", horizon=4.0)
    enc = build_model(spec, plant)
    steps = schedule_steps(enc)
    hint = enc.hint_from(np.ones((enc.m, enc.T), dtype=int))
    rec = Recording()
    opts = LnsOptions(first_s=1.0, lns_s=3.0, sub_s=1.0, pace=1.0)
    res = solve_within_budget(rec, enc.model, steps, time_limit_s=6.0, threads=1, progress=None, hint=hint,
                              options=opts)
    first = rec.calls[0][2]
    assert first.values is not None and res.values is not None
    assert res.objective <= first.objective + 1e-9
    b = enc.schedule_from(res.values)
    assert schedule_cost(plant, b)[0] <= first.objective + 1e-6
    _, rob = check_schedule(spec, plant, b)
    assert min(rob.values()) >= 0.0
    # the bound is the exact searches' (the whole model's), never a sub-MILP's
    exact = [r.bound for _, _, r, m in rec.calls if m is enc.model and r.bound is not None]
    assert len(rec.calls) > 2 and res.bound == max(exact) and res.bound <= res.objective + 1e-6


def test_every_solve_it_asks_for_ends_by_the_deadline():
    spec, plant = setting("case3", horizon=4.0)
    enc = build_model(spec, plant)
    rec = Recording()
    limit = 4.0
    t0 = time.perf_counter()
    solve_within_budget(rec, enc.model, schedule_steps(enc), time_limit_s=limit, threads=1, progress=None, hint=None,
                        options=LnsOptions(first_s=1.0, sub_s=0.5, pace=1.0))
    assert len(rec.calls) >= 2  # the first exact search, then rounds
    for t, lim, _, _ in rec.calls:
        assert lim is not None and lim > 0 and t + lim <= t0 + limit + 1e-3


def test_an_easy_problem_is_the_plain_search():
    """Case 1's spec shape (no recovery) is proven in the first search: one call, as before."""
    spec, plant = setting("case3")
    easy = type(spec)(tuple(r for r in spec.requirements if r.name != "recovery"), spec.ts, spec.path)
    enc = build_model(easy, plant)
    rec = Recording()
    res = solve_within_budget(rec, enc.model, schedule_steps(enc), time_limit_s=None, threads=1, progress=None,
                              hint=None, options=LnsOptions())
    assert res.status is Status.OPTIMAL and len(rec.calls) == 1


def test_without_a_time_limit_it_ends_proven(optima):
    spec, plant = setting("startups")
    r = compile_schedule(spec, plant, lns=LnsOptions(first_s=0.2, lns_s=1.0, sub_s=0.5, pace=1.0))
    assert r.status is Status.OPTIMAL and r.schedule.objective == pytest.approx(optima["startups"])
    assert r.solve.bound == pytest.approx(optima["startups"], abs=1e-6) and r.solve.gap == 0.0


def test_objective_step_and_windows():
    spec, plant = setting("case3")
    enc = build_model(spec, plant)
    assert objective_step(enc.model) == 1.0  # effort 1 and start-up 10: integral costs
    plant5 = load_plant(PLANT, overrides={"schedule.horizon": "2", "objective.effort": "0.5"})
    assert objective_step(build_model(spec, plant5).model) == 0.0  # 0.5 is not integral: a relative step
    rng = np.random.default_rng(0)
    free = pick_windows(rng, 100, 0.3, 2)
    assert 15 <= len(free) <= 30 and free <= set(range(100))


def test_durations_stretch_with_the_load():
    o = stretched(LnsOptions(first_s=5.0, sub_s=2.0, stall_s=10.0, lns_s=30.0, pace=2.0))
    assert (o.first_s, o.sub_s, o.stall_s, o.lns_s) == (10.0, 4.0, 20.0, 30.0)  # the LNS's whole budget stays
    assert 1.0 <= load_pace() <= PACE_MAX


def test_options_are_checked():
    with pytest.raises(ValueError, match="share"):
        LnsOptions(share=0)
    with pytest.raises(ValueError, match="sub_s"):
        LnsOptions(sub_s=math.inf)


def test_the_budget_search_is_opt_in():
    """Off unless asked for: on an idle machine it made case 2 3.4x slower (docs/performance.md)."""
    from click.testing import CliRunner

    from stlc.cli.compile import compile as compile_cmd
    from stlc.pipeline.options import CompileOptions

    assert CompileOptions().lns.enabled is False
    assert LnsOptions().enabled is True  # what `--lns` and `CompileOptions(lns=LnsOptions())` ask for
    assert "--lns / --no-lns" in CliRunner().invoke(compile_cmd, ["--help"]).output
    assert "[default: no-lns]" in " ".join(CliRunner().invoke(compile_cmd, ["--help"]).output.split())
