"""The AFR matrices, entry by entry, against the paper's equations written out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from stlc.plant import load_plant, loads_plant
from tests.plant.helpers import MICROGRID, THREE_WTG


def test_paper_microgrid_continuous_matrices_entry_by_entry() -> None:
    p = load_plant(MICROGRID)
    # Paper eq. (AFR) with f = 60 Hz, H_d = 4 s, tau_d = 0.1 s, tau_g = 0.5 s, R_D = 0.05 pu,
    # S_d = 5 MVA, S_w = 1.11 MVA, (A, B, C, D)_rd = (-0.2771, 2.5741, 0.2550, -2.3343).
    f, H, td, tg, R = 60.0, 4.0, 0.1, 0.5, 0.05
    kdw = 1.11 / 5.0
    Ar, Br, Cr, Dr = -0.2771, 2.5741, 0.2550, -2.3343
    A = np.array(
        [
            # 2H dω/dt = f (ΔPm − kd ΔPd + kdw1 ΔPg1 + kdw2 ΔPg2), ΔPg = C Δωr + D u
            [0.0, f / (2 * H), 0.0, f / (2 * H) * kdw * Cr, f / (2 * H) * kdw * Cr],
            # τd dPm/dt = −Pm + Pv
            [0.0, -1 / td, 1 / td, 0.0, 0.0],
            # τg dPv/dt = −Pv − Δω/(f R)
            [-1 / (f * R * tg), 0.0, -1 / tg, 0.0, 0.0],
            [0.0, 0.0, 0.0, Ar, 0.0],
            [0.0, 0.0, 0.0, 0.0, Ar],
        ]
    )
    B = np.array(
        [
            [f / (2 * H) * kdw * Dr, f / (2 * H) * kdw * Dr],
            [0.0, 0.0],
            [0.0, 0.0],
            [Br, 0.0],
            [0.0, Br],
        ]
    )
    E = np.array([[-f / (2 * H)], [0.0], [0.0], [0.0], [0.0]])
    assert p.states == ("df", "dPm", "dPv", "wtg1.dwr", "wtg2.dwr")
    assert p.state_units == ("Hz", "pu", "pu", "pu", "pu")
    for i in range(5):
        for j in range(5):
            assert p.A[i, j] == pytest.approx(A[i, j], rel=1e-12, abs=1e-15), (i, j)
        for j in range(2):
            assert p.B[i, j] == pytest.approx(B[i, j], rel=1e-12, abs=1e-15), (i, j)
        assert p.E[i, 0] == pytest.approx(E[i, 0], rel=1e-12, abs=1e-15), i
    # k_d ΔP_d: 0.7 MW on the 5 MVA base
    assert p.d.tolist() == pytest.approx([0.14])
    # the paper's printed scaling factors (k_d = 0.2, k_wd = 0.22 rounded)
    assert p.A[0, 3] / (f / (2 * H) * Cr) == pytest.approx(0.22, abs=0.005)


def test_paper_microgrid_inputs_signals_and_metadata() -> None:
    p = load_plant(MICROGRID)
    assert [u.name for u in p.inputs] == ["wtg1.on", "wtg2.on"]
    assert all(u.boolean and u.magnitude == -0.05 for u in p.inputs)
    assert [u.owner for u in p.inputs] == ["wtg1", "wtg2"]
    assert p.identical_groups == ((0, 1),)
    assert p.ts == 0.02 and p.steps == 200 and p.horizon == pytest.approx(4.0)
    assert (p.effort_weight, p.startup_weight) == (1.0, 10.0)
    assert p.trigger_threshold is None and p.trigger_time is None
    assert np.all(p.x0 == 0.0)
    assert {"df", "dPm", "dPv", "wtg1.dwr", "wtg2.dwr", "wtg1.dPg", "wtg2.dPg"} <= set(p.signals)
    dpg = p.signals["wtg2.dPg"]
    assert dpg.unit == "pu" and p.signals["df"].unit == "Hz"
    assert dpg.c.tolist() == [0.0, 0.0, 0.0, 0.0, 0.2550]
    assert dpg.d.tolist() == [0.0, -2.3343]
    assert len(p.sha256) == 64 and p.path.endswith("microgrid.toml")
    assert p.kind == "microgrid" and p.data is not None and p.data.microgrid is not None
    assert p.data.microgrid.dg.droop == 0.05


def test_three_different_wtgs_every_entry() -> None:
    p = loads_plant(THREE_WTG)
    f, H, td, tg, R, Sd = 50.0, 3.0, 0.2, 0.4, 0.04, 4.0
    wtgs = [(1.5, -0.3, 2.0, 0.4, -2.0), (0.8, -0.5, 1.0, 0.7, -1.5), (1.5, -0.3, 2.0, 0.4, -2.0)]
    n = 6
    A = np.zeros((n, n))
    B = np.zeros((n, 3))
    A[0, 1] = f / (2 * H)
    A[1, 1], A[1, 2] = -1 / td, 1 / td
    A[2, 0], A[2, 2] = -1 / (f * R * tg), -1 / tg
    for i, (Sw, a, b, c, d) in enumerate(wtgs):
        A[0, 3 + i] = f / (2 * H) * (Sw / Sd) * c
        A[3 + i, 3 + i] = a
        B[0, i] = f / (2 * H) * (Sw / Sd) * d
        B[3 + i, i] = b
    np.testing.assert_allclose(p.A, A, rtol=1e-12, atol=0)
    np.testing.assert_allclose(p.B, B, rtol=1e-12, atol=0)
    assert p.E[:, 0].tolist() == pytest.approx([-f / (2 * H), 0, 0, 0, 0, 0])
    assert p.d.tolist() == pytest.approx([0.9 / 4.0])
    assert p.states[3:] == ("a.dwr", "b.dwr", "c.dwr")
    assert [u.magnitude for u in p.inputs] == [-0.05, -0.08, -0.05]
    # a and c are identical, b differs in everything
    assert p.identical_groups == ((0, 2),)


def test_dc_gain_of_unsupported_frequency_is_droop_times_step() -> None:
    # Steady state of the AFR: ΔPm = ΔPv = kd ΔPd and ΔPv = −Δf/(f R) → Δf = −f R kd ΔPd.
    p = load_plant(MICROGRID)
    w = p.E @ p.d
    xss = np.linalg.solve(p.A, -w)
    assert xss[0] == pytest.approx(-60.0 * 0.05 * 0.14, rel=1e-12)
