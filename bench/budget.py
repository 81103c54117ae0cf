"""Case 3 and its neighbours within a budget: this tree's default (the exact search with the LNS
worker beside it, stlc.solve.portfolio) against the release before it (BASELINE, a detached
worktree): its default (the worker beside the exact search as the third round built it:
started after 2 s of the exact search's CPU, from the coarse restriction, three kinds of
round each sizing its own neighbourhood, sub-MILPs of 2 s) and its plain exact search
(`--no-lns`).

    PYTHONPATH=. python bench/budget.py                 # 30 s and 120 s limits, ~30 min
    PYTHONPATH=. python bench/budget.py --limits 30     # 30 s only, ~7 min

Each run is a fresh process (`python bench/budget.py --one ...`) compiling through the pipeline
API with a progress hook, so every improvement of the incumbent is seen with its time (the
CLI's progress lines are throttled); the parent takes the child's wall and CPU time (os.wait4;
the CPU includes the LNS worker process, which the child waits for). The methods of one
instance run one after the other (the new one uses both cores, as it would for a user), in
one run of this bench, and the load average is printed beside each. The easy cases (paper
cases 1 and 2) are timed the same way without a limit, old and new alternating, `--repeat`
times each (medians).

Reported per instance and limit: the cost, bound and gap at the end, and when the incumbent
first came within 1 % of the best known cost (`--best NAME=COST`; default: case 3's proven
185, and for the others the cheapest schedule any run of this bench found).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "bench"))
from sidebyside import baseline_tree, compile_bytecode, machine  # noqa: E402

BASELINE = "1c4e59d"  # main before the fourth round (issue 19 item 4): the third round's worker
METHODS = {  # name: (tree, mode)
    "old --no-lns": ("old", "plain"),  # the plain exact search
    "old": ("old", "default"),  # the previous release's default: the third round's worker
    "new": ("new", "default"),  # this tree's default
}

PLANT = "plants/microgrid.toml"
FAMILY = {  # name: (spec, --set values)
    "case3": ("specs/paper.stl", ["eps=-0.015"]),
    "tighter": ("specs/paper.stl", ["eps=-0.02"]),
    "window": ("specs/paper.stl", ["eps=-0.015", "ta=0.8"]),
    "startups": ("specs/paper.stl", ["eps=-0.015", "objective.startup=5"]),
}
EASY = {"case1": ("specs/paper_no_tls.stl", []), "case2": ("specs/paper.stl", [])}
PROVEN = {"case3": 185.0}  # bench/case3/README.md: settle-step enumeration, 86 min


def one(spec: str, sets: list[str], limit: float | None, mode: str) -> None:
    """The child: one compile, its trajectory and result as JSON on stdout."""
    from stlc.cli.common import split_sets
    from stlc.pipeline import CompileOptions, Hooks, compile, load_plant, load_spec
    from stlc.pipeline.options import LnsOptions

    t0 = time.perf_counter()
    params, keys = split_sets(tuple(sets))
    plant = load_plant(ROOT / PLANT, keys, undotted=params)
    lowered = load_spec(ROOT / spec, plant, params=params)
    seen: list[tuple[float, float]] = []

    def progress(p: object) -> None:
        inc = getattr(p, "incumbent", None)
        if inc is not None and (not seen or inc < seen[-1][1] - 1e-9):
            seen.append((time.perf_counter() - t0, float(inc)))

    opts = CompileOptions(time_limit_s=limit)  # the tree's default
    if mode != "default":
        opts = CompileOptions(time_limit_s=limit, lns=LnsOptions(enabled=mode == "lns"))
    out = compile(lowered, plant, opts, hooks=Hooks(progress=progress), started_at=t0)
    rec = out.record
    print(json.dumps({"status": rec.status, "cost": rec.objective, "bound": rec.solver.get("bound"),
                      "gap": rec.solver.get("gap"), "trajectory": seen, "wall_in": time.perf_counter() - t0,
                      "detail": rec.solver.get("detail", "")}))


def spawn(tree: Path, spec: str, sets: list[str], limit: float | None, mode: str) -> subprocess.Popen[bytes]:
    args = [sys.executable, __file__, "--one", spec, "--mode", mode,
            "--limit", "none" if limit is None else str(limit), *[f"--set={s}" for s in sets]]
    out = tempfile.TemporaryFile()
    proc = subprocess.Popen(args, stdout=out, stderr=subprocess.DEVNULL, env=dict(os.environ, PYTHONPATH=str(tree)),
                            cwd=ROOT)
    proc.out = out  # type: ignore[attr-defined]
    proc.started = time.perf_counter()  # type: ignore[attr-defined]
    return proc


def reap(proc: subprocess.Popen[bytes]) -> dict[str, object]:
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - proc.started  # type: ignore[attr-defined]
    proc.out.seek(0)  # type: ignore[attr-defined]
    text = proc.out.read().decode()  # type: ignore[attr-defined]
    if os.waitstatus_to_exitcode(status) not in (0, 1) or not text.strip():
        raise SystemExit(f"a run failed ({os.waitstatus_to_exitcode(status)}): {proc.args}")
    res: dict[str, object] = json.loads(text.strip().splitlines()[-1])
    res["wall"] = wall
    res["cpu"] = usage.ru_utime + usage.ru_stime
    res["load"] = os.getloadavg()[0]
    return res


def each(trees: dict[str, Path], spec: str, sets: list[str], limit: float | None) -> dict[str, dict[str, object]]:
    """Every method on one instance, one after the other."""
    out: dict[str, dict[str, object]] = {}
    for name, (tree, mode) in METHODS.items():
        out[name] = reap(spawn(trees[tree], spec, sets, limit, mode))
    return out


def first_within(traj: list[list[float]], target: float) -> float | None:
    for t, c in traj:
        if c <= target + 1e-6:
            return t
    return None


def fmt(x: object, spec: str = "g") -> str:
    return "-" if x is None else format(x, spec)  # type: ignore[arg-type]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--one", metavar="SPEC", help=argparse.SUPPRESS)
    ap.add_argument("--mode", default="default", help=argparse.SUPPRESS)
    ap.add_argument("--limit", default="none", help=argparse.SUPPRESS)
    ap.add_argument("--set", action="append", default=[], help=argparse.SUPPRESS)
    ap.add_argument("--limits", default="30,120", help="time limits in s, comma-separated (default 30,120)")
    ap.add_argument("--only", default=",".join(FAMILY), help="instances, comma-separated")
    ap.add_argument("--best", action="append", default=[], metavar="NAME=COST", help="a best known cost")
    ap.add_argument("--no-easy", action="store_true", help="skip timing paper cases 1 and 2")
    ap.add_argument("--easy-only", action="store_true", help="time paper cases 1 and 2 only")
    ap.add_argument("--repeat", type=int, default=3, help="runs per method of each easy case (default 3)")
    ap.add_argument("--baseline", default=BASELINE, help=f"the old tree's commit (default {BASELINE})")
    a = ap.parse_args()
    if a.one:
        one(a.one, a.set, None if a.limit == "none" else float(a.limit), a.mode)
        return
    trees = {"old": baseline_tree(a.baseline), "new": ROOT}
    for tree in trees.values():
        compile_bytecode(tree)
    print(f"# bench/budget.py, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}; {machine()}; "
          f"old = {a.baseline}")
    best = dict(PROVEN) | {k: float(v) for k, v in (b.split("=", 1) for b in a.best)}
    if not a.no_easy:
        print("\n| easy case | old wall / CPU (s) | new wall / CPU (s) | load during (old / new) | old / new status, cost |")
        print("|---|---|---|---|---|")
        for name, (spec, sets) in EASY.items():
            runs: dict[str, list[dict[str, object]]] = {"old": [], "new": []}
            for _ in range(a.repeat):  # alternating, so that both meet the same load
                for k in runs:
                    runs[k].append(reap(spawn(trees[k], spec, sets, None, "default")))
            med = {k: {q: statistics.median(float(r[q]) for r in v) for q in ("wall", "cpu", "load")}  # type: ignore[arg-type]
                   for k, v in runs.items()}
            o, n = runs["old"][-1], runs["new"][-1]
            print(f"| {name} | {med['old']['wall']:.2f} / {med['old']['cpu']:.2f} | {med['new']['wall']:.2f} / "
                  f"{med['new']['cpu']:.2f} | {med['old']['load']:.1f} / {med['new']['load']:.1f} | "
                  f"{o['status']} {fmt(o['cost'])} / {n['status']} {fmt(n['cost'])} |", flush=True)
        print(f"\n(medians of {a.repeat}, old and new alternating)")
    results: dict[tuple[str, float], dict[str, dict[str, object]]] = {}
    limits = [] if a.easy_only else [float(x) for x in a.limits.split(",")]
    names = a.only.split(",")
    for limit in limits:
        for name in names:
            spec, sets = FAMILY[name]
            results[(name, limit)] = each(trees, spec, sets, limit)
            print(f"  {name} at {limit:g} s: " + ", ".join(f"{k} {r['cost']}" for k, r in results[(name, limit)].items())
                  + f" (load {os.getloadavg()[0]:.1f})", file=sys.stderr, flush=True)
    for name in names:
        costs = [float(r[k]["cost"]) for (n, _), r in results.items() if n == name for k in r
                 if r[k]["cost"] is not None]
        best.setdefault(name, min(costs) if costs else float("nan"))
    print("\n| instance | limit | method | status | cost | bound | gap | within 1 % of best at (s) | wall / CPU (s) | load |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for (name, limit), r in results.items():
        target = best[name] * 1.01
        for k, x in r.items():
            gap = None if x["gap"] is None else f"{100 * float(x['gap']):.1f} %"  # type: ignore[arg-type]
            hit = first_within(x["trajectory"], target)  # type: ignore[arg-type]
            bound = None if x["bound"] is None else round(float(x["bound"]), 1)  # type: ignore[arg-type]
            print(f"| {name} (best {best[name]:g}) | {limit:g} | {k} | {x['status']} | {fmt(x['cost'])} | {fmt(bound)} "
                  f"| {fmt(gap, 's')} | {fmt(hit, '.1f')} | {x['wall']:.1f} / {x['cpu']:.1f} | {x['load']:.1f} |")
    print(f"\nload average at the end: {os.getloadavg()[0]:.1f}; old = {a.baseline}'s default (its LNS worker "
          "beside the exact search), old --no-lns = its plain exact search, new = this tree's default")


if __name__ == "__main__":
    main()
