"""Units and quantities: constants converted to the unit of the signal they are compared with
(through a pu power's base, per a droop's signal), `cycles` of f_nominal, one unit per comparison."""

from __future__ import annotations

from collections.abc import Mapping

from stlc.dsl import ast
from stlc.dsl.lower.context import LowerContext
from stlc.dsl.lower.refs import TIME_NAME, refs
from stlc.dsl.lower.values import PENDING, Lin, Target
from stlc.dsl.printer import format_number
from stlc.dsl.units import PERIOD_UNITS, through_base, unit_dim, unit_scale
from stlc.logic.names import rate_of
from stlc.source import Span

ASSUMED_F_NOMINAL = 60.0  # Hz: what `cycles` count in when a lint has no plant (W210 says so)


_RATE_DIMS = {"frequency": "frequency rate"}


TIME_TARGET = Target(TIME_NAME, "s", 1.0, "time")


def rate_target(target: "Target | None") -> "Target | None":
    """What a slope multiplying t converts to: the signal's unit per second (Hz/s for df)."""
    if target is None:
        return None
    dim = _RATE_DIMS.get(target.dim or "", f"{target.dim} rate" if target.dim else None)
    return Target(target.signal, f"{target.unit}/s" if target.unit else "1/s", target.scale, dim, slope=True)


def underlying(name: str) -> str:
    """The plant signal behind a derived name: df for rate(df), P for integral(P)."""
    while True:
        inner = rate_of(name) or (name[9:-1] if name.startswith("integral(") and name.endswith(")") else None)
        if inner is None:
            return name
        name = inner


def derived_unit(name: str, units: Mapping[str, str]) -> str | None:
    """The unit of a signal, of its rate (`Hz/s` for rate(df)) or of its integral (`pu*s`)."""
    if name in units:
        return units[name]
    base = rate_of(name)
    if base is not None:
        unit = derived_unit(base, units)
        return None if unit is None else (unit + "/s" if unit else "1/s")
    if name.startswith("integral(") and name.endswith(")"):
        unit = derived_unit(name[9:-1], units)
        return None if unit is None else (unit + "*s" if unit else "s")
    return None


