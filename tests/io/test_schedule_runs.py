"""`true_runs`: the maximal runs of a mask, which the on-strips and the violation bands use."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from stlc.schedule import true_runs


@given(st.lists(st.booleans(), max_size=60))
def test_runs_rebuild_the_mask_and_are_maximal(mask):
    runs = true_runs(mask)
    rebuilt = np.zeros(len(mask), dtype=bool)
    for a, b in runs:
        assert 0 <= a <= b < len(mask)
        rebuilt[a : b + 1] = True
    assert rebuilt.tolist() == list(mask)
    for (_, b), (a2, _) in zip(runs, runs[1:]):
        assert a2 >= b + 2  # a gap of at least one false between runs


def test_runs_of_a_schedule_row():
    assert true_runs([0, 1, 1, 0, 1]) == [(1, 2), (4, 4)]
    assert true_runs([]) == [] and true_runs([1, 1]) == [(0, 1)]
