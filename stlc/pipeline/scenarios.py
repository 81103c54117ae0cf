"""Scenarios (plant/scenarios.py): one schedule for every contingency a plant lists.

The spec is copied once per scenario, each requirement `R` as `R@s` over scenario s's signals
(`df@s`), and compiled on the product plant, whose response is every scenario's side by side:
the MILP has one set of binaries and one affine response per scenario, and the compiler's
re-check, the robustness table, the JSON outcome and the infeasibility explanation name each
requirement with its scenario. A requirement's margin applies to each of its copies.
`stlc verify` replays the schedule on each scenario's own models (the nonlinear one included).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping

from stlc.logic.formula import CoreSpec, Formula, Pred, Requirement, When
from stlc.logic.transform import map_bottom_up
from stlc.pipeline.replay import ModelVerdict, Verification, replay
from stlc.pipeline.replay import _mismatches as mismatches
from stlc.plant.model import LinearPlant
from stlc.plant.scenarios import BASE, renamed, scenario_plants
from stlc.simulate.base import Model


def scenario_names(plant: LinearPlant) -> list[str]:
    return [name for name, _ in scenario_plants(plant)]


def expand_spec(spec: CoreSpec, names: list[str]) -> CoreSpec:
    """Every requirement once per scenario, over that scenario's signals."""
    reqs = tuple(Requirement(renamed(r.name, s), rename_signals(r.formula, functools.partial(_renamed_in, s)),
                             span=r.span)
                 for r in spec.requirements for s in names)
    return CoreSpec(reqs, spec.ts, spec.path)


def _renamed_in(scenario: str, signal: str) -> str:
    return renamed(signal, scenario)


def expand_margins(margins: float | Mapping[str, float], names: list[str]) -> float | dict[str, float]:
    """A requirement's margin for each of its copies (names [""]: no scenarios, unchanged)."""
    if isinstance(margins, (int, float)) or names == [""]:
        return margins if isinstance(margins, (int, float)) else dict(margins)
    return {renamed(q, s): float(v) for q, v in margins.items() for s in names}


def rename_signals(phi: Formula, new: Callable[[str], str]) -> Formula:
    """phi with every signal renamed (a `when`'s bound trajectory dropped: it is another plant's)."""
    def renamed_node(f: Formula) -> Formula:
        if isinstance(f, Pred):
            return Pred(tuple((new(s), c) for s, c in f.terms), f.const, f.lags, span=f.span)
        if isinstance(f, When):
            return When(f.cond, f.body, f.supported, f.vacuous, None, span=f.span)
        return f

    return map_bottom_up(phi, renamed_node)


def scenario_models(plant: LinearPlant, make: Callable[[LinearPlant], list[Model]]) -> list[tuple[str, LinearPlant, Model]]:
    """(scenario, its plant, a model of it) for every scenario and model kind."""
    return [(name, p, model) for name, p in scenario_plants(plant) for model in make(p)]


def verify_scenarios(spec: CoreSpec, plant: LinearPlant, inputs: object, make: Callable[[LinearPlant], list[Model]], *,
                     on_model: Callable[[str], None] | None = None) -> Verification:
    """`verify_schedule` on every scenario's own models; verdicts keyed `model@scenario`."""
    import numpy as np  # noqa: PLC0415

    b = np.asarray(inputs, dtype=float)
    verdicts: dict[str, ModelVerdict] = {}
    first: list[ModelVerdict] = []  # the first scenario's runs: models compared on one contingency
    for name, p, model in scenario_models(plant, make):
        key = renamed(model.name, name)
        if on_model is not None:
            on_model(key)
        verdicts[key] = replay(spec, p, b, model)
        if name == BASE:
            first.append(verdicts[key])
    return Verification(verdicts, tuple(mismatches(first[:2])))
