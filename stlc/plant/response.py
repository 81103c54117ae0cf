"""The unsupported response of a plant: what happens after the disturbance if nobody helps.

`stlc plant show` reports, per signal, its extreme value (the nadir of df) and when it occurs,
and its settling value (the DC gain of the disturbance). Continuous plants are evaluated on
the exact solution of ẋ = A x + E d (matrix exponential), refined between grid points;
plants given only in discrete time are evaluated at their samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import scipy.optimize

from stlc.plant.discretize import affine_grid, affine_state
from stlc.plant.model import LinearPlant

Array = npt.NDArray[np.float64]


@dataclass(frozen=True)
class Extremum:
    """A signal's value of largest magnitude over [0, t_end], its time and its settling value."""

    signal: str
    unit: str
    value: float
    time: float
    settling: float | None  # None when the plant has no finite steady state


def has_continuous_model(plant: LinearPlant) -> bool:
    return plant.A.size > 0


def initial_state(plant: LinearPlant) -> Array:
    """The state at the disturbance instant: x0, or, if the plant is trigger-aligned, the state before.

    With a trigger, `plant.x0` is the state at the trigger instant; the state at the disturbance
    is the file's (``[[state]] initial`` for linear plants, zero for the microgrid).
    """
    if plant.trigger_time is None:
        return plant.x0
    states = plant.config.get("state", [])
    if plant.config.get("kind") == "linear" and isinstance(states, list):
        return np.array([float(s.get("initial", 0.0)) for s in states])
    return np.zeros(len(plant.states))


def steady_state(plant: LinearPlant) -> Array | None:
    """x with 0 = A x + E d (continuous) or x = Ad x + Ed d (discrete); None if singular or unstable.

    An unstable plant has an equilibrium but never settles there, so it has no settling value.
    """
    n = len(plant.states)
    if has_continuous_model(plant):
        M, rhs = plant.A, -(plant.E @ plant.d)
        stable = n == 0 or float(np.max(np.linalg.eigvals(plant.A).real)) < 0
    else:
        M, rhs = np.eye(n) - plant.Ad, plant.Ed @ plant.d
        stable = n == 0 or float(np.max(np.abs(np.linalg.eigvals(plant.Ad)))) < 1
    if n == 0 or not stable or not np.linalg.cond(M) < 1e12:  # singular (an integrator): no finite steady state
        return None
    return np.linalg.solve(M, rhs)


def unsupported_extrema(plant: LinearPlant, *, t_end: float | None = None, x0: Array | None = None) -> list[Extremum]:
    """Extremum of every signal with all inputs off, from `x0` (default zero: the disturbance instant)."""
    n = len(plant.states)
    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float)
    t_end = plant.horizon if t_end is None else t_end
    xss = steady_state(plant)
    out: list[Extremum] = []
    if has_continuous_model(plant):
        w = plant.E @ plant.d
        steps = max(1, math.ceil(t_end / (plant.ts / 20) - 1e-9))
        h = t_end / steps
        xs = affine_grid(plant.A, w, x0, h, steps)
    else:
        w = plant.Ed @ plant.d
        steps, h = plant.steps, plant.ts
        xs = np.empty((steps + 1, n))
        xs[0] = x0
        for k in range(steps):
            xs[k + 1] = plant.Ad @ xs[k] + w
    for name, sig in plant.signals.items():
        y = xs @ sig.c + sig.offset
        k = int(np.argmax(np.abs(y)))
        t, v = k * h, float(y[k])
        if has_continuous_model(plant) and 0 < k < steps:
            sign = 1.0 if v >= 0 else -1.0

            def neg_mag(tt: float, c: Array = sig.c, s: float = sign, off: float = sig.offset) -> float:
                return -s * (float(c @ affine_state(plant.A, w, x0, tt)) + off)

            res = scipy.optimize.minimize_scalar(
                neg_mag, bounds=((k - 1) * h, (k + 1) * h), method="bounded", options={"xatol": 1e-10}
            )
            if -res.fun >= abs(v):
                t, v = float(res.x), float(-res.fun * sign)
        settle = None if xss is None else float(xss @ sig.c + sig.offset)
        out.append(Extremum(signal=name, unit=sig.unit, value=v, time=t, settling=settle))
    return out
