"""Re-check a count schedule n(j) (.npy) the way stlc checks every schedule: simulate + monitor.

Builds the layered WTG schedule b_i(j) = [n(j) >= i], simulates the plant, evaluates the spec
with the monitor and prints cost, effort, start-ups and each requirement's robustness.

    PYTHONPATH=. python bench/case3/check_schedule.py n.npy [--horizon H] [--eps E]
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

sys.path.insert(0, "bench/case3")
from problem import load_case  # noqa: E402

from stlc.pipeline.compiler import check_schedule  # noqa: E402
from stlc.encode import schedule_cost  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sched"); ap.add_argument("--horizon"); ap.add_argument("--eps", default="-0.015")
    a = ap.parse_args()
    case = load_case(eps=a.eps, horizon=a.horizon)
    n = np.load(a.sched).astype(int)
    b = np.stack([(n >= 1).astype(int), (n >= 2).astype(int)])
    _, rob = check_schedule(case.spec, case.plant, b)
    cost, effort, ups = schedule_cost(case.plant, b)
    print(f"cost {cost} effort {effort} start-ups {ups}")
    for q, r in rob.items():
        print(f"  {q}: robustness {r:.6g} {'OK' if r >= 0 else 'FAILS'}")
    print("n:", "".join(map(str, n)))


if __name__ == "__main__":
    main()
