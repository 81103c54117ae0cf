"""`stlc lint`: every error and warning a spec has, with or without a plant to check against."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from stlc.dsl.lower import LowerOptions, lower_collect
from stlc.errors import SpecError
from stlc.logic.formula import Pred
from stlc.source import Diagnostic, Severity, Source


@dataclass(frozen=True)
class LintReport:
    source: Source
    diagnostics: tuple[Diagnostic, ...]

    @property
    def errors(self) -> int:
        return sum(d.severity is Severity.ERROR for d in self.diagnostics)

    @property
    def warnings(self) -> int:
        return sum(d.severity is Severity.WARNING for d in self.diagnostics)


def lint_text(
    text: str,
    *,
    path: str = "<string>",
    ts: float | None = None,
    horizon_steps: int | None = None,
    signal_units: Mapping[str, str] | None = None,
    params: Mapping[str, str | float] | None = None,
    inputs: frozenset[str] = frozenset(),
    f_nominal: float | None = None,
    rounding: str | None = None,
    ranges: Callable[[Pred], tuple[float, float]] | None = None,
    feedthrough: frozenset[str] = frozenset(),
    bases: Mapping[str, float] | None = None,
) -> LintReport:
    """Diagnostics of a spec, sorted by position; a syntax error stops at the first one."""
    src = Source(text, path)
    try:
        from stlc.dsl.parse import parse_spec  # lark: not for the RESULT_WARNINGS a compile reads

        spec = parse_spec(text, path=path)
    except SpecError as exc:
        return LintReport(src, exc.diagnostics)
    opts = LowerOptions(ts=ts, params=params or {}, signal_units=signal_units, horizon_steps=horizon_steps,
                        inputs=inputs, f_nominal=f_nominal, rounding=rounding, ranges=ranges,
                        feedthrough=feedthrough, signal_bases=dict(bases or {}))
    _, diags = lower_collect(spec, opts)
    if not spec.statements:
        diags.append(Diagnostic(Severity.WARNING, "W207", "the spec is empty", path=path))
    ordered = sorted(diags, key=lambda d: (d.span.line, d.span.col, d.severity.value))
    return LintReport(src, tuple(ordered))


# The warnings that change what a result means, which `stlc compile` shows beside its answer
# (the others, such as an unused param, are for `stlc lint`): a window the horizon cuts or
# empties (W202, W203), a comparison that always or never holds (W204), a verdict that depends
# on where the horizon ends (W205).
RESULT_WARNINGS = frozenset({
    "W202", "W203", "W204", "W205", "W209", "W210",  # W209: the time a rounding used
    "W211",  # a shift past the horizon: it reads a clamped end sample
    "W215",  # rate() of a signal with a feed-through: the exact rate misses the step
})
