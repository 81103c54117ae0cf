"""A stable, readable text form of the IR, for golden tests and `stlc compile --emit milp`.

Numbers are printed with `repr`-free `%.10g`, rows in creation order (the encoder is
deterministic), so the same spec and plant always give the same text.
"""

from __future__ import annotations

import math

from stlc.milp.ir import Model, Row, VarKind


def _num(x: float) -> str:
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    text = f"{x:.10g}"
    return "0" if text == "-0" else text


def _expr(model: Model, index: tuple[int, ...], coef: tuple[float, ...]) -> str:
    if not index:
        return "0"
    parts = []
    for i, c in zip(index, coef):
        name = model.vars[i].name
        sign = "-" if c < 0 else "+"
        mag = abs(c)
        parts.append(f"{sign} {name}" if mag == 1.0 else f"{sign} {_num(mag)} {name}")
    text = " ".join(parts)
    return text[2:] if text.startswith("+ ") else "-" + text[2:]


def _origin(row: Row) -> str:
    o = row.origin
    bits = [o.rule]
    if o.requirement is not None:
        bits.append(f"req={o.requirement}")
    if o.k is not None:
        bits.append(f"k={o.k}")
    if o.span is not None and o.span.line:
        bits.append(f"at={o.span.line}:{o.span.col}")
    return " ".join(bits)


def _row(model: Model, row: Row) -> str:
    expr = _expr(model, row.index, row.coef)
    if row.lo == row.hi:
        body = f"{expr} = {_num(row.lo)}"
    elif math.isinf(row.hi):
        body = f"{expr} >= {_num(row.lo)}"
    elif math.isinf(row.lo):
        body = f"{expr} <= {_num(row.hi)}"
    else:
        body = f"{_num(row.lo)} <= {expr} <= {_num(row.hi)}"
    if row.enforce:
        lits = " & ".join(("" if pos else "!") + model.vars[v].name for v, pos in row.enforce)
        body = f"{lits} -> {body}  (M={_num(row.big_m)})"
    return f"  {row.name}: {body}  # {_origin(row)}"


def dump(model: Model) -> str:
    """The whole model as text: stats, objective, variables, rows."""
    st = model.stats()
    out = [
        f"model {model.name}",
        f"# variables {st.variables} (binaries {st.binaries}), constraints {st.constraints}, nonzeros {st.nonzeros}",
        ("maximize" if model.maximize else "minimize")
        + " "
        + _expr(model, tuple(model.obj_index), tuple(model.obj_coef))
        + (f" + {_num(model.obj_const)}" if model.obj_const else ""),
        "variables",
    ]
    for v in model.vars:
        kind = {VarKind.BINARY: "bin", VarKind.INTEGER: "int", VarKind.CONTINUOUS: "cont"}[v.kind]
        dom = "" if v.kind is VarKind.BINARY else f" in [{_num(v.lo)}, {_num(v.hi)}]" + (" (integral)" if v.implied_int else "")
        out.append(f"  {kind} {v.name}{dom}")
    out.append("subject to")
    out.extend(_row(model, r) for r in model.rows)
    return "\n".join(out) + "\n"
