"""Exact zero-order-hold discretisation and continuous-time solutions via the matrix exponential.

For ẋ = A x + B u + E d with u and d held constant over a step of length ts,

    x(k+1) = Ad x(k) + Bd u(k) + Ed d,   Ad = e^{A ts},  [Bd Ed] = ∫_0^ts e^{A s} ds [B E],

which is exact (no Euler error), and all three come out of one exponential of the augmented
matrix [[A, B, E], [0, 0, 0]] ts (Van Loan). This also works when A is singular, where the
textbook formula A^{-1}(e^{A ts} − I) B does not.
"""

from __future__ import annotations

import numpy as np
import numpy.typing as npt
import scipy.linalg

Array = npt.NDArray[np.float64]


def zoh(A: Array, B: Array, E: Array, ts: float) -> tuple[Array, Array, Array]:
    """Exact ZOH discretisation: (Ad, Bd, Ed) at sample time `ts` (> 0)."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    B = np.asarray(B, dtype=float).reshape(n, -1)
    E = np.asarray(E, dtype=float).reshape(n, -1)
    m, q = B.shape[1], E.shape[1]
    M = np.zeros((n + m + q, n + m + q))
    M[:n, :n] = A
    M[:n, n : n + m] = B
    M[:n, n + m :] = E
    Phi = scipy.linalg.expm(M * ts)
    return Phi[:n, :n], Phi[:n, n : n + m], Phi[:n, n + m :]


def affine_flow(A: Array, w: Array, t: float) -> tuple[Array, Array]:
    """(Φ, γ) with x(t) = Φ x(0) + γ for ẋ = A x + w, w constant: Φ = e^{A t}, γ = ∫_0^t e^{A s} w ds."""
    A = np.atleast_2d(np.asarray(A, dtype=float))
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n] = A
    M[:n, n] = np.asarray(w, dtype=float).reshape(n)
    Phi = scipy.linalg.expm(M * t)
    return Phi[:n, :n], Phi[:n, n]


def affine_state(A: Array, w: Array, x0: Array, t: float) -> Array:
    """x(t) of ẋ = A x + w from x(0) = x0, exactly."""
    Phi, gamma = affine_flow(A, w, t)
    return Phi @ np.asarray(x0, dtype=float) + gamma


def affine_grid(A: Array, w: Array, x0: Array, dt: float, steps: int) -> Array:
    """x(k dt) for k = 0..steps of ẋ = A x + w, exact at every grid point: shape (steps+1, n)."""
    Phi, gamma = affine_flow(A, w, dt)
    x = np.empty((steps + 1, len(x0)))
    x[0] = x0
    for k in range(steps):
        x[k + 1] = Phi @ x[k] + gamma
    return x
