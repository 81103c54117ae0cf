"""stlc.plant.discretize.expm (numpy only, so that loading a plant does not import scipy) against
scipy.linalg.expm: the plants' augmented matrices, singular ZOH blocks, stiff and large norms."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from stlc.plant.discretize import expm


@pytest.mark.parametrize("seed", range(6))
def test_expm_agrees_with_scipy(seed):
    rng = np.random.default_rng(seed)
    for _ in range(200):
        n = int(rng.integers(1, 30))
        scale = 10.0 ** rng.uniform(-5, 1.2)  # every Padé degree, and scaling by up to 2^6
        A = rng.standard_normal((n, n)) * scale
        if rng.random() < 0.4:
            A[n // 2:, :] = 0.0  # Van Loan's augmented ZOH matrix: singular, zero rows
        if rng.random() < 0.3:
            A -= 5 * scale * np.eye(n)  # stiff
        want = scipy.linalg.expm(A)
        assert np.max(np.abs(expm(A) - want)) <= 1e-12 * max(1.0, float(np.max(np.abs(want))))


def test_expm_of_the_shipped_plants_matches_to_roundoff():
    from pathlib import Path

    from stlc.plant.load import load_plant

    root = Path(__file__).resolve().parents[2]
    for name in ("microgrid.toml", "microgrid_dfig.toml", "linear_example.toml"):
        plant = load_plant(root / "plants" / name)
        A, B, E = plant.A, plant.B, plant.E
        n, m, q = A.shape[0], B.shape[1], E.shape[1]
        M = np.zeros((n + m + q, n + m + q))
        M[:n, :n], M[:n, n:n + m], M[:n, n + m:] = A, B, E
        want = scipy.linalg.expm(M * plant.ts)
        assert np.max(np.abs(expm(M * plant.ts) - want)) <= 4e-15 * max(1.0, float(np.max(np.abs(want))))


def test_expm_edge_cases():
    assert np.array_equal(expm(np.zeros((3, 3))), np.eye(3))
    assert expm(np.array([[1.0]]))[0, 0] == pytest.approx(np.e, rel=1e-15)
    with pytest.raises(ValueError, match="non-finite"):
        expm(np.array([[np.nan]]))
