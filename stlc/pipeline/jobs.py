"""The pipeline's entry points, one per job: compile, auto-margin, verify, monitor, emit.

Each takes typed inputs (`Spec`, `Plant`, a schedule or a trace) and frozen options, runs its
stages in their one order, and returns a frozen outcome. The command line and the Python API
(`import stlc`) both call these, so the two cannot drift; docs/api.md shows them in use.

    compile:     check the plant -> solve (margins | max-robustness, tie-break) -> re-check on
                 the prediction -> explain if infeasible | replay on the asked models
    auto_margin: compile -> replay on the model -> tighten / bisect -> (replay the best)
    verify:      schedule inputs checked against the plant -> replay on each model
    monitor:     the trace checked against the spec's signals -> robustness (stlc.pipeline.monitoring)
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np
import numpy.typing as npt

from stlc.errors import PlantError, ScheduleError
from stlc.logic.formula import CoreSpec, Requirement
from stlc.pipeline.compiler import CompileResult, compile_schedule, no_schedule_record
from stlc.pipeline.inputs import Plant, Spec
from stlc.pipeline.options import EXPLAIN_MIN_S, CompileOptions, Hooks, MarginOptions, Stage
from stlc.pipeline.outcome import (
    CompileOutcome,
    CompileStatus,
    MarginOutcome,
    Timings,
    VerifyOutcome,
    VerifyStatus,
)
from stlc.pipeline.provenance import provenance
from stlc.pipeline.replay import Verification, check_model_choice, make_models, replay, robustness_of, verify_schedule
from stlc.pipeline.scenarios import expand_margins, expand_spec, rename_signals, scenario_names, verify_scenarios
from stlc.plant.scenarios import BASE, product, renamed, scenario_plants
from stlc.schedule import Schedule
from stlc.simulate.base import Model
from stlc.solve import Status

CHECK_TOL = 1e-9  # a robustness this far below its margin is float noise, not a shortfall
DEFAULT_COMPILE = CompileOptions()
DEFAULT_MARGIN = MarginOptions()
NO_HOOKS = Hooks()


def check_compilable(plant: Plant, verify: str | None = None) -> None:
    """PlantError, with the key to look at, when `plant` cannot be compiled (or replayed on
    `verify`); checked before any spec is lowered or any array of the horizon's length built."""
    from stlc.plant.load import check_schedulable

    lp = plant.linear
    check_schedulable(lp, plant.overrides)
    if verify is not None:
        check_model_choice(lp, verify, "--verify")  # before the solve, not after it
        make_models(lp, verify)  # a model that cannot be initialised, too (milliseconds)
    continuous = [(i, u.name) for i, u in enumerate(lp.inputs) if not u.boolean]
    if continuous:
        i, name = continuous[0]
        raise PlantError(f"input {name!r} is continuous (boolean = false); stlc compile schedules Boolean "
                         f"inputs only, so a plant to compile must have only boolean inputs"
                         + (f" ({len(continuous)} continuous: {', '.join(n for _, n in continuous)})"
                            if len(continuous) > 1 else ""),
                         path=lp.path, key=f"input[{i}]")


def emit_milp(spec: Spec, plant: Plant, options: CompileOptions = DEFAULT_COMPILE) -> str:
    """The text dump of the MILP a compile with `options` would solve (`--emit milp`)."""
    from stlc.encode import build_model
    from stlc.milp import dump

    check_compilable(plant)
    options = replace(options, margins=expand_margins(options.margins, scenario_names(plant.linear) or [""]))
    spec, plant = _expanded(spec, plant)
    if not options.force:
        from stlc.encode import check_size, predict_size

        check_size(predict_size(spec.core, plant.linear, margins=_margins(options.margins)), plant.linear)
    enc = build_model(spec.core, plant.linear, margins=_margins(options.margins),
                      maximize_robustness=options.maximize_robustness, cost_cap=options.cost_cap)
    return dump(enc.model)


