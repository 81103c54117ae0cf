"""Right-hand side, Jacobian and outputs of the nonlinear microgrid for one constant input.

`Segment` fixes the WTG support inputs u (n,) and the load P for one stretch of time between
switching instants; scipy's stiff solvers get `rhs` and `jac` from it. The bus voltage of the
previous evaluation is kept as Newton's starting point (it only changes how many iterations
Newton needs, not the answer: every solve goes to 1e-13).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from stlc.plant import dfig
from stlc.simulate.equations import (
    N_DG,
    Aggregate,
    System,
    dg_current,
    kcl,
    local,
    solve_network,
    swing_rate,
    wtg_voltage,
)

Array = npt.NDArray[np.float64]
H_CS = 1e-30  # complex-step size: derivatives exact to rounding


class Counter:
    """RHS and Jacobian evaluations and Newton iterations over a whole run."""

    def __init__(self) -> None:
        self.rhs = 0
        self.jac = 0
        self.newton = 0


class Segment:
    def __init__(self, s: System, u: Array, P_L: float, V: tuple[float, float], counter: Counter):
        self.s = s
        self.u = np.asarray(u, dtype=float)
        self.P_L = P_L
        self.V = V
        self.count = counter
        n = s.n
        k = np.arange(n)
        # flat indices of WTG block entries (i, k) -> 7 + i n + k, for the block-diagonal Jacobian
        self._rows = (N_DG + np.arange(10)[:, None] * n + k[None, :]).ravel()
        self._kk = np.tile(k, 10)

    # -- state derivative ----------------------------------------------------------------

    def voltage(self, y: Array) -> tuple[float, float, list[float], Array, dfig.RotorSide]:
        s = self.s
        dg = y[:N_DG].tolist()
        X = y[N_DG:].reshape(10, s.n)
        rs = dfig.rotor_side(s.c, X, dg[2], self.u)
        ag = Aggregate(s, rs)
        Vd, Vq, it = solve_network(s, ag, dg[0], dg[1], self.P_L, *self.V)
        self.count.newton += it
        self.V = (Vd, Vq)
        return Vd, Vq, dg, X, rs

    def rhs(self, t: float, y: Array) -> Array:
        self.count.rhs += 1
        Vd, Vq, dg, X, rs = self.voltage(y)
        ddg, dX, _, _ = local(self.s, self.s.c, dg, X, Vd, Vq, self.u, rs, full=False)
        out = np.empty(self.s.size)
        out[:N_DG] = ddg
        np.concatenate(dX, out=out[N_DG:])
        return out

    # -- Jacobian ------------------------------------------------------------------------

    def jac(self, t: float, y: Array) -> Array:
        """dF/dy with the network eliminated: J = F_y − F_V G_V⁻¹ G_y (complex step, grouped)."""
        self.count.jac += 1
        s, n, h = self.s, self.s.n, H_CS
        Vd, Vq, dg, X, _ = self.voltage(y)
        size = s.size
        J = np.zeros((size, size))
        Gy = np.zeros((2, size))
        FV = np.zeros((size, 2))
        GV = np.zeros((2, 2))

        def evaluate(dgc: list[Any], Xc: Any, Vdc: Any, Vqc: Any) -> tuple[Array, Array, Array, Array]:
            ddg, dX, rs, al = local(s, s.c, dgc, Xc, Vdc, Vqc, self.u)
            g0d, g0q, wd, wq = kcl(s, dgc, rs, al, Vdc, Vqc, self.P_L)
            return (np.imag(np.asarray(ddg, dtype=complex)) / h, np.imag(np.asarray(dX)) / h,
                    np.imag(np.array([g0d, g0q])) / h, np.imag(np.array([wd, wq])) / h)

        Xr = X.astype(complex)
        # one WTG state at a time, all WTGs together: at fixed V the WTGs do not see each other
        for j in range(10):
            Xc = Xr.copy()
            Xc[j] += 1j * h
            _, dX, _, w = evaluate(dg, Xc, Vd, Vq)
            J[self._rows, N_DG + j * n + self._kk] = dX.ravel()
            Gy[:, N_DG + j * n: N_DG + (j + 1) * n] = w
        for j in range(N_DG):
            dgc: list[Any] = list(dg)
            dgc[j] = dgc[j] + 1j * h
            ddg, dX, g0, w = evaluate(dgc, Xr, Vd, Vq)
            J[:N_DG, j] = ddg
            J[N_DG:, j] = dX.ravel()
            Gy[:, j] = g0 + w.sum(axis=1)
        for j, (Vdc, Vqc) in enumerate(((Vd + 1j * h, Vq), (Vd, Vq + 1j * h))):
            ddg, dX, g0, w = evaluate(dg, Xr, Vdc, Vqc)
            FV[:N_DG, j] = ddg
            FV[N_DG:, j] = dX.ravel()
            GV[:, j] = g0 + w.sum(axis=1)
        J -= FV @ np.linalg.solve(GV, Gy)
        return J

    # -- outputs over many time points ---------------------------------------------------

    def algebraic(self, Y: Array) -> dict[str, Array]:
        """Bus voltage, WTG powers and dω_d/dt at the states Y (size, N), vectorised over the N points."""
        s = self.s
        N = Y.shape[1]
        dg = [Y[i] for i in range(N_DG)]
        X = Y[N_DG:].reshape(10, s.n, N)
        u = self.u[:, None]
        rs = dfig.rotor_side(s.c_col, X, dg[2], u)
        ag = Aggregate(s, rs)
        Vd0 = np.full(N, self.V[0])
        Vq0 = np.full(N, self.V[1])
        Vd, Vq, _ = solve_network(s, ag, dg[0], dg[1], self.P_L, Vd0, Vq0)
        vds, vqs = wtg_voltage(s, Vd, Vq)
        al = dfig.close(rs, vds, vqs)
        Id, Iq = dg_current(s, dg[0], dg[1], Vd, Vq)
        # this segment's input is in force: at its first instant, the right derivative
        dw_d = swing_rate(s, dg[0], dg[1], dg[2], dg[3], Id, Iq)
        return {"Vd": Vd, "Vq": Vq, "P_g": np.asarray(al.P_g), "w_r": X[4], "w_d": dg[2], "P_m": dg[3], "P_v": dg[4],
                "dw_d": dw_d}
