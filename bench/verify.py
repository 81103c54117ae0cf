"""Benchmark: one 4 s nonlinear verification run with 2 and with 10 WTGs, and the tolerance check.

    python bench/verify.py                 # table on stdout
    python bench/verify.py --repeat 9 --write docs/performance.md   # also (re)write our section

For each plant: the model build (DFIG equilibria + SMA, DG initialisation), then the median
wall time of `NonlinearMicrogrid.run` on a 4 s schedule (T = 200 samples at 20 ms) including
the outputs on the 5 ms grid and at the samples, with RHS / Jacobian counts; beside it the
same run with scipy's finite-difference Jacobian (the lever the exact Jacobian is) and the
tolerance check: the largest |df| change when the tolerances are tightened 10x and to
rtol 1e-8 / atol 1e-10.

Plants: plants/microgrid.toml (2 WTGs of 1.11 MVA), and the same microgrid with 10 WTGs of
0.222 MVA (the same 2.22 MVA of wind; ten full-size WTGs on the 5 MVA DG have no network
solution at the instant of the 0.7 MW step, see docs/nonlinear.md). Schedule ("staggered"):
WTG i is on for samples [5i, 60 + 5i) and [100, 130), so every WTG switches four times and
the 10-WTG run has 20 integration segments (the worst case for restarts).
"""

from __future__ import annotations

import argparse
import copy
import datetime
import os
import platform
import re
import statistics
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import scipy

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from stlc.fileio import atomic_write_text  # noqa: E402
from stlc.plant.load import build_plant  # noqa: E402
from stlc.plant.model import LinearPlant  # noqa: E402
from stlc.simulate import NonlinearMicrogrid  # noqa: E402

HEADING = "## Nonlinear verification"
TARGET = {2: 0.3, 10: 2.0}


def plant_with(n: int) -> LinearPlant:
    tree = tomllib.loads((ROOT / "plants" / "microgrid.toml").read_text())
    tree["schedule"]["horizon"] = 4.0
    if n != 2:
        w = tree["wtg"][0]
        tree["wtg"] = [dict(copy.deepcopy(w), name=f"wtg{i + 1}", base=2.22 / n) for i in range(n)]
    return build_plant(tree, path=f"microgrid-{n}wtg")


def staggered(n: int, T: int) -> np.ndarray:
    b = np.zeros((n, T))
    for i in range(n):
        b[i, 5 * i: 60 + 5 * i] = 1.0
        b[i, 100:130] = 1.0
    return b


def median_run(model: NonlinearMicrogrid, b: np.ndarray, repeat: int) -> tuple[float, dict]:
    times, res = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = model.run(b, ts=0.02)
        times.append(time.perf_counter() - t0)
    assert res is not None
    return statistics.median(times), res.diagnostics | {"df": res.signals["df"]}


