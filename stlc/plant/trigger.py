"""Aligning the schedule with the triggering level: when does the unsupported response cross?

The paper's triggering level starts the scheduled support when the measured |Δf| reaches a
threshold, so the scheduling problem must start from the AFR state at that instant ("the
initial condition in the MPC scheduling should be aligned with the threshold setting").
With no support the AFR is ẋ = A x + E d, whose solution is known exactly through the matrix
exponential; the crossing time is bracketed on a fine grid (exact at the grid points) and then
located by Brent's method on the exact solution.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from stlc.plant.discretize import affine_grid, affine_state

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Crossing:
    """The first instant |c.x(t)| reaches the threshold, and the state then."""

    time: float
    state: Array


def first_crossing(
    A: Array,
    w: Array,
    c: Array,
    x0: Array,
    threshold: float,
    t_max: float,
    *,
    dt: float,
    offset: float = 0.0,
    xtol: float = 1e-12,
) -> Crossing | None:
    """First t in [0, t_max] with |c.x(t) + offset| >= threshold for ẋ = A x + w, x(0) = x0; None if none.

    `dt` is the bracketing grid step; two crossings closer together than dt may be missed
    (the response would have to touch the threshold and turn back within dt).
    """
    x0 = np.asarray(x0, dtype=float)
    c = np.asarray(c, dtype=float)
    steps = max(1, math.ceil(t_max / dt - 1e-9))
    h = t_max / steps
    xs = affine_grid(A, w, x0, h, steps)
    g = np.abs(xs @ c + offset) - threshold
    if g[0] >= 0.0:
        return Crossing(0.0, x0.copy())
    hits = np.flatnonzero(g >= 0.0)
    if hits.size == 0:
        return None
    k = int(hits[0])
    if g[k] == 0.0:
        return Crossing(k * h, xs[k].copy())

    def gap(t: float) -> float:
        return float(abs(c @ affine_state(A, w, x0, t) + offset) - threshold)

    import scipy.optimize  # here: compile and lint need it only when a plant's trigger fires

    t = scipy.optimize.brentq(gap, (k - 1) * h, k * h, xtol=xtol, rtol=4 * np.finfo(float).eps)
    return Crossing(float(t), affine_state(A, w, x0, t))
