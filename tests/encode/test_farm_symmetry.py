"""Several groups of identical WTGs at once (issue 19 item 3): each group gets the strongest
exact treatment (counts when every row sees it through the sum, else an effort order when the
spec is symmetric under swaps within it, else none), none is assumed across groups, and the
optimum with symmetry handling is the brute-force optimum over all schedules and the optimum
of a solve without any symmetry handling."""

from __future__ import annotations

import math

import numpy as np
import pytest
from stlc_oracle import all_schedules, batch_cost, batch_signals, rho

from stlc.dsl import lower_text
from stlc.encode import GUARD, build_model
from stlc.encode.size import predict_size
from stlc.logic.span import judged_end
from stlc.plant.model import Input, LinearPlant, Signal
from stlc.solve import Status, backend


def small_farm(seed: int, m: int = 4, T: int = 4) -> LinearPlant:
    """A shared frequency-like state `df` pushed down by a disturbance and pulled up by every
    WTG's support, and a rotor state `wtgK.dwr` per WTG driven by its own input only. WTGs
    1, 2 are copies; so are 3, 4 (other parameters); with m = 3 the third stands alone."""
    rng = np.random.default_rng(seed)
    kinds = [0, 0, 1, 1][:m] if m == 4 else [0, 0, 1]
    pars = [(rng.uniform(0.2, 0.6), rng.uniform(0.4, 0.9), rng.uniform(0.5, 0.9), rng.uniform(0.5, 1.0))
            for _ in range(2)]  # per kind: effect on df, rotor pole, rotor gain, magnitude
    n = m + 1
    Ad = np.zeros((n, n))
    Bd = np.zeros((n, m))
    Ad[0, 0] = 0.7
    for i, k in enumerate(kinds):
        g, a, b, _ = pars[k]
        Bd[0, i] = g
        Ad[i + 1, i + 1] = a
        Bd[i + 1, i] = -b
    Ed = np.zeros((n, 1))
    Ed[0, 0] = -1.0
    names = [f"wtg{i + 1}" for i in range(m)]
    signals = {"df": Signal("df", "", np.eye(n)[0], np.zeros(m))}
    for i, w in enumerate(names):
        signals[f"{w}.dwr"] = Signal(f"{w}.dwr", "", np.eye(n)[i + 1], np.zeros(m))
    inputs = tuple(Input(f"{w}.on", True, pars[k][3], owner=w) for w, k in zip(names, kinds))
    groups = tuple(tuple(i for i, k in enumerate(kinds) if k == kind) for kind in (0, 1))
    return LinearPlant(
        name="farm", states=("df", *(f"{w}.dwr" for w in names)), state_units=("",) * n, inputs=inputs,
        A=Ad, B=Bd, E=Ed, d=np.array([1.0]), Ad=Ad, Bd=Bd, Ed=Ed, x0=np.zeros(n), ts=1.0, steps=T,
        signals=signals, effort_weight=1.0, startup_weight=2.0,
        identical_groups=tuple(g for g in groups if len(g) > 1), path="<farm>",
    )


def brute(plant: LinearPlant, spec):
    b = all_schedules(len(plant.inputs), plant.steps)
    ends = [judged_end(r.formula, plant.steps) for r in spec.requirements]
    sig = batch_signals(plant, b, max(ends))
    rob = np.min([rho(r.formula, {k: v[:, : e + 1] for k, v in sig.items()}, e + 1)[:, 0]
                  for r, e in zip(spec.requirements, ends)], axis=0)
    return rob, batch_cost(plant, b)


def solve(spec, plant, **kw) -> tuple[Status, float | None, list]:
    enc = build_model(spec, plant, **kw)
    res = backend("highs").solve(enc.model, time_limit_s=60, threads=1, progress=None)
    counted = [g for g, _ in enc.counts]
    # a counted group is listed "layered" in enc.groups too (its schedule is read back layered)
    treated = [("counted" if g in counted else k, g) for k, g in enc.groups]
    treated += [("counted", g) for g in counted if ("counted", g) not in treated]
    return res.status, res.objective, treated


def limits(plant: LinearPlant, seed: int, per: dict[int, float | None]) -> str:
    """One `always wtgK.dwr >= lim` per WTG whose limit is not None, at a level that a WTG on for
    the whole horizon would pass: `per[i]` is the fraction of that worst dip allowed."""
    b = np.ones((1, len(plant.inputs), plant.steps), dtype=np.int8)
    sig = batch_signals(plant, b)
    out = []
    for i, frac in per.items():
        if frac is not None:
            name = f"wtg{i + 1}.dwr"
            out.append(f"requirement s{i + 1}: always {name} >= {frac * float(sig[name].min()):.6f}")
    return "\n".join(out)


