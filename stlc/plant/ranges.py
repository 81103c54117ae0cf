"""The numeric range of an assembled model: every coefficient a finite number stlc can compute with.

A plant value can be valid (positive, finite) and still break the arithmetic: ``dg.H = 1e-300``
makes the AFR's swing coefficient f/(2H) 3e301 and the zero-order hold overflow (NaN into the
solver); ``dg.H = 1e308`` makes it 3e-307, a frequency that never moves. Each coefficient of the
AFR is a product of a few plant keys; `check_afr` refuses one whose magnitude leaves
[`LOWEST`, `HIGHEST`] while none of its keys is zero, naming the key that is most extreme, and
`check_discrete` refuses a zero-order hold that is not finite. A linear plant's matrix entries
are its keys, so only huge ones are refused (a tiny entry is a zero to the solver, harmless).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from stlc.errors import PlantError
from stlc.plant.data import MicrogridData, WtgData

Array = npt.NDArray[np.float64]

LOWEST = 1e-100  # smaller non-zero coefficients would underflow in products (1e-100 * 1e-100 * ts ...)
HIGHEST = 1e100  # larger ones overflow the exponential of A ts or the squares of the solver's scaling


@dataclass(frozen=True)
class Term:
    """One coefficient of the model and the plant keys (with values) it is made of."""

    what: str
    value: float
    keys: tuple[tuple[str, float | None], ...]  # None: a table the number is derived from ([wtg.dfig] by SMA)


def _extreme(keys: tuple[tuple[str, float | None], ...]) -> tuple[str, float | None]:
    """The key whose value is farthest from 1 in orders of magnitude (the likeliest slip)."""
    def distance(kv: tuple[str, float | None]) -> float:
        v = kv[1]
        if v is None:
            return -1.0  # a derived table is named only when no plain key is involved
        return abs(math.log10(abs(v))) if v != 0 and math.isfinite(v) else math.inf

    return max(keys, key=distance)


def check_terms(terms: list[Term], *, path: str) -> None:
    for t in terms:
        v = t.value
        if any(val == 0 for _, val in t.keys):
            continue  # a structural zero (C_rd = 0, say)
        if math.isfinite(v) and LOWEST <= abs(v) <= HIGHEST:
            continue
        key, val = _extreme(t.keys)
        side = "too large" if not math.isfinite(v) or abs(v) > HIGHEST else "too small"
        given = f"the SMA reduction of {key}" if val is None else f"{key} = {val!r}"
        raise PlantError(f"{given} makes {t.what} {v:.3g}, {side} to compute with (stlc needs magnitudes "
                         f"from {LOWEST:g} to {HIGHEST:g}); check the value and its unit", path=path, key=key)


def _wtg_keys(w: WtgData) -> dict[str, tuple[str, float | None]]:
    """The plant key behind each of a WTG's A, B, C, D (its [wtg.reduced], or its [wtg.dfig] for SMA)."""
    if w.reduced is not None:
        return {n: (f"{w.key}.reduced.{n}", v) for n, v in zip("ABCD", w.reduced)}
    table = f"{w.key}.dfig" if not w.dfig_shared else "nonlinear.dfig"
    return {n: (table, None) for n in "ABCD"}


def afr_terms(mg: MicrogridData, coefficients: list[tuple[float, float, float, float]]) -> list[Term]:
    """Every coefficient of the AFR (stlc.plant.afr) with the keys it is made of."""
    dg, f = mg.dg, mg.f_nominal
    fk, Hk = ("f_nominal", f), ("dg.H", dg.H)
    swing = f / (2.0 * dg.H)
    terms = [
        Term("the swing coefficient f_nominal / (2 H) (Hz/s per pu)", swing, (fk, Hk)),
        Term("the engine rate 1 / tau_d (1/s)", 1.0 / dg.tau_d, (("dg.tau_d", dg.tau_d),)),
        Term("the governor rate 1 / tau_g (1/s)", 1.0 / dg.tau_g, (("dg.tau_g", dg.tau_g),)),
        Term("the droop gain 1 / (f_nominal droop tau_g)", 1.0 / (f * dg.droop * dg.tau_g),
             (fk, ("dg.droop", dg.droop), ("dg.tau_g", dg.tau_g))),
        Term("the load step in pu of the DG base", mg.load_step / dg.base,
             (("contingency.load_step", mg.load_step), ("dg.base", dg.base))),
    ]
    for w, (A, B, C, D) in zip(mg.online, coefficients):
        keys = _wtg_keys(w)
        k_dw = w.base / dg.base
        base = ((f"{w.key}.base", w.base), ("dg.base", dg.base))
        terms += [
            Term(f"{w.name}'s power gain into the swing (C_rd term)", swing * k_dw * C, (fk, Hk, *base, keys["C"])),
            Term(f"{w.name}'s feed-through into the swing (D_rd term)", swing * k_dw * D, (fk, Hk, *base, keys["D"])),
            Term(f"{w.name}'s rate A_rd (1/s)", A, (keys["A"],)),
            Term(f"{w.name}'s input gain B_rd", B, (keys["B"],)),
            Term(f"{w.name}'s support signal u_C", w.support, ((f"{w.key}.support", w.support),)),
        ]
    return terms


def check_discrete(Ad: Array, Bd: Array, Ed: Array, *, path: str, key: str) -> None:
    """PlantError at `key` when the zero-order hold overflowed."""
    for name, M in (("Ad", Ad), ("Bd", Bd), ("Ed", Ed)):
        if not np.all(np.isfinite(M)):
            raise PlantError(f"the zero-order hold gives a non-finite {name} (the model's rates times ts overflow); "
                             "check the plant's time constants and schedule.ts", path=path, key=key)


def check_linear(M: Array, N: Array, W: Array, *, path: str, discrete: bool) -> None:
    """PlantError naming the matrix entry a linear plant gives beyond `HIGHEST`."""
    names = ("Ad", "Bd", "Ed") if discrete else ("A", "B", "E")
    for name, X in zip(names, (M, N, W)):
        big = np.argwhere(np.abs(X) > HIGHEST)
        if big.size:
            i, j = (int(v) for v in big[0])
            raise PlantError(f"entry [{i}][{j}] = {X[i, j]!r} is too large to compute with (stlc needs magnitudes up "
                             f"to {HIGHEST:g})", path=path, key=f"matrices.{name}")