def compile(spec: Spec, plant: Plant, options: CompileOptions = DEFAULT_COMPILE, *,
            hooks: Hooks = NO_HOOKS, started_at: float | None = None) -> CompileOutcome:
    """The cheapest schedule whose predicted response meets `spec` with `options.margins`
    (or the most robust one), checked by simulation; when there is none, why; with
    `options.verify`, the schedule replayed on those models.

    `options.time_limit_s` bounds everything from `started_at` (a time.perf_counter() value,
    default now) to the answer, the explanation included, but not the replay."""
    t0 = time.perf_counter()
    started = t0 if started_at is None else started_at
    deadline = None if options.time_limit_s is None else started + options.time_limit_s
    check_compilable(plant, options.verify)
    base = plant
    spec, plant = _expanded(spec, plant)  # with scenarios: the spec per scenario on the product plant
    options = replace(options, margins=expand_margins(options.margins, scenario_names(base.linear) or [""]))
    outcome = _compile(spec, plant, options, hooks, started_at=started)
    explain_s = verify_s = 0.0
    if (outcome.status is CompileStatus.INFEASIBLE and options.explain
            and (deadline is None or deadline - time.perf_counter() >= EXPLAIN_MIN_S)):
        hooks.started(Stage.EXPLAIN, options.solver)
        from stlc.pipeline.explain import explain_infeasible  # an infeasible spec only

        t = time.perf_counter()
        explanation = explain_infeasible(spec.core, plant.linear, margins=_margins(options.margins),
                                         solver=options.solver, time_limit_s=options.explain_limit_s,
                                         deadline=deadline)
        explain_s = time.perf_counter() - t
        outcome = replace(outcome, explanation=explanation)
    if outcome.met and options.verify is not None:
        t = time.perf_counter()
        outcome = replace(outcome, verification=_verify(spec, base, outcome.record, options.verify, hooks))
        verify_s = time.perf_counter() - t
    timings = replace(outcome.timings, explain_s=explain_s, verify_s=verify_s, total_s=time.perf_counter() - t0)
    return replace(outcome, timings=timings)


def _expanded(spec: Spec, plant: Plant) -> tuple[Spec, Plant]:
    """Every scenario at once (pipeline/scenarios.py); spec and plant as they are without."""
    if not plant.linear.scenarios:
        return spec, plant
    names = scenario_names(plant.linear)
    return replace(spec, core=expand_spec(spec.core, names)), replace(plant, linear=product(plant.linear))


def _unexpanded(spec: Spec, plant: Plant) -> CoreSpec:
    """The spec as written, from one compiled per scenario (each requirement's base copy)."""
    base = [r for r in spec.core.requirements if r.name.endswith("@" + BASE)]
    if not base:
        return spec.core
    return CoreSpec(tuple(Requirement(r.name[: -len(BASE) - 1], rename_signals(r.formula, _strip), span=r.span)
                          for r in base), spec.core.ts, spec.core.path)


def _strip(signal: str) -> str:
    return signal.rsplit("@", 1)[0]


def _margins(m: float | Mapping[str, float]) -> float | dict[str, float]:
    return m if isinstance(m, (int, float)) else dict(m)


