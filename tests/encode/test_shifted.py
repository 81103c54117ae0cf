"""Shifted predicates (terms read at clip(k + d, 0, T)) in the encoder's pieces: rows, bounds,
the learned floors and the symmetry check. The brute-force agreement is in test_bruteforce."""

from __future__ import annotations

import numpy as np
import pytest
from stlc_fixtures import afr_plant, random_plant
from stlc_oracle import all_schedules, batch_signals, rho

from stlc.encode.affine import PlantAffine
from stlc.encode.analysis import RobustnessBounds
from stlc.encode.stl import _direction
from stlc.encode.symmetry import spec_signature, swap_renaming
from stlc.logic.formula import Always, CoreSpec, Pred, Requirement
from stlc.plant.model import simulate


def _at(k, d, T):
    return min(max(k + d, 0), T)


def test_shifted_rows_reproduce_the_simulation_at_both_ends():
    plant = afr_plant(horizon=1.0)
    T = plant.steps
    aff = PlantAffine(plant)
    b = (np.random.default_rng(2).random((2, T)) < 0.5).astype(int)
    _, sig = simulate(plant, b)
    for lags in ((0, -25), (-3, 4), (-80, 80)):  # a 500 ms window; both ways; past both ends
        p = Pred((("df", 2.0), ("wtg1.dPg", -1.0)), 0.3, lags)
        want = np.array([2 * sig["df"][_at(k, lags[0], T)] - sig["wtg1.dPg"][_at(k, lags[1], T)] + 0.3
                         for k in range(T + 1)])
        assert np.allclose(aff.value(p, b), want, atol=1e-12)
        for k in (0, 1, 24, 25, T - 4, T - 1, T):
            idx, coef, c0 = aff.row(p, k)
            assert c0 + coef @ b.reshape(-1)[idx] == pytest.approx(want[k], abs=1e-12)


def test_a_rate_over_a_window_cancels_where_both_ends_clip():
    plant = afr_plant(horizon=1.0)
    p = Pred((("df", 1.0), ("df", -1.0)), 0.0, (0, -10))
    pr = PlantAffine(plant).rows(p)
    assert pr.lo[0] == pr.hi[0] == 0.0  # df(0) - df(clip(-10)) = df(0) - df(0)
    assert pr.hi[10] > pr.lo[10]


def test_shifted_bounds_are_exact():
    plant = random_plant(np.random.default_rng(3), 2, 5)
    for lags in ((0, -2), (1, -1), (-9, 9)):
        p = Pred((("y0", 1.0), ("y1", -0.5)), 0.1, lags)
        L, U = RobustnessBounds(PlantAffine(plant)).seq(p)
        r = rho(p, batch_signals(plant, all_schedules(2, 5)), 6)
        assert np.allclose(r.min(axis=0), L, atol=1e-12) and np.allclose(r.max(axis=0), U, atol=1e-12)


def test_floors_are_learned_per_shift():
    # a floor learned for df(k - 1) says nothing about df(k)
    assert _direction(Pred((("df", 2.0),), 0.0, (-1,)))[0] != _direction(Pred((("df", 2.0),), 0.0))[0]


def test_a_spec_that_shifts_one_twin_only_is_not_symmetric():
    plant = afr_plant(horizon=0.4)
    rename = swap_renaming(PlantAffine(plant), 0, 1)

    def spec(lag1, lag2):
        reqs = (Requirement("w1", Always(0, None, Pred((("wtg1.dwr", -1.0),), 2.0, (lag1,)))),
                Requirement("w2", Always(0, None, Pred((("wtg2.dwr", -1.0),), 2.0, (lag2,)))))
        return CoreSpec(reqs, plant.ts)

    lopsided, even = spec(-5, 0), spec(-5, -5)
    assert spec_signature(lopsided, {}, rename) != spec_signature(lopsided, {}, {})
    assert spec_signature(even, {}, rename) == spec_signature(even, {}, {})


def test_a_shifted_predicate_keeps_no_dense_rows_and_matches_them():
    """Its rows were once kept as one (T+1, T, m) array: 265 MB at T = 2000. They are now
    summed from the parts when asked for; what is stored grows as T, and every row and bound
    equals the dense construction's."""
    plant = afr_plant(horizon=4.0)
    T, m = plant.steps, len(plant.inputs)
    aff = PlantAffine(plant)
    p = Pred((("df", 1.0), ("df", -1.0), ("wtg1.dwr", 0.5)), 0.4, (0, -25, 30))
    pr = aff.rows(p)
    stored = sum(v.nbytes for v in vars(pr).values() if isinstance(v, np.ndarray))
    stored += sum(h.nbytes for _, h in pr.parts)
    assert stored < 20 * (T + 1) * m * 8  # O(T m), far below the (T+1) T m of dense rows
    parts = [(d, aff.rows(Pred(((s, c),), 0.0)).h) for s, c, d in p.shifted_terms]
    dense = np.zeros((T + 1, T, m))
    for d, h in parts:
        for k in range(T + 1):
            at = _at(k, d, T)
            c = h[at::-1] if at < T else np.vstack([h[T:1:-1], h[1:2] + h[0:1]])
            dense[k, : c.shape[0]] += c
    for k in (0, 1, 24, 25, 26, T // 2, T - 30, T - 1, T):
        idx, coef, c0 = aff.row(p, k)
        want = dense[k].T.reshape(-1)  # flat index i * T + j
        assert np.allclose(coef, want[idx], rtol=0, atol=1e-15)
        rest = np.delete(want, idx)
        assert np.all(np.abs(rest) <= pr.cut + 1e-15)  # what the row leaves out is only the dropped round-off
    assert np.allclose(pr.lo, pr.free + np.minimum(dense, 0).sum(axis=(1, 2)), rtol=0, atol=1e-12)
    assert np.allclose(pr.hi, pr.free + np.maximum(dense, 0).sum(axis=(1, 2)), rtol=0, atol=1e-12)