def spec_for(plant: LinearPlant, seed: int, per: dict[int, float | None]):
    """A nadir and a recovery on df (levels from the unsupported and the fully supported
    responses, so the problem is neither trivial nor infeasible), and the rotor limits."""
    m, T = len(plant.inputs), plant.steps
    off = batch_signals(plant, np.zeros((1, m, T), dtype=np.int8))["df"][0]
    on = batch_signals(plant, np.ones((1, m, T), dtype=np.int8))["df"][0]
    rng = np.random.default_rng(seed + 1)
    nadir = float(off.min() + rng.uniform(0.3, 0.7) * (on.min() - off.min()))
    rec = float(off[-1] + rng.uniform(0.3, 0.7) * (on[-1] - off[-1]))
    text = (f"requirement nadir: always df >= {nadir:.6f}\n"
            f"requirement recovery: eventually[0, 2 s] always df >= {rec:.6f}\n" + limits(plant, seed, per))
    return lower_text(text + "\n", ts=plant.ts)


SYMMETRIC = {0: 0.6, 1: 0.6, 2: 0.5, 3: 0.5}  # the same limit within each group
CASES = [
    ("no rotor limits: both groups counted", 4, {}, {"counted": 2}),
    ("symmetric limits in both groups: two effort orders", 4, SYMMETRIC, {"effort": 2}),
    ("limits on group 1 only: effort there, counts in group 2", 4, {0: 0.6, 1: 0.6}, {"effort": 1, "counted": 1}),
    ("one member limited: group 1 untreated, group 2 counted", 4, {0: 0.6}, {"counted": 1}),
    ("different limits within group 2: only group 1 ordered", 4, {0: 0.6, 1: 0.6, 2: 0.4, 3: 0.7}, {"effort": 1}),
    ("3 WTGs, a pair and a single: the pair ordered", 3, {0: 0.6, 1: 0.6, 2: 0.5}, {"effort": 1}),
]


@pytest.mark.parametrize("label, m, per, treatment", CASES, ids=[c[0] for c in CASES])
@pytest.mark.parametrize("seed", range(4))
def test_symmetry_per_group_keeps_the_brute_force_optimum(label, m, per, treatment, seed) -> None:
    plant = small_farm(seed, m=m, T=4 if m == 4 else 5)
    spec = spec_for(plant, seed, per)
    rob, cost = brute(plant, spec)
    ok0, ok2 = rob >= 0, rob >= 2 * GUARD
    status, obj, treated = solve(spec, plant)
    kinds: dict[str, int] = {}
    for k, g in treated:
        kinds[k] = kinds.get(k, 0) + 1
        # a treated group never mixes WTGs of different kinds (no symmetry across differing WTGs)
        assert tuple(g) in {tuple(x) for x in plant.identical_groups} or set(g) <= set(plant.identical_groups[0]) \
            or set(g) <= set(plant.identical_groups[-1])
    assert kinds == treatment
    nosym = solve(spec, plant, symmetry=False)
    assert nosym[2] == []
    if not ok0.any():
        assert status is Status.INFEASIBLE and nosym[0] is Status.INFEASIBLE
        return
    if ok2.any():
        assert status is Status.OPTIMAL and nosym[0] is Status.OPTIMAL
    if status is Status.INFEASIBLE:
        assert not ok2.any()
        return
    best0, best2 = cost[ok0].min(), (cost[ok2].min() if ok2.any() else math.inf)
    assert best0 - 1e-9 <= obj <= best2 + 1e-9  # type: ignore[operator]
    assert obj == pytest.approx(nosym[1])


def test_predict_size_counts_the_groups_build_counts_with_a_named_input() -> None:
    """A spec that names `wtg1.on` takes wtg1 out of its counted group (build_model); the size
    prediction counted it still and under-counted the binaries."""
    plant = small_farm(0)
    spec = lower_text("requirement nadir: always df >= -1.5\nrequirement u: always[0, 1 s] not wtg1.on\n", ts=1.0)
    enc = build_model(spec, plant)
    assert [g for g, _ in enc.counts] == [(2, 3)]
    est = predict_size(spec, plant)
    assert est.variables == enc.model.stats().variables