def measure(n: int, repeat: int) -> dict:
    plant = plant_with(n)
    t0 = time.perf_counter()
    model = NonlinearMicrogrid(plant)
    build = time.perf_counter() - t0
    b = staggered(n, plant.steps)
    wall, diag = median_run(model, b, repeat)
    fd_wall, fd_diag = median_run(NonlinearMicrogrid(plant, jacobian="numerical"), b, max(1, repeat // 2))
    tight = NonlinearMicrogrid(plant, rtol=model.rtol / 10, atol=model.atol / 10).run(b, ts=0.02)
    ref = NonlinearMicrogrid(plant, rtol=1e-8, atol=1e-10).run(b, ts=0.02)
    return dict(
        n=n, build=build, wall=wall, rhs=diag["rhs_evals"], jac=diag["jac_evals"], segments=diag["segments"],
        residual=diag["equilibrium_residual"], fd_wall=fd_wall, fd_rhs=fd_diag["rhs_evals"],
        d10=float(np.max(np.abs(diag["df"] - tight.signals["df"]))),
        dref=float(np.max(np.abs(diag["df"] - ref.signals["df"]))),
        nadir=float(np.min(diag["df"])),
    )


def study(repeat: int) -> str:
    """The tolerance study on the 2-WTG plant: errors against rtol 1e-8 / atol 1e-10."""
    plant = plant_with(2)
    lines = ["| schedule | rtol | atol | max step (s) | run median (s) | RHS evals | max abs(df error) (Hz) | "
             "max abs(dPg error) at the samples (pu) |", "|" + "|".join(["---"] * 8) + "|"]
    for name, b in (("none", np.zeros((2, plant.steps))), ("staggered", staggered(2, plant.steps))):
        ref = NonlinearMicrogrid(plant, rtol=1e-8, atol=1e-10).run(b, ts=0.02)
        for rtol, max_step in ((1e-3, 0.1), (3e-4, 0.1), (1e-4, 0.1), (3e-5, 0.1), (3e-4, np.inf), (1e-4, np.inf)):
            model = NonlinearMicrogrid(plant, rtol=rtol, atol=rtol / 100, max_step=max_step)
            wall, diag = median_run(model, b, repeat)
            res = model.run(b, ts=0.02)
            e_df = float(np.max(np.abs(res.signals["df"] - ref.signals["df"])))
            e_pg = float(np.max(np.abs(res.samples["wtg1.dPg"] - ref.samples["wtg1.dPg"])))
            mark = " (default)" if (rtol, max_step) == (3e-4, 0.1) else ""
            lines.append(f"| {name} | {rtol:g}{mark} | {rtol / 100:g} | {max_step:g} | {wall:.3f} | "
                         f"{diag['rhs_evals']} | {e_df:.1e} | {e_pg:.1e} |")
    return "\n".join(lines)


def table(rows: list[dict]) -> str:
    head = ("| WTGs | build (s) | run median (s) | target (s) | RHS evals | Jacobians | segments | "
            "finite-difference Jacobian (s) | ratio | max abs(df change), tol/10 (Hz) | "
            "max abs(df change) vs 1e-8 (Hz) | equilibrium residual |")
    lines = [head, "|" + "|".join(["---"] * 12) + "|"]
    for r in rows:
        lines.append(
            f"| {r['n']} | {r['build']:.3f} | {r['wall']:.3f} | < {TARGET.get(r['n'], float('nan')):g} | {r['rhs']} | "
            f"{r['jac']} | {r['segments']} | {r['fd_wall']:.3f} | {r['fd_wall'] / r['wall']:.1f}x | "
            f"{r['d10']:.1e} | {r['dref']:.1e} | {r['residual']:.1e} |")
    return "\n".join(lines)


def machine() -> str:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"{os.cpu_count()} cores, {platform.machine()}, {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
            f"load average {load:.1f} at the end of the run")


def section(rows: list[dict], repeat: int) -> str:
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    return f"""{HEADING}

`python bench/verify.py --repeat {repeat}`, measured {when} on the shared development VM
({machine()}; other engineers' jobs share the 2 cores, so timings move with the load).
One 4 s nonlinear verification run (`NonlinearMicrogrid.run`: Radau, rtol 3e-4, atol 3e-6,
max step 0.1 s, exact Jacobian; outputs on the 5 ms grid and at the 201 samples included)
on the "staggered" schedule (every WTG switches four times). 2 WTGs: plants/microgrid.toml;
10 WTGs: the same microgrid with ten 0.222 MVA WTGs. "build": DFIG equilibria + SMA + DG
initialisation, once per plant. Medians of {repeat} runs (finite-difference Jacobian: scipy's
own, same run otherwise, median of {max(1, repeat // 2)}). OpenBLAS runs single-threaded during a
run (`stlc/simulate/threads.py`). For scale: the fact sheet's reference integration (Radau at
rtol 1e-6, finite-difference Jacobian) took 1.0-1.3 s for 6 s with 2 WTGs on this machine type
(its figure, not re-measured here). Tolerance study and the choice of tolerances:
docs/nonlinear.md.

{table(rows)}
"""


def write_section(path: Path, text: str) -> None:
    doc = path.read_text() if path.exists() else "# Performance\n"
    pattern = re.compile(rf"^{re.escape(HEADING)}\n.*?(?=^## |\Z)", re.S | re.M)
    if pattern.search(doc):
        doc = pattern.sub(lambda _m: text + "\n", doc, count=1)
    else:
        doc = doc.rstrip("\n") + "\n\n" + text
    atomic_write_text(path, doc.rstrip("\n") + "\n")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--wtgs", default="2,10")
    ap.add_argument("--write", type=Path, help="replace the '## Nonlinear verification' section of this file")
    ap.add_argument("--study", action="store_true", help="also print the tolerance study (for docs/nonlinear.md)")
    args = ap.parse_args()
    rows = []
    for n in (int(v) for v in args.wtgs.split(",")):
        print(f"measuring {n} WTGs ...", file=sys.stderr)
        rows.append(measure(n, args.repeat))
    text = section(rows, args.repeat)
    print(text)
    if args.study:
        print("measuring the tolerance study ...", file=sys.stderr)
        print(study(3))
    if args.write:
        write_section(args.write, text)
        print(f"wrote {args.write}", file=sys.stderr)


if __name__ == "__main__":
    main()
