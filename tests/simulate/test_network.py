"""The algebraic network solution: Newton to 1e-13 on the two KCL equations."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from stlc.plant import dfig
from stlc.plant.load import load_plant
from stlc.simulate.build import build_microgrid
from stlc.simulate.equations import N_DG, Aggregate, kcl, local, network_residual, solve_network

ROOT = Path(__file__).resolve().parents[2]
PLANT = load_plant(ROOT / "plants" / "microgrid.toml")
MG = build_microgrid(PLANT.data, path=PLANT.path)


@given(
    st.lists(st.floats(-1.0, 1.0), min_size=N_DG + 20, max_size=N_DG + 20),
    st.floats(0.0, 0.2),
    st.sampled_from([0.0, -0.05]),
)
def test_network_solution_satisfies_kcl(noise, step, u):
    s = MG.system
    y = MG.y0 * (1.0 + 0.02 * np.array(noise))  # states within 2 % of the equilibrium
    dg = y[:N_DG].tolist()
    X = y[N_DG:].reshape(10, s.n)
    uu = np.full(s.n, u)
    rs = dfig.rotor_side(s.c, X, dg[2], uu)
    ag = Aggregate(s, rs)
    P_L = s.P_load + step
    Vd, Vq, iterations = solve_network(s, ag, dg[0], dg[1], P_L, *MG.V0)
    assert iterations <= 8
    Fd, Fq = network_residual(s, ag, dg[0], dg[1], P_L, Vd, Vq)
    assert abs(Fd) < 1e-12 and abs(Fq) < 1e-12
    # the aggregate (affine-in-V) form agrees with the per-WTG injections
    _, _, rs2, al = local(s, s.c, dg, X, Vd, Vq, uu)
    g0d, g0q, wd, wq = kcl(s, dg, rs2, al, Vd, Vq, P_L)
    assert abs(g0d + wd.sum()) < 1e-12 and abs(g0q + wq.sum()) < 1e-12
