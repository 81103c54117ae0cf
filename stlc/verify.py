"""Replay a schedule on plant models and judge every requirement on every trajectory.

The compiler promises that the AFR prediction meets the spec; `verify` checks that promise
on the models a user names (the AFR itself, the nonlinear microgrid, or a model of their own
behind `stlc.simulate.base.Model`) and measures how far the models disagree.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from stlc.errors import PlantError
from stlc.logic import CoreSpec
from stlc.monitor import MonitorResult, evaluate
from stlc.plant.model import LinearPlant
from stlc.simulate.base import Model, SimResult


@dataclass(frozen=True)
class ModelVerdict:
    """One model's trajectory and the monitor's verdict on it."""

    sim: SimResult
    monitor: MonitorResult

    @property
    def satisfied(self) -> bool:
        return self.monitor.satisfied

    @property
    def worst(self) -> float:
        return min(r.robustness for r in self.monitor.requirements.values())


@dataclass(frozen=True)
class Mismatch:
    """Largest absolute difference of one signal between two models."""

    signal: str
    models: tuple[str, str]
    max_abs: float  # over the fine grid, from the disturbance to the end
    at_time: float
    max_abs_samples: float  # over the schedule's samples only (what the monitor sees)


@dataclass(frozen=True)
class Verification:
    verdicts: dict[str, ModelVerdict]  # model name -> verdict, in the order they were run
    mismatches: tuple[Mismatch, ...]

    def satisfied(self, model: str) -> bool:
        return self.verdicts[model].satisfied


def verify_schedule(
    spec: CoreSpec,
    plant: LinearPlant,
    inputs: np.ndarray,
    models: Sequence[Model],
    *,
    on_model: Callable[[str], None] | None = None,
) -> Verification:
    """Simulate `inputs` (m, T) on each model and monitor `spec` on its schedule samples."""
    verdicts: dict[str, ModelVerdict] = {}
    for model in models:
        if on_model is not None:
            on_model(model.name)
        sim = model.run(np.asarray(inputs, dtype=float), ts=plant.ts, trigger=plant.trigger_threshold)
        monitor = evaluate(spec, sim.samples, ts=plant.ts, t0=sim.t_trigger)
        verdicts[model.name] = ModelVerdict(sim, monitor)
    return Verification(verdicts, tuple(_mismatches(list(verdicts.values()))))


def _mismatches(verdicts: list[ModelVerdict]) -> list[Mismatch]:
    if len(verdicts) < 2:
        return []
    a, b = verdicts[0].sim, verdicts[1].sim
    out = []
    for name in a.signals:
        if name not in b.signals:
            continue
        # Compare on the first model's fine grid, inside the span both models cover.
        t_end = min(a.t[-1], b.t[-1])
        mask = a.t <= t_end + 1e-12
        diff = np.abs(a.signals[name][mask] - np.interp(a.t[mask], b.t, b.signals[name]))
        i = int(np.argmax(diff)) if diff.size else 0
        # At the first model's sample times: with a trigger, the models may fire at different times.
        at_samples = float(np.max(np.abs(a.samples[name] - np.interp(a.sample_times, b.t, b.signals[name]))))
        out.append(Mismatch(name, (a.model, b.model), float(diff[i]) if diff.size else 0.0,
                            float(a.t[mask][i]) if diff.size else 0.0, at_samples))
    return out


def make_models(plant: LinearPlant, which: str) -> list[Model]:
    """The models `--model afr|nonlinear|both` names, AFR first."""
    from stlc.simulate import make_model

    check_model_choice(plant, which)
    kinds = ["afr", "nonlinear"] if which == "both" else [which]
    return [make_model(kind, plant) for kind in kinds]


def check_model_choice(plant: LinearPlant, which: str, option: str = "--model") -> None:
    """PlantError, with what to do instead, when `--model which` cannot run on this plant."""
    if which in ("nonlinear", "both") and plant.kind != "microgrid":
        # Checked here so the message can say what to do (the builder only says what is wrong).
        raise PlantError(f'{option} {which}: the nonlinear model needs a kind = "microgrid" plant, got '
                         f'{plant.kind!r}; use afr (the plant\'s own linear model)',
                         path=plant.path, key="kind")
    watched = plant.trigger_signal or "df"
    if which in ("nonlinear", "both") and plant.trigger_threshold is not None and watched != "df":
        # The nonlinear model's trigger event is on |df|: on another signal the two models'
        # schedules would start at different instants, and the replay would not be the schedule.
        raise PlantError(f"{option} {which}: the nonlinear model triggers on |df| only, and this plant's trigger "
                         f"watches {watched!r}; use signal = \"df\", or verify on afr",
                         path=plant.path, key="trigger.signal")
