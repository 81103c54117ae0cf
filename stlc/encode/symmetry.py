"""Exact symmetry among identical WTGs: when may we order their schedules?

Swapping two inputs i <-> j (and every signal they own, `wtgI.x` <-> `wtgJ.x`) is a symmetry
of the MILP when (1) the plant's responses are invariant under the swap: every signal's
free response and its impulse response to each input map onto the swapped signal's, and
(2) the spec is invariant: the set of (margin, conjunct) pairs of all requirements, after
renaming signals and putting And/Or in a canonical order, is the same. Costs are per input
and equal (one effort and one start-up weight), so a swapped schedule is feasible with the
same cost. Then every feasible schedule has a swapped copy in which the inputs of a group are
sorted by effort (sum_k b_i(k) nonincreasing along the group), which is all we add: at
least one optimal schedule survives, so the optimum is unchanged.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from stlc.encode.affine import PlantAffine
from stlc.logic.formula import (
    Always,
    And,
    CoreSpec,
    Formula,
    Input,
    Or,
    Pattern,
    Pred,
    Requirement,
    inputs_of,
)
from stlc.logic.transform import map_bottom_up
from stlc.plant.model import LinearPlant


def canonical(phi: Formula, rename: dict[str, str]) -> Formula:
    """phi with signals renamed, And/Or flattened, deduplicated and sorted by text."""
    def node(f: Formula) -> Formula:
        match f:
            case Pred(const=const):
                shifted = sorted((rename.get(s, s), c, d) for s, c, d in f.shifted_terms)
                return Pred(tuple((s, c) for s, c, _ in shifted), const, tuple(d for _, _, d in shifted))
            case Input(name, lag, value):
                return Input(rename.get(name, name), lag, value)
            case Pattern(kind, name, n):
                return Pattern(kind, rename.get(name, name), n)
            case And(args) | Or(args):  # the children are canonical already
                cls = type(f)
                flat = [c for a in args for c in (a.args if isinstance(a, cls) else (a,))]
                uniq = sorted(set(flat), key=repr)
                return uniq[0] if len(uniq) == 1 else cls(tuple(uniq))
        return f

    return map_bottom_up(phi, node)


def _conjuncts(phi: Formula) -> list[Formula]:
    """Top-level conjuncts; Always over an And is split (min distributes over min)."""
    if isinstance(phi, And):
        return [c for a in phi.args for c in _conjuncts(a)]
    if isinstance(phi, Always) and isinstance(phi.arg, And):
        return [c for a in phi.arg.args for c in _conjuncts(Always(phi.lo, phi.hi, a))]
    return [phi]


def spec_signature(spec: CoreSpec, margins: dict[str, float], rename: dict[str, str]) -> frozenset[tuple[float, Formula]]:
    return frozenset(
        (margins.get(req.name, 0.0), canonical(c, rename))
        for req in spec.requirements
        for c in _conjuncts(req.formula)
    )


def swap_renaming(affine: PlantAffine, i: int, j: int) -> dict[str, str]:
    plant = affine.plant
    oi, oj = plant.inputs[i].owner, plant.inputs[j].owner
    if not oi or not oj or oi == oj:
        return {}
    rename = {}
    for name in [*plant.signals, *(u.name for u in plant.inputs)]:  # the inputs: `wtg1.on` in a spec
        owner, dot, rest = name.partition(".")
        if dot and owner == oi:
            rename[name] = f"{oj}.{rest}"
        elif dot and owner == oj:
            rename[name] = f"{oi}.{rest}"
    return rename


def plant_swap_exact(affine: PlantAffine, i: int, j: int, rename: dict[str, str], rtol: float = 1e-12) -> bool:
    plant = affine.plant
    if plant.inputs[i].magnitude != plant.inputs[j].magnitude:
        return False
    perm = list(range(affine.m))
    perm[i], perm[j] = j, i
    for name in plant.signals:
        other = rename.get(name, name)
        if other not in plant.signals:
            return False
        a = affine.rows(Pred(((name, 1.0),), 0.0))
        b = affine.rows(Pred(((other, 1.0),), 0.0))
        scale = max(1.0, float(np.max(np.abs(a.h))), float(np.max(np.abs(a.free))))
        if not np.allclose(a.free, b.free, rtol=0, atol=rtol * scale):
            return False
        if not np.allclose(a.h, b.h[:, perm], rtol=0, atol=rtol * scale):
            return False
    return True


def exact_groups(spec: CoreSpec, affine: PlantAffine, margins: dict[str, float]) -> list[tuple[int, ...]]:
    """Maximal runs of plant.identical_groups whose adjacent swaps are exact symmetries."""
    base = spec_signature(spec, margins, {})
    out = []
    for group in affine.plant.identical_groups:
        run: list[int] = [group[0]] if group else []
        for a, b in zip(group, group[1:]):
            rename = swap_renaming(affine, a, b)
            ok = bool(rename) and plant_swap_exact(affine, a, b, rename) and spec_signature(spec, margins, rename) == base
            if ok:
                run.append(b)
            else:
                if len(run) > 1:
                    out.append(tuple(run))
                run = [b]
        if len(run) > 1:
            out.append(tuple(run))
    return out


def aggregate_groups(affine: PlantAffine, preds: Iterable[Pred], rtol: float = 1e-12) -> list[tuple[int, ...]]:
    """Groups whose inputs enter every emitted predicate row with the same coefficients.

    Then every row sees the group only through n(j) = sum_i b_i(j), and the "layered"
    schedule b_1(j) = [n(j) >= 1], b_2(j) = [n(j) >= 2], ... has the same n, the same effort
    and the fewest start-ups of all schedules with that n (sum_i max(0, db_i) >=
    max(0, sum_i db_i), with equality for layers). So b_1 >= b_2 >= ... pointwise keeps an
    optimal schedule: exact, and far stronger than an effort order.
    """
    preds = list(preds)
    out = []
    for group in affine.plant.identical_groups:
        if len(group) < 2 or len({affine.plant.inputs[i].magnitude for i in group}) != 1:
            continue
        ok = True
        for p in preds:
            h = affine.rows(p).h
            scale = max(float(abs(h).max()), 1e-300)
            ref = h[:, group[0]]
            if any(not np.allclose(h[:, i], ref, rtol=0, atol=rtol * scale) for i in group[1:]):
                ok = False
                break
        if ok:
            out.append(tuple(group))
    return out


def without_named(groups: list[tuple[int, ...]], plant: LinearPlant, reqs: Sequence[Requirement]) -> list[tuple[int, ...]]:
    """Counted groups less the inputs a requirement names as Booleans (`wtg1.on`, a pattern):
    those need their own binaries, and the unit is no longer interchangeable with the others."""
    named = set().union(*(inputs_of(r.formula) for r in reqs)) if reqs else set()
    out = []
    for g in groups:
        rest = tuple(i for i in g if plant.inputs[i].name not in named)
        if len(rest) > 1:
            out.append(rest)
    return out
