"""The shipped LNS worker's whole search (stlc.solve.lns_worker.run: the coarse start, then
polish with its restarts) on one instance of case 3's family, in this process, for a wall
deadline: the default's worker exactly, without the exact search beside it.

    PYTHONPATH=. python bench/case3/worker_path.py NAME SEED [SECONDS]    # default 28 s

NAME is case3, tighter, window or startups (bench/budget.py's family). Run it on a core of
its own (it reads the wall clock, as the worker does); prints the wall and CPU seconds and
every cheaper schedule's cost in order. Run from an older tree (PYTHONPATH=that tree) for the
same measurement of its worker.
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
import time
from pathlib import Path

from stlc.dsl import load_spec
from stlc.encode import build_model
from stlc.pipeline.compiler import schedule_steps
from stlc.plant.load import load_plant
from stlc.solve import lns_worker
from stlc.solve.lns import LnsOptions

ROOT = Path(__file__).resolve().parents[2]
FAMILY = {"case3": ({"eps": "-0.015"}, {}), "tighter": ({"eps": "-0.02"}, {}),
          "window": ({"eps": "-0.015", "ta": "0.8"}, {}), "startups": ({"eps": "-0.015"}, {"objective.startup": "5"})}


def main() -> None:
    name, seed = sys.argv[1], int(sys.argv[2])
    seconds = float(sys.argv[3]) if len(sys.argv) > 3 else 28.0
    params, over = FAMILY[name]
    plant = load_plant(str(ROOT / "plants/microgrid.toml"), overrides=over)
    spec = load_spec(str(ROOT / "specs/paper.stl"), ts=plant.ts, params=params,
                     signal_units={n: s.unit for n, s in plant.signals.items()})
    enc = build_model(spec, plant)
    out = io.StringIO()
    t0, c0 = time.monotonic(), time.process_time()
    with tempfile.TemporaryDirectory() as tmp, contextlib.redirect_stdout(out):
        lns_worker.run(enc.model, schedule_steps(enc), None, LnsOptions(seed=seed), time.monotonic() + seconds,
                       Path(tmp) / "best.npy", parent=os.getppid())
    costs = [round(float(x)) for x in out.getvalue().split()]
    print(name, seed, "cost", costs[-1] if costs else None, "wall", round(time.monotonic() - t0, 1), "cpu",
          round(time.process_time() - c0, 1), costs, flush=True)


if __name__ == "__main__":
    main()
