"""Why a spec cannot be met: a minimal clashing set of requirements, and when they clash.

Deletion filtering over requirements: drop each requirement in turn and keep it out if the
rest is still infeasible; what remains is infeasible and every proper subset is feasible
(up to feasibility checks that hit their time limit, which keep the requirement). Then,
for each remaining requirement of the form `always phi`, the smallest window of steps
[first, last] of phi that still clashes with the others: the earliest `last` by bisection
(more steps only add rows, so infeasibility is monotone), then the latest `first`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from stlc.encode import build_model
from stlc.encode.affine import PlantAffine
from stlc.encode.analysis import future_window
from stlc.logic.formula import Always, CoreSpec
from stlc.plant.model import LinearPlant
from stlc.solve import Status, backend
from stlc.source import Diagnostic, Severity, Source


@dataclass
class Explanation:
    requirements: list[str]  # a minimal infeasible subset
    windows: dict[str, tuple[int, int]] = field(default_factory=dict)  # requirement -> (first, last) step
    checks: int = 0  # feasibility problems solved
    undecided: list[str] = field(default_factory=list)  # kept because a check timed out
    margins: dict[str, float] = field(default_factory=dict)  # the nonzero margins the clash was found with
    holds_without_margins: bool | None = None  # the same requirements, margins 0: feasible? (None: not checked)

    def diagnostics(self, spec: CoreSpec, ts: float) -> list[Diagnostic]:
        out = []
        others = self.requirements
        for name in self.requirements:
            req = spec.requirement(name)
            rest = [o for o in others if o != name]
            msg = f"requirement '{name}' cannot hold" + (f" together with {', '.join(repr(o) for o in rest)}" if rest else " on this plant")
            notes = []
            if name in self.windows:
                a, b = self.windows[name]
                notes.append(f"it clashes at step {a} (t = {a * ts:g} s)" if a == b else
                             f"it clashes at steps {a}..{b} (t = {a * ts:g} .. {b * ts:g} s)")
            if self.margins.get(name):
                notes.append(f"with margin {self.margins[name]:g} (robustness >= {self.margins[name]:g}, from --margin)")
            if name in self.undecided:
                notes.append("a feasibility check without it hit the time limit, so it may not be needed")
            kw = {"span": req.span} if req.span is not None else {}
            out.append(Diagnostic(Severity.ERROR, "infeasible", msg, path=spec.path, notes=tuple(notes), **kw))
        if out and self.holds_without_margins:
            last = out[-1]
            out[-1] = Diagnostic(last.severity, last.code, last.message, last.span, last.path, last.label,
                                 (*last.notes, "with every margin 0 these requirements can hold: the margins make "
                                  "the spec infeasible; try a smaller --margin"))
        return out

    def render(self, spec: CoreSpec, ts: float) -> str:
        source = None
        try:
            with open(spec.path, encoding="utf-8") as fh:
                source = Source(fh.read(), spec.path)
        except OSError:
            pass
        return "\n".join(d.render(source) for d in self.diagnostics(spec, ts))


def explain_infeasible(spec: CoreSpec, plant: LinearPlant, *, margins: dict[str, float] | float = 0.0,
                       solver: str = "highs", time_limit_s: float = 10.0) -> Explanation:
    affine = PlantAffine(plant)
    be = backend(solver)
    checks = 0

    def infeasible(only: set[str], steps: dict[str, set[int]] | None = None) -> bool | None:
        nonlocal checks
        checks += 1
        enc = build_model(spec, plant, margins=margins, only=only, steps=steps, feasibility=True, symmetry=False, affine=affine)
        res = be.solve(enc.model, time_limit_s=time_limit_s, threads=2, progress=None)
        if res.status is Status.INFEASIBLE:
            return True
        if res.values is not None:
            return False
        return None

    keep = [r.name for r in spec.requirements]
    undecided: list[str] = []
    for name in list(keep):
        trial = set(keep) - {name}
        verdict = infeasible(trial) if trial else False
        if verdict is True:
            keep.remove(name)
        elif verdict is None:
            undecided.append(name)
    windows: dict[str, tuple[int, int]] = {}
    for name in keep:
        phi = spec.requirement(name).formula
        if not isinstance(phi, Always):
            continue
        win = list(future_window(0, phi.lo, phi.hi, affine.T))
        if not win:
            continue

        def clash(first: int, last: int) -> bool:
            steps = {name: set(win[first : last + 1])}
            return infeasible(set(keep), steps) is True

        if not clash(0, len(win) - 1):
            continue
        lo, hi = 0, len(win) - 1  # smallest `last` with clash(0, last)
        while lo < hi:
            mid = (lo + hi) // 2
            if clash(0, mid):
                hi = mid
            else:
                lo = mid + 1
        last = lo
        lo, hi = 0, last  # largest `first` with clash(first, last)
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if clash(mid, last):
                lo = mid
            else:
                hi = mid - 1
        windows[name] = (win[lo], win[last])
    given = margins if isinstance(margins, dict) else {r.name: float(margins) for r in spec.requirements}
    used = {k: v for k, v in given.items() if v and k in keep}
    without = None
    if used:  # is it the margins, or the requirements themselves?
        enc = build_model(spec, plant, margins=0.0, only=set(keep), feasibility=True, symmetry=False, affine=affine)
        res = be.solve(enc.model, time_limit_s=time_limit_s, threads=2, progress=None)
        checks += 1
        without = True if res.values is not None else (False if res.status is Status.INFEASIBLE else None)
    return Explanation(keep, windows, checks, undecided, used, without)
