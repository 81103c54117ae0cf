"""Numbers and words as the HTML report shows them: escaped, rounded for reading with the exact
value (repr, which reads back to the same float) in a title, and the labels of models and verdicts."""

from __future__ import annotations

import html
import math

from stlc.report.document import FAILS, HOLDS, INCONCLUSIVE

MODEL_LABEL = {"afr": "AFR model", "nonlinear": "nonlinear model", "predicted": "AFR prediction (compile)",
               "trace": "recorded trace"}
SYMBOL = {HOLDS: "✓", FAILS: "✗", INCONCLUSIVE: "?"}
WORD = {HOLDS: "holds", FAILS: "fails", INCONCLUSIVE: "inconclusive"}


def esc(x: object) -> str:
    return html.escape(str(x), quote=True)


def exact(x: float | None) -> str:
    """The exact value of a float as text (repr: it reads back to the same float)."""
    if x is None:
        return "-"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(float(x))


def rounded(x: float | None, digits: int = 4, *, sign: bool = False) -> str:
    if x is None:
        return "–"
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "+∞" if x > 0 else "−∞"
    x = float(x) + 0.0  # -0.0 reads as 0
    text = f"{x:+.{digits}g}" if sign else f"{x:.{digits}g}"
    return text.replace("-", "−")


def num(x: float | None, digits: int = 4, *, sign: bool = False, unit: str = "") -> str:
    """A rounded number with its exact value in the title (hover, and screen readers)."""
    shown = rounded(x, digits, sign=sign) + (f" {unit}" if unit and x is not None else "")
    return f'<span title="{esc(exact(x))}">{esc(shown)}</span>'


def seconds(x: float | None) -> str:
    return num(x, 6, unit="s") if x is not None else "–"


def model_label(model: str, labels: dict[str, str] | None = None) -> str:
    if labels and model in labels:
        return labels[model]
    return MODEL_LABEL.get(model, model)
