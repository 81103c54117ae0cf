"""Pieces of the encoder: affine responses, interval bounds, monotonicity, folding, symmetry."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from stlc_fixtures import afr_plant, paper_spec, random_plant
from stlc_oracle import all_schedules, batch_signals, formulas, rho

from stlc.encode import build_model
from stlc.encode.affine import PlantAffine
from stlc.encode.analysis import Mono, RobustnessBounds, monotonicity
from stlc.encode.symmetry import aggregate_groups, exact_groups
from stlc.errors import EncodeError
from stlc.logic.formula import Always, CoreSpec, Pred, Requirement
from stlc.plant.model import simulate


def test_affine_rows_reproduce_the_simulation():
    plant = afr_plant(horizon=1.0)
    aff = PlantAffine(plant)
    rng = np.random.default_rng(1)
    b = (rng.random((2, plant.steps)) < 0.5).astype(int)
    _, sig = simulate(plant, b)
    for name in ("df", "wtg1.dPg", "wtg2.dwr"):
        p = Pred(((name, 2.0),), 0.3)
        v = aff.value(p, b)
        assert np.allclose(v, 2 * sig[name] + 0.3, atol=1e-12)
        for k in (0, 7, plant.steps - 1, plant.steps):  # k = T holds the last input (feed-through)
            idx, coef, c0 = aff.row(p, k)
            assert c0 + coef @ b.reshape(-1)[idx] == pytest.approx(v[k], abs=1e-12)


@settings(max_examples=30)
@given(st.integers(0, 2**31 - 1), formulas())
def test_bounds_contain_every_schedule_and_monotone_sequences_are_monotone(seed, phi):
    plant = random_plant(np.random.default_rng(seed), 2, 5)
    b = all_schedules(2, 5)
    r = rho(phi, batch_signals(plant, b), 6)
    L, U = RobustnessBounds(PlantAffine(plant)).seq(phi)
    assert (r >= L[None, :] - 1e-9).all() and (r <= U[None, :] + 1e-9).all()
    mono = monotonicity(phi)
    truth = r >= 0
    if mono is Mono.UP:
        assert (truth[:, 1:] >= truth[:, :-1]).all()
    elif mono is Mono.DOWN:
        assert (truth[:, 1:] <= truth[:, :-1]).all()


def test_interval_bounds_are_attained():
    """The interval of a predicate is exact: some schedule reaches each end."""
    plant = random_plant(np.random.default_rng(3), 2, 5)
    p = Pred((("y0", 1.0), ("y1", -0.5)), 0.1)
    L, U = RobustnessBounds(PlantAffine(plant)).seq(p)
    r = rho(p, batch_signals(plant, all_schedules(2, 5)), 6)
    assert np.allclose(r.min(axis=0), L, atol=1e-12) and np.allclose(r.max(axis=0), U, atol=1e-12)


def test_paper_recovery_needs_one_binary_per_step():
    plant = afr_plant()
    with_tls = build_model(paper_spec(), plant).model.stats()
    without = build_model(paper_spec(tls=False), plant).model.stats()
    # the identical pair is one count per step, no binaries of its own
    assert without.integers == with_tls.integers == plant.steps
    assert without.binaries == 0  # bounds only: plain rows, no literal at all
    assert with_tls.binaries <= plant.steps + 1  # the recovery: one "settled" chain
    b_form = build_model(paper_spec(tls=False), plant, aggregate=False).model.stats()
    assert b_form.binaries == 2 * plant.steps and b_form.integers == 0


def test_model_size_is_linear_in_the_horizon():
    for h in (2.0, 4.0, 8.0):
        T = int(round(h / 0.02))
        st = build_model(paper_spec(), afr_plant(horizon=h)).model.stats()
        assert st.integers == T and st.binaries <= T + 1  # at most one literal per step
        assert st.constraints <= 12 * T


def test_symmetry_layered_only_when_exact():
    plant = afr_plant()
    spec = paper_spec()
    enc = build_model(spec, plant)
    assert enc.groups == [("layered", (0, 1))]
    # a spec that bounds only wtg1's speed tightly enough to bind breaks the swap symmetry,
    # and the speed rows see the inputs separately: no symmetry rows at all
    w1 = Requirement("w1", Always(0, None, Pred((("wtg1.dwr", 1.0),), 0.2)))
    tight = CoreSpec(spec.requirements + (w1,), spec.ts)
    enc2 = build_model(tight, plant)
    assert enc2.groups == []
    assert exact_groups(tight, enc2.affine, enc2.margins) == []
    assert aggregate_groups(enc2.affine, [Pred((("wtg1.dwr", 1.0),), 0.2)]) == []


def test_unknown_signal_and_mismatched_step_are_errors():
    plant = afr_plant(horizon=0.2)
    bad = CoreSpec((Requirement("x", Always(0, None, Pred((("dF", 1.0),), 0.0))),), plant.ts)
    with pytest.raises(EncodeError, match="signal 'dF' is not an output"):
        build_model(bad, plant)
    with pytest.raises(EncodeError, match="counts steps"):
        build_model(CoreSpec(paper_spec().requirements, 0.01), plant)
