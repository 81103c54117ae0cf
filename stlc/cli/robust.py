"""What `stlc compile --verify MODEL [--auto-margin]` adds: replay, and the margin search."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from rich.table import Table

from stlc.cli.common import err, out
from stlc.margin import MarginResult, Step


def verify_compiled(core: Any, plant: Any, schedule: Any, model: str, console: Any = None, *,
                    plot: str | None = None, table: bool = True) -> bool:
    """Replay a compiled schedule on `model`, print the verdict table (on `console`, default
    stdout; none without `table`) and write the figure to `plot`; True when all hold."""
    from stlc.cli.verify import print_verification
    from stlc.verify import make_models, verify_schedule

    names = [u.name for u in plant.inputs]
    inputs = schedule.matrix(names)
    with err.status(f"simulating the {model} model ..."):
        ver = verify_schedule(core, plant, inputs, make_models(plant, model))
    if table:
        print_verification(ver, core.path, plant.path, console)
    if plot is not None:
        from stlc.cli.report import plant_context
        from stlc.cli.verify import writing
        from stlc.report.plot import figure_title, plot_verification

        title = figure_title(f"{Path(core.path).name} on {plant.name}", status=schedule.status,
                             gap=schedule.solver.get("gap"),
                             sets={**(schedule.spec.get("params") or {}), **(schedule.plant.get("overrides") or {})})
        with writing(plot):
            plot_verification(plot, core, ver, inputs, names, title=title, **plant_context(plant))
        err.print(f"plot written to {plot}", markup=False)
    return all(v.satisfied for v in ver.verdicts.values())


def _fmt_margins(m: dict[str, float]) -> str:
    nonzero = {k: v for k, v in m.items() if v}
    return ", ".join(f"{k}={v:.4f}" for k, v in nonzero.items()) or "none"


def _on_step(counter: list[int]) -> Any:
    def report(s: Step) -> None:
        counter[0] += 1
        verdict = f"no schedule ({s.note})" if not s.feasible else ("passes" if s.passed else "fails")
        worst = min(s.robustness.values()) if s.robustness else float("nan")
        cost = "-" if s.objective is None else f"{s.objective:g}"
        err.print(f"  iteration {counter[0]} ({s.phase}): margins {_fmt_margins(s.margins)}; cost {cost}; "
                  f"worst robustness on the model {worst:+.4f}: {verdict}", markup=False, highlight=False)

    return report


def run_auto_margin(core: Any, plant: Any, *, model: str, tol: float, console: Any = None,
                    **compile_options: Any) -> MarginResult[Any]:
    from stlc.robust import auto_margin

    err.print(f"auto-margin: compile, verify on the {model} model, tighten (tolerance {tol:g}) ...", markup=False)
    result = auto_margin(core, plant, model=model, tol=tol, on_step=_on_step([0]), **compile_options)
    (out if console is None else console).print(margin_table(result))
    return result


def margin_table(result: MarginResult[Any]) -> Table:
    table = Table(title="automatic robust margin")
    for col in ("#", "phase", "margins", "status", "cost", "worst robustness", "verdict"):
        table.add_column(col, justify="right" if col in ("#", "cost", "worst robustness") else "left")
    for i, s in enumerate(result.steps, 1):
        status = s.note or ("schedule" if s.feasible else "-")
        worst = min(s.robustness.values()) if s.robustness else float("nan")
        verdict = "[red]infeasible[/]" if not s.feasible else ("[green]pass[/]" if s.passed else "[red]fail[/]")
        table.add_row(str(i), s.phase, _fmt_margins(s.margins), status,
                      "-" if s.objective is None else f"{s.objective:g}",
                      "-" if np.isnan(worst) else f"{worst:+.4f}", verdict)
    if result.found:
        added = result.added_cost
        table.caption = (f"smallest passing margin: {_fmt_margins(result.margins)}; cost {result.objective:g} "
                         f"(+{added:g} over the untightened {result.base_objective:g}); {result.reason}")
    else:
        table.caption = f"no passing margin: {result.reason}"
    return table
