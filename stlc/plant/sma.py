"""Selective modal analysis (SMA): the paper's first-order DFIG model (Sec. III-B, eqs. 21-27).

With the linearised DFIG ẋ = A x + B u, ΔP_g = C x + D u split into the relevant state
Δω_r (index r) and the rest z,

    Δω̇_r = A11 Δω_r + A12 z + B_r u,    ż = A22 z + A21 Δω_r + B_z u,    ΔP_g = C_r Δω_r + C_z z + D u,

z is replaced by its quasi-steady response along the relevant mode λ_r and to a constant u:
z ≈ (λ_r I − A22)⁻¹ A21 Δω_r + (−A22)⁻¹ B_z u, giving

    A_rd = A11 + A12 (λ_r I − A22)⁻¹ A21      B_rd = B_r + A12 (−A22)⁻¹ B_z
    C_rd = C_r + C_z (λ_r I − A22)⁻¹ A21      D_rd = D + C_z (−A22)⁻¹ B_z.

λ_r is the eigenvalue of A in which Δω_r participates most (participation factor
|v_rk w_kr|, normalised over the modes); ``mode_selection = "slowest_real"`` picks the slowest
real eigenvalue instead (the fact sheet's Variant P). Since λ_r is an eigenvalue of A,
A_rd = λ_r holds identically, a check the tests use.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from stlc.errors import PlantError
from stlc.plant.dfig_params import STATES, W_R, DfigParams
from stlc.plant.dfig_steady import Equilibrium, equilibrium, linearise

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Reduction:
    """The SMA result for one DFIG, with everything needed to check or report it."""

    A: float
    B: float
    C: float
    D: float
    eigenvalues: npt.NDArray[np.complex128]  # of A_sys
    participation: Array  # share of ω_r in each mode (sums to 1)
    selected: int  # index into eigenvalues of λ_r
    A_sys: Array
    B_sys: Array
    C_sys: Array
    D_sys: Array
    equilibrium: Equilibrium
    states: tuple[str, ...] = STATES

    @property
    def residual(self) -> float:
        """Max |dx/dt| at the equilibrium."""
        return self.equilibrium.residual

    @property
    def lambda_r(self) -> complex:
        return complex(self.eigenvalues[self.selected])

    @property
    def coefficients(self) -> tuple[float, float, float, float]:
        return (self.A, self.B, self.C, self.D)


def participation_share(A: Array, state: int) -> tuple[npt.NDArray[np.complex128], Array]:
    """Eigenvalues of A and the normalised participation |v_sk w_ks| of `state` in each mode."""
    lam, V = np.linalg.eig(A)
    W = np.linalg.inv(V)  # rows: left eigenvectors, normalised so that W V = I
    p = np.abs(V[state, :] * W[:, state])
    return lam, p / p.sum()


def select_mode(lam: npt.NDArray[np.complex128], share: Array, how: str) -> int:
    if how == "participation":
        return int(np.argmax(share))
    if how == "slowest_real":
        real = [i for i in range(len(lam)) if abs(lam[i].imag) <= 1e-9 * max(1.0, abs(lam[i]))]
        if not real:
            raise PlantError("the linearised DFIG has no real eigenvalue to select")
        return max(real, key=lambda i: lam[i].real)
    raise ValueError(f"unknown mode selection {how!r}")


def sma(A: Array, B: Array, C: Array, D: Array, lam_r: float, r: int = W_R) -> tuple[float, float, float, float]:
    """The paper's four SMA formulas for relevant state `r` and relevant eigenvalue `lam_r`."""
    z = [i for i in range(A.shape[0]) if i != r]
    A11, A12, A21, A22 = A[r, r], A[r, z], A[z, r], A[np.ix_(z, z)]
    B_r, B_z = B[r, 0], B[z, 0]
    C_r, C_z = C[0, r], C[0, z]
    I = np.eye(len(z))
    mode = np.linalg.solve(lam_r * I - A22, A21)  # (λ_r I − A22)⁻¹ A21
    forced = np.linalg.solve(-A22, B_z)  # (−A22)⁻¹ B_z
    return (
        float(A11 + A12 @ mode),
        float(B_r + A12 @ forced),
        float(C_r + C_z @ mode),
        float(D[0, 0] + C_z @ forced),
    )


def reduce(params: DfigParams) -> Reduction:
    """Equilibrium, linearisation and SMA reduction of one DFIG."""
    eq = equilibrium(params)
    lin = linearise(params, eq)
    if not all(np.all(np.isfinite(M)) for M in (lin.A, lin.B, lin.C, lin.D)):
        raise PlantError("the linearised DFIG is not finite at this operating point (a machine or control value "
                         "too large or too small to compute with?)", path=params.path, key=params.key)
    try:
        lam, share = participation_share(lin.A, W_R)
    except np.linalg.LinAlgError:
        raise PlantError("the linearised DFIG has no eigenvector basis at this operating point (a degenerate "
                         "machine or control value?)", path=params.path, key=params.key) from None
    k = select_mode(lam, share, params.mode_selection)
    if abs(lam[k].imag) > 1e-9 * max(1.0, abs(lam[k])):
        raise PlantError(
            f"the mode with the largest rotor-speed participation is complex ({lam[k]:.4g}); "
            "a first-order model needs a real mode (try mode_selection = \"slowest_real\")",
            path=params.path, key=f"{params.key}.mode_selection")
    try:
        A, B, C, D = sma(lin.A, lin.B, lin.C, lin.D, float(lam[k].real))
    except np.linalg.LinAlgError:
        raise PlantError("the SMA reduction is singular at this operating point (the rotor-speed mode is not "
                         "separate from the others)", path=params.path, key=params.key) from None
    if not all(map(math.isfinite, (A, B, C, D))):
        raise PlantError(f"the SMA reduction gives non-finite coefficients ({A:g}, {B:g}, {C:g}, {D:g})",
                         path=params.path, key=params.key)
    return Reduction(A=A, B=B, C=C, D=D, eigenvalues=lam, participation=share, selected=k,
                     A_sys=lin.A, B_sys=lin.B, C_sys=lin.C, D_sys=lin.D, equilibrium=eq)


_CACHE: OrderedDict[DfigParams, Reduction] = OrderedDict()
CACHE_SIZE = 256  # reductions kept: a sweep revisits a few operating points per WTG many times


def reduce_cached(params: DfigParams) -> Reduction:
    """`reduce`, remembered per operating point: identical WTGs (and a plant rebuilt at a point
    it has seen) reduce once. Keyed without the key path, so that the first WTG's path is the one
    an error names; the result does not depend on it."""
    key = replace(params, path="", key="")
    hit = _CACHE.get(key)
    if hit is None:
        hit = reduce(params)
        _CACHE[key] = hit
        if len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    else:
        _CACHE.move_to_end(key)
    return hit
