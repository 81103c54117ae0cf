"""One point of a sweep: (spec source, base plant, point) -> a results row. The one adapter.

This is the only module of `stlc.sweep` that knows how a point is compiled and verified: it
calls what `stlc compile [--verify MODEL] [--auto-margin]` calls, with the point's values as
`--set` overrides, so a row equals a direct compile/verify of that point. `evaluate_point` is
a pure function of its task (texts, not paths: a worker on another machine has no files), and
never raises for a point: whatever goes wrong is the row's status and message.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

from stlc.errors import PlantError, SpecError, StlcError
from stlc.sweep.file import Options, SweepError, SweepFile, Value, point_key

STATUS_ERROR = "error"  # the point raised: its message says what
STATUS_NO_MARGIN = "no_margin"  # auto-margin: a schedule, but no margin made the verifying model pass


@dataclass(frozen=True)
class Base:
    """What every point of a sweep shares (sent to each worker once, not with every point)."""

    fixed: tuple[tuple[str, Value], ...]  # the sweep's [set] table
    spec_text: str
    spec_path: str
    plant_text: str
    plant_path: str
    options: Options

    @classmethod
    def of(cls, sweep: SweepFile) -> Base:
        return cls(sweep.fixed, sweep.spec_text, sweep.spec_path, sweep.plant_text, sweep.plant_path, sweep.options)


@dataclass(frozen=True)
class PointTask:
    base: Base
    key: str
    point: tuple[tuple[str, Value], ...]  # axis key -> value, in axis order

    @property
    def options(self) -> Options:
        return self.base.options


def tasks(sweep: SweepFile) -> list[PointTask]:
    base, h = Base.of(sweep), sweep.base_hash
    return [PointTask(base, point_key(h, p), p) for p in sweep.points()]


def set_text(v: Value) -> str:
    """A value as it would be typed after `--set KEY=` (a TOML literal)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return v
    return repr(v)


def overrides(fixed: tuple[tuple[str, Value], ...], point: tuple[tuple[str, Value], ...]) -> tuple[dict[str, str], dict[str, str]]:
    """(spec params, plant keys) as `stlc compile --set` would pass them, the point's after [set]'s."""
    params: dict[str, str] = {}
    keys: dict[str, str] = {}
    for k, v in (*fixed, *point):
        (keys if "." in k else params)[k] = set_text(v)
    return params, keys


# -- the compile path: the pipeline's entry points, on the point's typed inputs ---------------------

def _plant(task: PointTask, keys: Mapping[str, str]) -> Any:
    from stlc.pipeline import Plant
    from stlc.plant.load import check_schedulable, loads_plant

    lp = loads_plant(task.base.plant_text, path=task.base.plant_path, overrides=keys)
    check_schedulable(lp, keys)
    if task.options.verify != "none":
        from stlc.pipeline.replay import check_model_choice

        check_model_choice(lp, task.options.verify, "verify")
    continuous = [u.name for u in lp.inputs if not u.boolean]
    if continuous:
        raise PlantError(f"input {continuous[0]!r} is continuous (boolean = false); a sweep compiles Boolean inputs "
                         "only", path=lp.path, key="input")
    return Plant(lp, dict(keys))


def _spec(task: PointTask, plant: Any, params: Mapping[str, str]) -> Any:
    from stlc.pipeline import SpecSource, load_spec

    # the text, not the path: a worker on another machine has no files
    return load_spec(SpecSource.of_text(task.base.spec_text, task.base.spec_path), plant, params=params)


def _compile(task: PointTask, spec: Any, plant: Any, params: dict[str, str], keys: dict[str, str]) -> tuple[Any, Any]:
    """(the compile outcome whose schedule the row holds, the margin search or None)."""
    from stlc import pipeline

    opts = task.options
    options = pipeline.CompileOptions(solver=opts.solver, time_limit_s=opts.time_limit_s, threads=opts.threads,
                                      explain=False)
    if opts.auto_margin:
        search = pipeline.auto_margin(spec, plant, pipeline.MarginOptions(model=opts.verify, tol=opts.margin_tol,
                                                                          compile=options))
        return (search.best if search.best is not None else search.base), search
    return pipeline.compile(spec, plant, replace(options, margins=opts.margin)), None


def _verify(task: PointTask, spec: Any, plant: Any, schedule: Any, params: dict[str, str]) -> dict[str, dict[str, float]]:
    """Each verifying model's robustness per requirement (the schedule replayed, as `stlc verify`,
    with `--set` of the options' verify_params when there are some)."""
    if task.options.verify == "none":
        return {}
    from stlc import pipeline

    if task.options.verify_params:
        spec = _spec(task, plant, {**params, **{k: set_text(v) for k, v in task.options.verify_params}})
    ver = pipeline.verify(spec, plant, schedule, task.options.verify).verification
    return {name: {q: float(r.robustness) for q, r in v.monitor.requirements.items()} for name, v in ver.verdicts.items()}


def _schedule_json(task: PointTask, schedule: Any) -> str:
    """The schedule.json `stlc compile -o` would write for this point (absolute paths: any folder)."""
    from stlc.schedule import to_json

    s = replace(schedule, spec={**schedule.spec, "abspath": os.path.abspath(task.base.spec_path)},
                plant={**schedule.plant, "abspath": os.path.abspath(task.base.plant_path)})
    return to_json(s)


# -- the row ---------------------------------------------------------------------------------------

def evaluate(base: Base, key: str, point: tuple[tuple[str, Value], ...]) -> dict[str, Any]:
    """`evaluate_point` with the shared part apart (what a Dask task calls)."""
    return evaluate_point(PointTask(base, key, point))


