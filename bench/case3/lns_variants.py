"""The LNS worker's search on case 3's family, variant against variant, for a budget of CPU
seconds (not wall): comparable on a loaded machine, where the wall clock is not.

    PYTHONPATH=. python bench/case3/lns_variants.py NAME CPU_S SEED VARIANT[,VARIANT...]

NAME is case3, tighter, window or startups (bench/budget.py's family); VARIANT is any of
`base` (the rounds of stlc.solve.lns.polish from the whole model's first schedule, as the
worker did before the coarse start), `coarse` (from stlc.solve.lns.first_schedule, the
worker's start now), `perkind` (each kind of round adapts its own size: the windows'
fraction, the edges' reach, the suffix's start), `hint` (each sub-MILP gets the incumbent
as a hint instead of the objective cutoff row), `subS` (sub-MILPs of S s instead of 2) and
`shift` (a fourth kind of round, stlc.solve.lns.shift_switches: a run of consecutive switch
points of the incumbent move, no new one appears; as many as prove, reach random) and
`noconfirm` (a sub-MILP's "infeasible" after HiGHS's presolve is taken as it is, not solved
again without presolve: MathOptBackend.solve's confirm_infeasible=False) and `solN` (a
sub-MILP ends at its N-th improving schedule, HiGHS's solution limit).

Every time limit handed to HiGHS is the idle-core seconds it stands for divided by the
share of a core this process has had so far (its CPU over its wall time), so a sub-MILP
of "2 s" gets about 2 s of CPU at any load. Prints the cost reached, the CPU and wall
seconds, the trajectory (CPU s, cost) and each round's kind (0 windows, 1 edges, 2 suffix, 3 shift),
its status (t timeout, o optimal, i infeasible) and whether it improved (+/-).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]

from stlc.dsl import load_spec  # noqa: E402
from stlc.encode import build_model  # noqa: E402
from stlc.milp.ir import Hint  # noqa: E402
from stlc.pipeline.compiler import schedule_steps  # noqa: E402
from stlc.plant.load import load_plant  # noqa: E402
from stlc.solve import backend, lns  # noqa: E402
from stlc.solve.base import Status  # noqa: E402

FAMILY = {"case3": ({"eps": "-0.015"}, {}), "tighter": ({"eps": "-0.02"}, {}),
          "window": ({"eps": "-0.015", "ta": "0.8"}, {}), "startups": ({"eps": "-0.015"}, {"objective.startup": "5"})}


def main() -> None:
    name, budget, seed, variant = sys.argv[1], float(sys.argv[2]), int(sys.argv[3]), set(sys.argv[4].split(","))
    params, over = FAMILY[name]
    plant = load_plant(str(ROOT / "plants/microgrid.toml"), overrides=over)
    spec = load_spec(str(ROOT / "specs/paper.stl"), ts=plant.ts, params=params,
                     signal_units={n: s.unit for n, s in plant.signals.items()})
    enc = build_model(spec, plant)
    model, steps = enc.model, schedule_steps(enc)
    solver = backend("highs")
    sub_s = next((float(v[3:]) for v in variant if v.startswith("sub")), 2.0)
    t0, c0 = time.monotonic(), time.process_time()

    def cpu() -> float:
        return time.process_time() - c0

    def share() -> float:
        w = time.monotonic() - t0
        return max(0.05, min(1.0, cpu() / w)) if w > 0.5 else 1.0

    if "coarse" in variant:
        lns.COARSE_S /= share()
        first = lns.first_schedule(solver, model, steps, time_limit_s=None)  # type: ignore[arg-type]
    else:
        first = solver.solve(model, time_limit_s=None, threads=1, progress=None, solution_limit=1)
    values, objective = first.values, float(first.objective)
    traj = [(round(cpu(), 1), round(objective))]
    rng = np.random.default_rng(seed)
    T = len(steps)
    fraction, reach, sfrac = lns.LnsOptions().free, 4, 0.4
    step = lns.objective_step(model)
    log: list[str] = []
    rounds = 0
    nkinds = 4 if "shift" in variant else 3
    size = lns.SHIFT_SIZE
    while cpu() < budget - 0.05:
        rounds += 1
        kind = rounds % nkinds
        sub = None
        if kind == 3:
            sw = lns.switch_points(steps, values)
            a = int(rng.integers(0, max(1, len(sw) - size + 1)))
            sreach = int(rng.integers(lns.SHIFT_REACH_MIN, lns.SHIFT_REACH_MAX + 1))
            sub = lns.shift_switches(model, steps, values, sreach, objective - step + 1e-6 * max(1.0, abs(objective)),
                                     set(sw[a:a + size])) if sw else None
            if sub is None:
                kind = 0
        if kind == 3:
            free = set()
        elif kind == 1:
            edges = lns.around_switches(steps, values, reach if "perkind" in variant else int(rng.integers(2, 7)))
            free = edges if 0 < len(edges) < T else lns.pick_windows(rng, T, fraction, 2)
        elif kind == 2 and "perkind" in variant:
            lo = max(1, int(sfrac * T))
            free = set(range(int(rng.integers(lo, max(lo + 1, T - max(1, T // 20)))), T))
        elif kind == 2:
            free = lns.suffix(rng, T)
        else:
            free = lns.pick_windows(rng, T, fraction, 2)
        cut = objective - step
        if sub is not None:
            hint = None
        elif "hint" in variant:
            sub = lns.neighbourhood(model, steps, values, free, math.inf)
            hint = Hint(tuple(range(len(values))), tuple(float(x) for x in values))
        else:
            sub = lns.neighbourhood(model, steps, values, free, cut + 1e-6 * max(1.0, abs(cut)))
            hint = None
        extra: dict[str, object] = {"confirm_infeasible": False} if "noconfirm" in variant else {}
        sol = next((int(v[3:]) for v in variant if v.startswith("sol")), None)
        if sol is not None:
            extra["solution_limit"] = sol
        res = solver.solve(sub, time_limit_s=min(sub_s, budget - cpu()) / share(), threads=1, progress=None, hint=hint,
                           **extra)
        ok = res.values is not None and res.objective is not None and lns.improves(model, res.objective, objective)
        log.append(f"{kind}{res.status.value[0]}{'+' if ok else '-'}")
        if ok:
            values, objective = res.values[:len(model.vars)], float(res.objective)
            traj.append((round(cpu(), 1), round(objective)))
            continue
        wider = res.status in (Status.OPTIMAL, Status.INFEASIBLE)
        if kind == 3:
            size = min(len(steps), size + 1) if wider else max(1, size - 1)
        elif "perkind" in variant and kind == 1:
            reach = min(12, reach + 1) if wider else max(1, reach - 1)
        elif "perkind" in variant and kind == 2:
            sfrac = max(0.2, sfrac - 0.05) if wider else min(0.9, sfrac + 0.05)
        elif wider:
            fraction = min(lns.FREE_MAX, fraction + lns.FREE_STEP)
        else:
            fraction = max(lns.FREE_MIN, fraction - lns.FREE_STEP)
    print(name, seed, ",".join(sorted(variant)), "cost", round(objective), "cpu", round(cpu(), 1), "wall",
          round(time.monotonic() - t0, 1), traj, " ".join(log), flush=True)


if __name__ == "__main__":
    main()
