"""CP-SAT's integer rows: integer-feasible implies real-feasible, and the stated error bound."""

from __future__ import annotations

import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from stlc.solve.scaling import ROW_TOL, scale_row


@settings(max_examples=200)
@given(st.lists(st.floats(-3, 3, allow_nan=False), min_size=1, max_size=8), st.floats(-4, 4, allow_nan=False))
def test_rounded_row_is_conservative_and_within_its_bound(coef, lo):
    n = len(coef)
    ir = scale_row(tuple(coef), (0.0,) * n, (1.0,) * n, lo, math.inf)
    assert ir.err <= ROW_TOL or ir.scale == 1.0
    for x in itertools.product((0, 1), repeat=n):
        real = float(np.dot(coef, x))
        integer = sum(a * v for a, v in zip(ir.coef, x))
        if integer >= ir.lo:
            assert real >= lo - 1e-12  # integer-feasible => real-feasible
        if real >= lo + ir.err:
            assert integer >= ir.lo  # the integer row is stricter by at most err


@settings(max_examples=100)
@given(st.lists(st.floats(-3, 3, allow_nan=False), min_size=1, max_size=6), st.floats(-4, 4, allow_nan=False))
def test_upper_bounded_rows_too(coef, hi):
    n = len(coef)
    ir = scale_row(tuple(coef), (0.0,) * n, (1.0,) * n, -math.inf, hi)
    for x in itertools.product((0, 1), repeat=n):
        real = float(np.dot(coef, x))
        integer = sum(a * v for a, v in zip(ir.coef, x))
        if integer <= ir.hi:
            assert real <= hi + 1e-12
        if real <= hi - ir.err:
            assert integer <= ir.hi


def test_integer_rows_are_kept_exactly():
    ir = scale_row((1.0, -1.0, 3.0), (0.0,) * 3, (1.0,) * 3, 1.0, math.inf)
    assert ir.coef == (1, -1, 3) and ir.lo == 1 and ir.err == 0.0