def evaluate_point(task: PointTask) -> dict[str, Any]:
    """The results row of one point; a point that fails is a row with status "error" and the message."""
    row: dict[str, Any] = {"key": task.key, **dict(task.point), "worker": f"{socket.gethostname()}:{os.getpid()}"}
    t0 = time.perf_counter()
    try:
        row.update(_run(task))
    except StlcError as exc:
        row.update(status=STATUS_ERROR, message=str(exc))
    except Exception as exc:  # a bug at one point must not end the study; the row says what
        tail = "".join(traceback.format_exception(exc)[-3:]).strip()
        row.update(status=STATUS_ERROR, message=f"{type(exc).__name__}: {exc}\n{tail}")
    row["total_s"] = time.perf_counter() - t0
    row["finished_at"] = time.time()
    return row


def _run(task: PointTask) -> dict[str, Any]:
    params, keys = overrides(task.base.fixed, task.point)
    row: dict[str, Any] = {}
    t = time.perf_counter()
    plant = _plant(task, keys)
    row["load_s"] = time.perf_counter() - t  # the plant file, the SMA reduction where a WTG has DFIG data
    t = time.perf_counter()
    core = _spec(task, plant, params)
    row["spec_s"] = time.perf_counter() - t
    t = time.perf_counter()
    res, search = _compile(task, core, plant, params, keys)
    margin_s = time.perf_counter() - t
    if res is not None:  # the schedule's own compile (with auto-margin: the last, passing one)
        row.update(build_s=res.timings.build_s, solve_s=res.timings.solve_s, gap=res.record.solver.get("gap"),
                   bound=res.record.solver.get("bound"))
    if search is not None:
        row.update(margin_s=margin_s, margin_found=search.found, margin_iterations=len(search.steps),
                   margin_added_cost=search.added_cost,
                   **{f"margin.{q}": float(m) for q, m in search.margins.items()})
        if not search.found:  # as `stlc compile --auto-margin`: no passing margin, no schedule
            row.update(status="infeasible" if res is None else STATUS_NO_MARGIN, message=search.reason)
            return row
    if res.schedule is None:
        row.update(status=res.status.value, message="no schedule: the spec cannot be met at this point"
                   if res.status.value == "infeasible" else "no schedule found within the time limit")
        return row
    s = res.schedule
    row.update(status=s.status, message="", objective=s.objective, effort=s.effort, startups=s.startups,
               schedule=_schedule_json(task, s), holds_afr=all(r >= -1e-9 for r in s.robustness.values()),
               **{f"rho_afr.{q}": float(r) for q, r in s.robustness.items()})
    t = time.perf_counter()
    verdicts = _verify(task, core, plant, s, params)
    row["verify_s"] = time.perf_counter() - t
    if "nonlinear" in verdicts:
        rho = verdicts["nonlinear"]
        row.update(holds_nonlinear=all(r >= 0 for r in rho.values()), **{f"rho_nonlinear.{q}": r for q, r in rho.items()})
    return row


# -- before any work -------------------------------------------------------------------------------

def requirement_names(sweep: SweepFile) -> tuple[str, ...]:
    """The spec's requirements (the rows' robustness columns), from the spec at the base plant."""
    task = PointTask(Base.of(sweep), "", ())
    params, keys = overrides(sweep.fixed, ())
    plant = _in_file(sweep, "plant", lambda: _plant(task, keys))
    spec = _in_file(sweep, "spec", lambda: _spec(task, plant, params))
    if sweep.options.verify_params:
        judged = {**params, **{k: set_text(v) for k, v in sweep.options.verify_params}}
        _in_file(sweep, "spec (with [options.verify_params])", lambda: _spec(task, plant, judged))
    return tuple(spec.requirements)


def check_axes(sweep: SweepFile) -> None:
    """Load the plant and lower the spec once for every value of every axis (the other axes at
    their first value), so a bad key or value is a SweepError at its key path before any work.
    A value that fails there is tried alone on the base, so that another axis's bad first value
    is not blamed on it. A combination that fails while each value passes alone is that point's
    error row."""
    first = next(sweep.points())

    def failure(point: tuple[tuple[str, Any], ...], lower: bool) -> str | None:
        """What is wrong at this point (the plant, and the spec when `lower`), or None."""
        task = PointTask(Base.of(sweep), "", point)
        params, keys = overrides(sweep.fixed, point)
        try:
            plant = _plant(task, keys)
            if lower:
                _spec(task, plant, params)
                if sweep.options.verify_params:
                    _spec(task, plant, {**params, **{k: set_text(v) for k, v in sweep.options.verify_params}})
        except PlantError as exc:
            return exc.detail.replace(f" (from --set {exc.key}={keys.get(exc.key)})", "")
        except SpecError as exc:
            return exc.render()
        return None

    for i, axis in enumerate(sweep.axes):
        values = axis.values or tuple(dict.fromkeys(row[i] for row in sweep.listed or ()))
        for j, v in enumerate(values):
            where = f"axis[{i}].values[{j}]" if axis.values else f"points (axis[{i}] {axis.key} = {v!r})"
            lower = axis.is_param or j == 0
            detail = failure(tuple((k, v if k == axis.key else w) for k, w in first), lower)
            if detail is not None and len(sweep.axes) > 1:
                # alone on the base: if it passes there, another axis's first value is to blame
                detail = failure(((axis.key, v),), lower)
            if detail is not None:
                raise SweepError(f"{sweep.path}: {where}: error: {axis.key} = {v!r}: {detail}")


def _in_file(sweep: SweepFile, what: str, fn: Any) -> Any:
    try:
        return fn()
    except PlantError as exc:
        raise SweepError(f"{exc}\n  (the {what} of {sweep.path}, with its [set] table)") from None
    except SpecError as exc:
        raise SweepError(f"{exc.render()}\n  (the {what} of {sweep.path}, with its [set] table)") from None