class UnitsLowering(LowerContext):
    def _scale(self, unit: str | None, span: Span) -> float | None:
        """A unit's scale to its base unit; `cycles` count periods of the plant's f_nominal."""
        if unit not in PERIOD_UNITS:
            return unit_scale(unit)
        f = self.opts.f_nominal
        if f is not None:
            return 1.0 / f
        if self.opts.ts is None:  # lint without a plant: nothing is converted to samples anyway
            if not self._assumed_f:
                self._assumed_f = True
                self.warn("W210", f"'cycles' count periods of the plant's f_nominal; without a plant this lint "
                          f"assumed {format_number(ASSUMED_F_NOMINAL)} Hz", span,
                          "help: lint with --plant (or --f-nominal HZ) to check against the real one")
            return 1.0 / ASSUMED_F_NOMINAL
        self.error("E120", "'cycles' need the nominal frequency, and none is known here", span,
                   "help: use a plant with f_nominal, give `stlc monitor` --f-nominal HZ, or write the time in s or ms")
        return None

    def _in_target(self, base: float, dim: str | None, span: Span, target: "Target | None") -> Lin:
        if target is None or dim is None:
            return Lin(const=base, dim=dim)
        if dim != target.dim and target.dim is not None and not target.slope:
            value = through_base(base, dim, target.dim, target.base)  # MW against a pu power: its base
            if value is not None:
                return Lin(const=value / target.scale, dim=target.dim)
            num, slash, den = dim.partition("/")
            value = through_base(base, num, target.dim, target.base) if slash else None
            if value is not None:  # a droop (pu/Hz): the target's unit per a signal it must multiply
                return Lin(const=value / target.scale, dim=PENDING + den)
            if dim in ("power", "per-unit") and target.dim in ("power", "per-unit") and target.base is None:
                self.error("E105", f"unit mismatch: a {dim} quantity is compared with signal '{target.signal}', which is "
                           f"in {target.unit} with no base to convert through", span,
                           "help: write the number in the signal's unit; a pu power signal's base is the plant's "
                           "(the unit's MVA), or a linear plant's [[signal]] base")
                return Lin(const=base / target.scale, dim=dim)
        if dim != target.dim and target.slope:
            self.error("E105", f"unit mismatch: a slope times t against signal '{target.signal}' is a rate, "
                       f"in {target.unit}, not a {dim} quantity", span,
                       f"help: write it per second, e.g. 0.1 {target.unit} * t, or without a unit")
        elif dim != target.dim:
            unit = f"in {target.unit}" if target.unit else "without a unit"
            self.error("E105", f"unit mismatch: a {dim} quantity is compared with signal '{target.signal}', which is {unit}", span,
                       "help: write the number in the signal's unit, or without a unit")
        return Lin(const=base / target.scale, dim=dim)

    def _droop(self, den: str, out: Lin, e: ast.BinOp) -> Lin:
        """A droop's number times signals (`-20 pu/Hz * df`): each signal must be of the unit
        the number divides by, and the product is then in the predicate's unit."""
        units = self.opts.signal_units or {}
        for name, _ in out.coefs:
            unit = derived_unit(name, units)
            dim = unit_dim(unit)
            if dim is not None and dim != den:
                self.error("E105", f"unit mismatch: a quantity per {den} multiplies signal '{name}', which is in {unit}",
                           e.span, f"help: a droop such as pu/Hz multiplies a {den} signal")
        out.dim = None
        out.converted = out.converted | frozenset(out.coefs)
        return out

    def _check_dims(self, f: ast.Compare, target: "Target | None", sides: tuple[Lin, ...]) -> None:
        """Every signal of a comparison in one unit (E105), a droop's number multiplied by its
        signal (E105), and pu powers of one base (W250): the checks a sum of terms needs."""
        for side in sides:
            if side.dim is not None and side.dim.startswith(PENDING):
                den = side.dim[len(PENDING):]
                self.error("E105", f"unit mismatch: a quantity per {den} must multiply a {den} signal "
                           f"(as in -20 pu/Hz * df)", f.span)
        units = self.opts.signal_units
        if target is None or units is None or target.dim is None:
            return
        bases: dict[float, str] = {}
        seen = set(refs(f.left) + refs(f.right))  # as the units see them: a pwl's value is in its breakpoints'
        for side in sides:
            for name, lag in side.coefs:
                unit = derived_unit(name, units)
                dim = unit_dim(unit)
                if (name, lag) in side.converted or dim is None or name not in seen:
                    continue
                if dim != target.dim:
                    self.error("E105", f"unit mismatch: signal '{name}' ({unit}) and signal '{target.signal}' "
                               f"({target.unit}) in one comparison", f.span,
                               "help: a comparison adds or compares quantities of one unit")
                base = self.opts.signal_bases.get(underlying(name))
                if dim == "per-unit" and base is not None:
                    bases.setdefault(base, name)
        if len(bases) > 1:
            named = ", ".join(f"{n} ({b:g} MVA)" for b, n in bases.items())
            self.warn("W250", f"pu powers on different bases in one comparison: {named}", f.span,
                      "note: their sum is taken in pu as written, not in MW; multiply each by its base "
                      "(or write the limit per signal) if a power in MW is meant")

    def _target(self, f: ast.Compare) -> "Target | None":
        """The unit every constant of this predicate converts to: that of its signals."""
        return self._target_of(refs(f.left) + refs(f.right))

    def _target_of(self, refs: list[str]) -> "Target | None":
        units = self.opts.signal_units
        if units is None:
            return None
        for name in refs:
            unit = derived_unit(name, units) if name not in self.params else None
            if unit is not None:
                return Target(name, unit, unit_scale(unit), unit_dim(unit), base=self.opts.signal_bases.get(underlying(name)))
        return None
