"""What `stlc compile --verify MODEL --auto-margin` shows: each iteration as it ends, and the table."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from rich.table import Table

from stlc.cli.common import err


def _fmt_margins(m: dict[str, float]) -> str:
    nonzero = {k: v for k, v in m.items() if v}
    return ", ".join(f"{k}={v:.4f}" for k, v in nonzero.items()) or "none"


def on_step(counter: list[int]) -> Callable[[Any], None]:
    """The line each margin-search iteration prints on stderr (numbered through `counter`)."""

    def report(s: Any) -> None:
        counter[0] += 1
        verdict = f"no schedule ({s.note})" if not s.feasible else ("passes" if s.passed else "fails")
        worst = min(s.robustness.values()) if s.robustness else float("nan")
        cost = "-" if s.objective is None else f"{s.objective:g}"
        err.print(f"  iteration {counter[0]} ({s.phase}): margins {_fmt_margins(s.margins)}; cost {cost}; "
                  f"worst robustness on the model {worst:+.4f}: {verdict}", markup=False, highlight=False)

    return report


def margin_table(result: Any) -> Table:
    """The search's iterations and its answer (a `stlc.pipeline.MarginOutcome`)."""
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
