"""The paper's cases on its AFR (built by hand from eq. AFR): schedules checked by simulation
and the monitor (a), and the three backends agreeing on the optimum (c)."""

from __future__ import annotations

import numpy as np
import pytest
from stlc_fixtures import afr_plant, paper_spec

from stlc.monitor import evaluate
from stlc.pipeline.compiler import compile_schedule
from stlc.plant.model import simulate
from stlc.solve import Status


@pytest.fixture(scope="module")
def plant():
    return afr_plant()


def checked(spec, plant, res, margin=0.0):
    """(a): simulate the schedule, monitor it, compare with what the compiler reported."""
    s = res.schedule
    b = s.matrix([u.name for u in plant.inputs])
    _, sig = simulate(plant, b)
    mon = evaluate(spec, sig, ts=plant.ts)
    for name, r in mon.requirements.items():
        assert r.robustness >= margin
        assert s.robustness[name] == pytest.approx(r.robustness, abs=1e-12)
    for name, v in sig.items():
        assert np.allclose(s.signals[name], v, atol=1e-12)
    return s


def test_case1_all_backends_agree(plant):
    # On a 1.5 s horizon, not the paper's 4 s: the support is over by then, so the optimum is the
    # same 87 (pinned on 4 s below), and CP-SAT proves it in 4.9 s of CPU instead of 23 s (49 s
    # wall at load 7, past the 120 s limit at load 10 and more).
    spec = paper_spec(tls=False)
    assert compile_schedule(spec, plant).schedule.objective == 87.0
    short = afr_plant(horizon=1.5)
    objs = {}
    for name in ("highs", "scip", "cpsat"):
        res = compile_schedule(spec, short, solver=name, time_limit_s=120)
        assert res.status is Status.OPTIMAL, name
        s = checked(spec, short, res)
        objs[name] = s.objective
    assert objs["highs"] == objs["scip"] == objs["cpsat"] == 87.0


def test_margin_is_met_and_costs_more(plant):
    spec = paper_spec(tls=False)
    base = compile_schedule(spec, plant)
    tight = compile_schedule(spec, plant, margins=0.01)
    s = checked(spec, plant, tight, margin=0.01)
    assert s.objective >= base.schedule.objective
    loose = compile_schedule(spec, plant, margins=-0.05)
    assert loose.schedule.objective <= base.schedule.objective
    assert min(loose.schedule.robustness.values()) >= -0.05


def test_per_requirement_margins_and_unknown_names(plant):
    from stlc.errors import EncodeError

    spec = paper_spec(tls=False)
    res = compile_schedule(spec, plant, margins={"freq_limit": 0.02})
    checked(spec, plant, res)
    assert res.schedule.robustness["freq_limit"] >= 0.02
    with pytest.raises(EncodeError, match="unknown requirement"):
        compile_schedule(spec, plant, margins={"nope": 0.1})


def test_maximize_robustness_with_cost_cap(plant):
    spec = paper_spec(tls=False)
    res = compile_schedule(spec, plant, maximize_robustness=True, cost_cap=100.0, time_limit_s=60)
    s = res.schedule
    assert s.mode == "max-robustness"
    cost = s.effort + 10 * s.startups
    assert cost <= 100.0
    base = compile_schedule(spec, plant).schedule
    assert min(s.robustness.values()) >= min(base.robustness.values()) - 1e-9


def test_time_limit_gives_the_best_schedule_with_status_timeout(plant):
    spec = paper_spec(eps=-0.015)
    res = compile_schedule(spec, plant, time_limit_s=3.0)
    assert res.status is Status.TIMEOUT
    if res.schedule is not None:  # HiGHS finds incumbents within a second here
        checked(spec, plant, res)
        assert res.schedule.status == "timeout" and res.schedule.solver["gap"] > 0


@pytest.mark.parametrize("eps", [0.0])
def test_case2_all_backends_agree(eps):
    # Case 2 sampled at 50 ms, not 20 ms: on 20 ms CP-SAT did not prove it in 600 s (212 s of
    # CPU, bound 75 against 105, load 7). On 50 ms the same spec (its 1 s recovery window now
    # 20 samples) on the same plant is proven by all three in seconds (CP-SAT 5 s of CPU), and
    # the recovery requirement still binds: it costs more than case 1 at that step.
    ts = 0.05
    spec, plant = paper_spec(eps=eps, ts=ts), afr_plant(ts=ts)
    objs = {}
    for name in ("highs", "scip", "cpsat"):
        res = compile_schedule(spec, plant, solver=name, time_limit_s=600)
        assert res.status is Status.OPTIMAL, name
        objs[name] = checked(spec, plant, res).objective
    assert len(set(objs.values())) == 1, objs
    assert objs["highs"] > compile_schedule(paper_spec(tls=False, ts=ts), plant).schedule.objective