def _compile(spec: Spec, plant: Plant, options: CompileOptions, hooks: Hooks,
             started_at: float | None = None) -> CompileOutcome:
    """One solve (and its tie-break) as an outcome; no explanation, no replay."""
    prov = provenance(spec, plant)
    res: CompileResult = compile_schedule(
        spec.core, plant.linear, solver=options.solver, time_limit_s=options.time_limit_s,
        margins=_margins(options.margins), maximize_robustness=options.maximize_robustness,
        cost_cap=options.cost_cap, progress=hooks.progress, threads=options.threads, symmetry=options.symmetry,
        provenance=prov, tie_break=options.tie_break, started_at=started_at, force=options.force,
        on_build=hooks.on_build, build_progress=hooks.build_progress,
        on_solve=lambda: hooks.started(Stage.SOLVE, options.solver),
        hint=None if options.hint is None else hint_matrix(options.hint, plant.input_names, plant.steps),
        lns=options.lns, split_chain=options.split_chain)
    timings = Timings(build_s=res.build_time_s, solve_s=float(res.solve.time_s))
    if res.schedule is None:
        record = no_schedule_record(res, plant.linear, options.solver, prov)
        status = CompileStatus.INFEASIBLE if res.status is Status.INFEASIBLE else CompileStatus.TIMEOUT
        return CompileOutcome(status, None, record, spec, res.model, timings=timings)
    s = res.schedule
    short = {q: r for q, r in s.robustness.items() if r < s.margins.get(q, 0.0) - CHECK_TOL}
    return CompileOutcome(CompileStatus.of(res.status), s, s, spec, res.model, short, timings=timings)


def hint_matrix(hint: Mapping[str, Sequence[int]], names: Sequence[str], steps: int) -> np.ndarray:
    """A hint by input name as a (inputs, steps) 0/1 matrix in the plant's order: an input the
    hint does not name is off, and so is every step past the end of its row."""
    b = np.zeros((len(names), steps), dtype=int)
    for i, n in enumerate(names):
        row = [1 if float(x) > 0.5 else 0 for x in hint.get(n, ())][:steps]
        b[i, :len(row)] = row
    return b


def _verify(spec: Spec, plant: Plant, schedule: Schedule, which: str, hooks: Hooks) -> Verification:
    inputs = schedule.matrix(plant.input_names)
    if plant.linear.scenarios:
        return verify_scenarios(_unexpanded(spec, plant), plant.linear, inputs, lambda p: make_models(p, which),
                                on_model=lambda name: hooks.started(Stage.VERIFY, name))
    return verify_schedule(spec.core, plant.linear, inputs, make_models(plant.linear, which),
                           on_model=lambda name: hooks.started(Stage.VERIFY, name))


def auto_margin(spec: Spec, plant: Plant, options: MarginOptions = DEFAULT_MARGIN, *,
                hooks: Hooks = NO_HOOKS) -> MarginOutcome:
    """The smallest per-requirement margins whose schedule meets `spec` on `options.model`
    (docs/verify.md): each iteration a compile and a replay, reported to `hooks.step`."""
    t0 = time.perf_counter()
    check_compilable(plant, options.model)
    hooks.started(Stage.SEARCH, options.model)
    each = replace(options.compile, time_limit_s=options.time_limit_s, verify=None, explain=False)
    # with scenarios, a margin per requirement and scenario (R@s), each judged on its scenario's model
    runs = [(name, p, make_models(p, options.model)[0]) for name, p in scenario_plants(plant.linear)] or \
        [("", plant.linear, make_models(plant.linear, options.model)[0])]
    base, (spec, plant) = (spec, plant), _expanded(spec, plant)
    inner = Hooks(progress=hooks.progress)

    def compile_fn(margins: dict[str, float]) -> tuple[CompileOutcome | None, float | None, str]:
        out = _compile(spec, plant, replace(each, margins=margins), inner)
        if out.schedule is None or out.status is CompileStatus.INFEASIBLE:
            return None, None, out.status.value
        return out, out.schedule.objective, out.status.value

    def verify_fn(out: CompileOutcome) -> dict[str, float]:
        assert out.schedule is not None
        b = out.schedule.matrix(plant.input_names)
        return {renamed(q, name) if name else q: v for name, p, model in runs
                for q, v in robustness_of(replay(base[0].core, p, b, model)).items()}

    from stlc.pipeline.margin import search_margin  # --auto-margin only

    found = search_margin(spec.requirements, compile_fn, verify_fn, tol=options.tol, max_iter=options.max_iter,
                          on_step=hooks.step)
    best = found.best
    verify_s = 0.0
    if best is not None and options.compile.verify is not None:
        t = time.perf_counter()
        best = replace(best, verification=_verify(*base, best.record, options.compile.verify, hooks))
        verify_s = time.perf_counter() - t
    return MarginOutcome(found.status, found.margins, best, found.base, found.steps, found.reason, options.model,
                         Timings(verify_s=verify_s, total_s=time.perf_counter() - t0))


