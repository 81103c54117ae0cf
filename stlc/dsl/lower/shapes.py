"""min, max, clamp, deadband and pwl (stlc.dsl.shapes), and a comparison of them as a tree of
And (min) and Or (max) over affine predicates."""

from __future__ import annotations

from stlc import logic
from stlc.dsl import ast, shapes
from stlc.dsl.lower.context import LowerContext, shown
from stlc.dsl.lower.refs import refs
from stlc.dsl.lower.values import Lin, Target, core_pred
from stlc.dsl.printer import format_number
from stlc.source import NO_SPAN, Span


def _span_of(a: ast.Expr, b: ast.Expr) -> Span:
    return Span(a.span.line, a.span.col, b.span.end_line, b.span.end_col, a.span.start, b.span.end) if a.span.line else a.span


def _tree_formula(node: "shapes.Node[Lin]", sp: Span) -> logic.Formula:
    if isinstance(node, shapes.Lattice):
        cls = logic.And if node.op == "min" else logic.Or
        args: list[logic.Formula] = []
        consts: list[float] = []
        for a in node.args:
            f = _tree_formula(a, sp)
            for g in (f.args if isinstance(f, cls) else (f,)):
                if isinstance(g, logic.Pred) and not g.terms:
                    consts.append(g.const)  # constants fold: min(1, 2, e) is min(1, e)
                elif g not in args:  # min(a, a) is a: the same robustness, one predicate fewer
                    args.append(g)
        if consts:
            args.append(logic.Pred((), min(consts) if node.op == "min" else max(consts), span=sp))
        return args[0] if len(args) == 1 else cls(tuple(args), span=sp)
    assert isinstance(node, Lin)
    # a piece's zero slope leaves its argument with coefficient 0: it reads nothing
    return core_pred({k: c for k, c in node.coefs.items() if c != 0.0}, 1.0, node.const, sp)


class ShapesLowering(LowerContext):
    def _call(self, e: ast.Call, fn: str, args: tuple[ast.Expr, ...], allow_signals: bool,
              target: "Target | None") -> Lin | None:
        lins = [self._expr(a, allow_signals=allow_signals, target=target) for a in args]
        if any(x is None for x in lins):
            return None
        vals: list[Lin] = [x for x in lins if x is not None]
        dim = next((x.dim for x in vals if x.dim), None)
        if fn == "clamp":
            x, lo, hi = vals
            if lo.constant and hi.constant and lo.const > hi.const:
                self.error("E115", f"clamp's lower bound {format_number(lo.const)} exceeds its upper bound "
                           f"{format_number(hi.const)}", _span_of(args[1], args[2]),
                           "help: write clamp(e, lo, hi) with lo <= hi")
                return None
            return self._lattice("min", [self._lattice("max", [x, lo], dim), hi], dim)
        if fn == "deadband":
            x, w = vals
            if not w.constant:
                self.error("E110", "a deadband's width must be a constant", args[1].span,
                           "help: deadband(e, w) with w a number or a param")
                return None
            if w.const < 0:
                self.error("E115", f"a deadband's width cannot be negative ({format_number(w.const)})", args[1].span)
                return None
            reach = self._range(x)
            if reach is not None and max(abs(reach[0]), abs(reach[1])) <= w.const:
                self.warn("W213", f"the deadband ({format_number(w.const)}) is wider than the range of its argument on "
                          f"this plant, [{shown(reach[0])}, {shown(reach[1])}]: it is 0 on every schedule", e.span,
                          "help: narrow the deadband, or check the argument's unit")
            # e - clamp(e, -w, w): 0 inside the band, e -/+ w outside (continuous)
            zero = Lin(dim=dim)
            return self._lattice("max", [x.plus(Lin(const=-w.const)),
                                         self._lattice("min", [zero, x.plus(Lin(const=w.const))], dim)], dim)
        return self._lattice(fn, vals, dim)

    def _range(self, x: Lin) -> tuple[float, float] | None:
        """The range of an affine value on the plant (lint with a plant), None when unknown."""
        if self.opts.ranges is None or not x.affine or x.constant or self.opts.ts is None:
            return None
        try:
            return self.opts.ranges(core_pred(x.coefs, 1.0, x.const, NO_SPAN))
        except Exception:  # noqa: BLE001 - a range is a hint: a signal the plant lacks was reported already
            return None

    def _lattice(self, op: str, vals: list[Lin], dim: str | None) -> Lin:
        if all(v.constant for v in vals):  # params and numbers: fold
            pick = min if op == "min" else max
            return Lin(const=pick(v.const for v in vals), dim=dim)
        return Lin(dim=dim, shape=shapes.lattice(op, [v.node() for v in vals]))

    def _pwl(self, e: ast.Pwl, allow_signals: bool, target: "Target | None") -> Lin | None:
        inner_target = self._target_of(refs(e.arg))
        arg = self._expr(e.arg, allow_signals=allow_signals, target=inner_target)
        xs: list[float] = []
        ys: list[float] = []
        dim: str | None = None
        ok = arg is not None
        for p in e.points:
            x = self._expr(p.x, allow_signals=allow_signals, target=inner_target)
            y = self._expr(p.y, allow_signals=allow_signals, target=target)
            if x is None or y is None:
                ok = False
                continue
            if xs and x.const <= xs[-1]:
                self.error("E114", f"pwl breakpoints must increase: {format_number(x.const)} does not come after "
                           f"{format_number(xs[-1])}", p.x.span, "help: list the breakpoints in increasing order of the argument")
                ok = False
            if not (x.constant and y.constant):
                self.error("E110", "a pwl breakpoint must be a constant (numbers and params)", p.span)
                ok = False
                continue
            xs.append(x.const)
            ys.append(y.const)
            dim = dim or y.dim
        if len(e.points) < 2:
            self.error("E114", "a pwl needs at least two breakpoints", e.span,
                       "help: pwl(x; x0: y0, x1: y1, ...); beyond the first and the last the value is held")
            return None
        if not ok or arg is None:
            return None
        if not arg.affine:
            self.error("E110", "the argument of a pwl must be affine", e.arg.span)
            return None
        if arg.constant:
            return Lin(const=shapes.pwl_value(xs, ys, arg.const), dim=dim)
        reach = self._range(arg)
        if reach is not None and len(xs) > 2 and not any(reach[0] < x < reach[1] for x in xs[1:-1]):
            self.warn("W214", f"the argument of this pwl stays in [{shown(reach[0])}, {shown(reach[1])}] on this plant, "
                      "so no inner breakpoint is ever reached: the curve is one straight segment there", e.span,
                      "help: check the breakpoints' unit and sign (a frequency drop is a negative df)")

        def piece(slope: float, intercept: float) -> Lin:
            return arg.scaled(slope).plus(Lin(const=intercept))

        node = shapes.pwl_node(xs, ys, piece)
        if isinstance(node, Lin):
            node.dim = dim
            return node
        return Lin(dim=dim, shape=node)

    def _shape_predicate(self, diff: Lin, sp: Span) -> logic.Formula | None:
        """`tree >= 0` as the same tree of And (min) and Or (max) over affine predicates."""
        node = diff.node()
        if shapes.size(node) > shapes.MAX_LEAVES:
            self.error("E110", f"this comparison has more than {shapes.MAX_LEAVES} affine pieces", sp,
                       "help: split it: a sum of several min/max/pwl terms multiplies their pieces")
            return None
        return _tree_formula(shapes.cheapest(node), sp)
