"""A `when`'s unsupported trigger, bound before solving (docs/compiler.md, "Event triggers").

The rows of a trigger are the encoder's (`StlEncoder._imply_when`, encode/stl/when.py); here the
trigger of `when unsupported` (and the fallback of the default mode) is read off the plant's
free response and written into each When as ``ref``, so that the compiler and the monitor
see one trigger.
"""

from __future__ import annotations

from collections.abc import Callable

from stlc.encode.affine import PlantAffine
from stlc.encode.analysis import RobustnessBounds, free_reference
from stlc.logic.formula import CoreSpec, Formula, Requirement, When
from stlc.logic.span import judged_end
from stlc.logic.transform import fold_bottom_up, map_bottom_up
from stlc.plant.model import LinearPlant


def bind_free(spec: CoreSpec, plant: LinearPlant | PlantAffine) -> CoreSpec:
    """spec with every `when` bound to its condition on the plant's unsupported trajectory
    (``When.ref``), so that the monitor reads the same triggers the compiler fixed."""
    if not any(_has_when(r.formula) for r in spec.requirements):
        return spec
    linear = plant.plant if isinstance(plant, PlantAffine) else plant
    ends = {r.name: judged_end(r.formula, linear.steps) for r in spec.requirements}
    span = max(ends.values(), default=linear.steps)
    affine = plant if isinstance(plant, PlantAffine) and plant.E >= span else PlantAffine(linear, span=span)
    reqs = []
    for r in spec.requirements:  # each over its own judged span, as the monitor reads it
        reqs.append(Requirement(r.name, rebind(r.formula, _binder(RobustnessBounds(affine, end=ends[r.name]))),
                                span=r.span))
    return CoreSpec(tuple(reqs), spec.ts, spec.path)


def _binder(bounds: RobustnessBounds) -> Callable[[When], tuple[bool, ...]]:
    free = bounds.free_twin()

    def bind(w: When) -> tuple[bool, ...]:
        return free_reference(free, w)

    return bind


def rebind(phi: Formula, ref_of: Callable[[When], tuple[bool, ...] | None]) -> Formula:
    """phi with each When's ``ref`` replaced by ref_of(it) (children first, shared nodes once)."""
    def bound(f: Formula) -> Formula:
        if not isinstance(f, When):
            return f
        return When(f.cond, f.body, f.supported, f.vacuous, ref_of(When(f.cond, f.body, f.supported, f.vacuous)),
                    span=f.span)

    return map_bottom_up(phi, bound)


def _has_when(phi: Formula) -> bool:
    return fold_bottom_up(phi, lambda f, inner: isinstance(f, When) or any(inner))