def default_models(plant: Plant) -> str:
    """The models `stlc verify` replays on when none is named: both for a microgrid, else the AFR."""
    return "both" if plant.linear.kind == "microgrid" else "afr"


def schedule_inputs(plant: Plant, schedule: Schedule, path: str = "schedule") -> npt.NDArray[np.float64]:
    """A schedule's (m, T) inputs in the plant's order; ScheduleError when it was not made
    for this plant (other inputs, another horizon or step)."""
    names = plant.input_names
    missing = [n for n in names if n not in schedule.inputs]
    extra = [n for n in schedule.inputs if n not in names]
    if missing or extra:
        raise ScheduleError(f"{path}: inputs: error: the schedule's inputs {sorted(schedule.inputs)} do not match "
                            f"the plant's {names}")
    rows = [schedule.inputs[n] for n in names]
    lp = plant.linear
    if any(len(r) != lp.steps for r in rows):
        raise ScheduleError(f"{path}: inputs: error: expected {lp.steps} steps per input (the plant's horizon "
                            f"{lp.horizon:g} s at ts {lp.ts:g} s), got {sorted({len(r) for r in rows})}")
    if abs(schedule.ts - lp.ts) > 1e-12:
        raise ScheduleError(f"{path}: ts: error: the schedule has ts {schedule.ts:g} s, the plant {lp.ts:g} s")
    if abs(schedule.horizon - lp.horizon) > 1e-9 * max(1.0, lp.horizon):
        # The steps fit, the recorded horizon does not: the file was edited, or made for another plant.
        raise ScheduleError(f"{path}: horizon: error: the schedule records a horizon of {schedule.horizon:g} s, the "
                            f"plant {plant.path} has {lp.horizon:g} s ({lp.steps} steps of {lp.ts:g} s, as the "
                            "schedule's inputs have): one of the two is not what the schedule was compiled for")
    return np.array(rows, dtype=float)


def verify(spec: Spec, plant: Plant, schedule: Schedule | npt.ArrayLike, models: str | Sequence[Model] | None = None,
           *, hooks: Hooks = NO_HOOKS) -> VerifyOutcome:
    """Replay a schedule (a `Schedule`, or an (m, T) 0/1 array in the plant's input order) on
    `models` ("afr", "nonlinear", "both", or `stlc.simulate` models; default as `stlc verify`)
    and judge every requirement on each."""
    t0 = time.perf_counter()
    inputs = schedule_inputs(plant, schedule) if isinstance(schedule, Schedule) else np.asarray(schedule, dtype=float)
    which = default_models(plant) if models is None else models
    if plant.linear.scenarios:
        make = (lambda p: make_models(p, which)) if isinstance(which, str) else (lambda p: list(which))
        ver = verify_scenarios(spec.core, plant.linear, inputs, make,
                               on_model=lambda name: hooks.started(Stage.VERIFY, name))
        status = VerifyStatus.HOLDS if ver.holds else VerifyStatus.FAILS
        return VerifyOutcome(status, ver, Timings(verify_s=time.perf_counter() - t0, total_s=time.perf_counter() - t0))
    runs = make_models(plant.linear, which) if isinstance(which, str) else list(which)
    ver = verify_schedule(spec.core, plant.linear, inputs, runs, on_model=lambda name: hooks.started(Stage.VERIFY, name))
    status = VerifyStatus.HOLDS if ver.holds else VerifyStatus.FAILS
    return VerifyOutcome(status, ver, Timings(verify_s=time.perf_counter() - t0, total_s=time.perf_counter() - t0))


