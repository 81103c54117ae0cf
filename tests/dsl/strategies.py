"""Hypothesis strategies for surface ASTs and spec text."""

from __future__ import annotations

from hypothesis import strategies as st

from stlc.dsl import ast

NAMES = ["df", "x", "y1", "wtg1.dwr", "wtg2.dPg", "p_a", "t"]
PARAMS = ["eps", "ta", "fc"]
UNITS = [None, None, None, "Hz", "mHz", "pu", "MW", "kW", "s", "ms", "cycles"]

numbers = st.builds(
    ast.Num,
    st.one_of(st.integers(0, 1000).map(float), st.floats(0, 1e6, allow_nan=False, allow_infinity=False)),
    st.sampled_from(UNITS),
)
refs = st.sampled_from(NAMES + PARAMS).map(ast.Ref)
# df(-500 ms), x(0.2 s), y1(-ta): a signal at a signed time or param shift
shifted = st.builds(
    ast.Shifted,
    st.sampled_from(NAMES),
    st.sampled_from([-1, 1]),
    st.one_of(
        st.builds(ast.Num, st.integers(0, 50).map(lambda k: k * 0.02), st.sampled_from([None, "s", "ms"])),
        st.sampled_from(PARAMS).map(ast.Ref),
    ),
)


def exprs() -> st.SearchStrategy[ast.Expr]:
    def extend(sub: st.SearchStrategy[ast.Expr]) -> st.SearchStrategy[ast.Expr]:
        return st.one_of(
            st.builds(ast.Neg, sub),
            st.builds(ast.BinOp, st.sampled_from("+-*/"), sub, sub),
            st.builds(ast.Abs, sub),
            # min/max/clamp/deadband/rate, pwl and integral/mean (issue 16)
            st.builds(ast.Call, st.sampled_from(["min", "max"]), st.lists(sub, min_size=2, max_size=3).map(tuple)),
            st.builds(ast.Call, st.just("clamp"), st.tuples(sub, sub, sub)),
            st.builds(ast.Call, st.just("deadband"), st.tuples(sub, sub)),
            st.builds(ast.Call, st.just("rate"), st.tuples(sub)),
            st.builds(ast.Pwl, sub, st.lists(st.builds(ast.Breakpoint, sub, sub), min_size=1, max_size=3).map(tuple)),
            st.builds(ast.WindowOp, st.sampled_from(["integral", "mean"]), st.builds(ast.Interval, bounds, bounds), sub),
        )

    return st.recursive(st.one_of(numbers, refs, shifted), extend, max_leaves=5)


bounds = st.one_of(
    st.builds(ast.Num, st.integers(0, 50).map(lambda k: k * 0.02), st.sampled_from([None, "s"])),
    st.sampled_from(PARAMS).map(ast.Ref),
)
intervals = st.one_of(st.none(), st.builds(ast.Interval, bounds, bounds), st.builds(ast.Interval, bounds, st.none()))


# Boolean inputs standing as formulas (`wtg1.on`, `wtg1.on(-20 ms)`) and the schedule patterns
atoms = st.one_of(refs, shifted).map(ast.Atom)
patterns = st.one_of(
    st.builds(lambda k, u, n: ast.PatternCall(k, (ast.Ref(u), n)), st.sampled_from(["min_up", "min_down", "max_starts"]),
              st.sampled_from(NAMES), st.one_of(numbers, st.sampled_from(PARAMS).map(ast.Ref))),
    st.builds(lambda u: ast.PatternCall("stays_off_after", (ast.Ref(u),)), st.sampled_from(NAMES)),
)


def formulas() -> st.SearchStrategy[ast.Formula]:
    compare = st.builds(ast.Compare, exprs(), st.sampled_from(["<", "<=", ">", ">="]), exprs())
    leaves = st.one_of(compare, compare, st.builds(ast.BoolConst, st.booleans()), atoms, patterns)

    def extend(sub: st.SearchStrategy[ast.Formula]) -> st.SearchStrategy[ast.Formula]:
        return st.one_of(
            st.builds(ast.Not, sub),
            st.builds(ast.Binary, st.sampled_from(["and", "or", "->", "<->"]), sub, sub),
            st.builds(ast.Temporal, st.sampled_from(["always", "eventually", "historically", "once"]), intervals, sub),
            st.builds(ast.TemporalBinary, st.sampled_from(["until", "since"]), intervals, sub, sub),
            st.builds(ast.Edge, st.sampled_from(["rise", "fall"]), sub),
            st.builds(ast.When, sub, sub, st.booleans()),
        )

    return st.recursive(leaves, extend, max_leaves=6)


statements = st.one_of(
    st.builds(ast.ParamDef, st.sampled_from(PARAMS), exprs()),
    st.builds(ast.Setting, st.just("rounding"), st.sampled_from(["strict", "nearest", "inward", "outward"])),
    st.builds(ast.RequirementDef, st.sampled_from(["r1", "nadir", "rec"]), formulas()),
    # a lone name as an unnamed statement is refused (it reads as a misspelt keyword, parse.py)
    st.builds(ast.BareFormula, formulas().filter(lambda f: not isinstance(f, ast.Atom))),
)
spec_files = st.lists(statements, min_size=1, max_size=4).map(lambda xs: ast.SpecFile(tuple(xs)))

# Characters of the language, for random and mutated text.
ALPHABET = "abcdfxyz_.0123456789 \n\t()[]|,:;+-*/<>=!&#eE" + "GFU"
TOKENS = ["always", "eventually", "until", "since", "not", "and", "or", "->", "<->", "param", "requirement",
          "historically", "once", "abs", "true", "false", "Hz", "ms", "s", "[0, 1]", "|df|", ">=", "<=",
          "df(-500 ms)", "x(+win)", "(-", "rise(", "fall(", "inf)", "[1, inf)", "set", "cycles", "15 cycles", "rounding ="]


def long_chains() -> st.SearchStrategy[ast.Formula]:
    """Runs of more than ast.FLAT_CHAIN `and` / `or` (a flat ast.Chain) and comparisons of sums of
    more than FLAT_CHAIN terms (a flat ast.Sum), in the form the parser gives them (ast.chain,
    ast.sum_chain), with ordinary formulas and expressions among their operands."""
    n = ast.FLAT_CHAIN
    cheap = st.builds(ast.Compare, st.one_of(refs, shifted), st.sampled_from(["<=", ">="]), numbers)
    operands = st.lists(st.one_of(cheap, cheap, cheap, cheap, formulas()), min_size=n + 2, max_size=n + 6)
    chains = st.builds(lambda op, xs: ast.chain(op, tuple(xs)), st.sampled_from(["and", "or"]), operands)
    terms = st.lists(st.tuples(st.sampled_from("+-"), st.one_of(refs, refs, numbers, exprs())), min_size=n + 1,
                     max_size=n + 5)
    sums = st.builds(lambda first, rest: ast.sum_chain((first, *(e for _, e in rest)), tuple(op for op, _ in rest)),
                     exprs(), terms)
    compares = st.builds(ast.Compare, sums, st.sampled_from(["<=", ">="]), exprs())
    nested = st.one_of(chains, compares).flatmap(lambda f: st.one_of(
        st.just(f), st.builds(ast.Not, st.just(f)), st.builds(ast.Temporal, st.just("always"), intervals, st.just(f)),
        st.builds(lambda g, op: ast.Binary(op, g, f), formulas(), st.sampled_from(["and", "or", "->"]))))
    return nested
