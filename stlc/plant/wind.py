"""A WTG's operating point from its wind speed: the equilibrium on the turbine's power curve.

The file's ``[wtg.dfig.operating_point]`` (v_wind, P_g) is the calibration point: there the blade
radius R and gear ratio N are calibrated (or checked, when given) so that it is an exact
equilibrium. At another wind speed v, R and N are held fixed and the generated power P_g is the
one at which the turbine's aerodynamic power at the MPPT rotor speed w_r(P_g) equals what the
machine needs (P_g plus its losses):

    k_p(v) c_p(k_lambda(v) w_r(P_g), beta) = T_e(P_g) w_r(P_g)

Below cut-in (the wind cannot cover the losses at any positive P_g on the MPPT curve) and above
the turbine's ``cut_out`` the wind speed is refused, naming the key. Above rated (the equilibrium
P_g would exceed ``rated_power``) P_g is capped at rated and the pitch angle beta is raised until
the turbine gives exactly that (constant pitch over the horizon: the pitch servo is far slower
than the few seconds a schedule covers). docs/plants.md states these decisions.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from stlc.errors import PlantError
from stlc.plant.aero import cp_curve, mppt_speed
from stlc.plant.data import WtgData
from stlc.plant.dfig_params import DfigParams

P_LOW = 1e-4  # pu: the smallest generated power counted as "producing" (below it: below cut-in)
SCAN = 9  # points on (P_LOW, rated] where the power balance is sampled to bracket its root (smooth: few suffice)
BETA_MAX = 45.0  # deg: the largest pitch angle the cap at rated may use
MPPT_RANGE = (0.5, 1.5)  # pu: rotor speeds the MPPT law is used in (as parse_dfig checks)


def _fail(message: str, path: str, key: str) -> PlantError:
    return PlantError(message, path=path, key=key)


def rotor(p: DfigParams) -> tuple[float, float]:
    """(radius m, gear ratio) of the turbine: given, or calibrated at the file's operating point."""
    from stlc.plant.dfig_steady import equilibrium  # the DFIG model, only for a WTG that has one

    if p.radius is not None and p.gear_ratio is not None:
        return p.radius, p.gear_ratio
    tb = equilibrium(p).turbine
    if tb.radius is None or tb.gear_ratio is None:  # only when the WTG base is unknown
        raise _fail("the turbine's radius needs the WTG base (MVA)", p.path, f"{p.key}.turbine")
    return tb.radius, tb.gear_ratio


_CACHE: dict[tuple[DfigParams, float], DfigParams] = {}
CACHE_SIZE = 1024  # operating points remembered: a sweep meets each wind speed at many other settings


def dfig_at_wind(p: DfigParams, v: float, *, path: str, key: str) -> DfigParams:
    """`p` at the equilibrium on its power curve at wind speed `v` (m/s); PlantError at `key`
    below cut-in, above cut-out, or where the machine has no steady state. Remembered per
    (machine, wind speed): the result does not depend on where the table sits in the file."""
    memo = (replace(p, path="", key=""), float(v))
    hit = _CACHE.get(memo)
    if hit is not None:
        return replace(hit, path=p.path, key=p.key)
    out = _solve_at_wind(p, v, path=path, key=key)
    if len(_CACHE) >= CACHE_SIZE:
        _CACHE.pop(next(iter(_CACHE)))
    _CACHE[memo] = out
    return out


def _solve_at_wind(p: DfigParams, v: float, *, path: str, key: str) -> DfigParams:
    from stlc.plant.dfig_steady import electrical_steady_state  # the DFIG model, as in rotor()

    if not (math.isfinite(v) and v > 0):
        raise _fail(f"a wind speed must be a positive number of m/s, got {v!r}", path, key)
    if v > p.cut_out:
        raise _fail(f"{v:g} m/s is above the turbine's cut-out ({p.cut_out:g} m/s, "
                    f"{p.key}.turbine.cut_out): the turbine is shut down there; take the WTG offline "
                    "(online = false) instead", path, key)
    R, N = rotor(p)
    fixed = replace(p, radius=R, gear_ratio=N, v_wind=float(v))
    k_p = 0.5 * p.rho * math.pi * R**2 * v**3 / (p.base_mva * 1e6)  # type: ignore[operator]
    k_lam = p.omega_base / p.pole_pairs * R / (N * v)

    def surplus(P: float, beta: float) -> float:
        """Aerodynamic power minus what the machine needs at P_g = P (pu); NaN: no steady state."""
        el = electrical_steady_state(fixed, P)
        if el is None:
            return math.nan
        return float(k_p * cp_curve(p.cp, k_lam * el.w_r, beta) - el.torque(fixed) * el.w_r)

    rated = p.rated_power
    grid = np.linspace(P_LOW, rated, SCAN)
    vals = np.array([surplus(float(P), p.beta) for P in grid])
    if not np.all(np.isfinite(vals)):
        bad = float(grid[~np.isfinite(vals)][0])
        raise _fail(f"the DFIG has no steady state at P_g = {bad:.4g} pu on the way to rated power "
                    f"({rated:g} pu); check {p.key}.operating_point", path, key)
    if vals[-1] > 0:  # more wind than rated power: cap P_g, pitch to shed the rest
        P, beta = rated, _pitch_for(lambda b: surplus(rated, b), p.beta, v, path, key)
    else:
        if vals[0] <= 0:
            raise _fail(f"{v:g} m/s is below cut-in: the turbine cannot cover the machine's losses at any "
                        f"positive power on its MPPT curve (radius {R:.4g} m, gear ratio {N:.4g}); take the WTG "
                        "offline (online = false) instead", path, key)
        # the highest crossing from surplus to deficit: the MPPT equilibrium (stable: more power slows the rotor)
        k = int(np.flatnonzero((vals[:-1] > 0) & (vals[1:] <= 0))[-1])
        P, beta = _root(lambda x: surplus(x, p.beta), float(grid[k]), float(grid[k + 1])), p.beta
    w_r = float(mppt_speed(p.mppt, p.eta, P))
    if not MPPT_RANGE[0] < w_r < MPPT_RANGE[1]:
        raise _fail(f"at {v:g} m/s the MPPT curve gives rotor speed {w_r:.4f} pu (expected 0.5-1.5)", path, key)
    return replace(fixed, P_g=P, beta=beta)


def _pitch_for(f: Callable[[float], float], beta0: float, v: float, path: str, key: str) -> float:
    """The pitch angle in [beta0, BETA_MAX] at which `f` (the power surplus at rated) is zero."""
    if not f(BETA_MAX) < 0:
        raise _fail(f"at {v:g} m/s even a pitch of {BETA_MAX:g} deg cannot hold the turbine at rated power",
                    path, key)
    return _root(f, beta0, BETA_MAX)


def _root(f: Callable[[float], float], lo: float, hi: float) -> float:
    from scipy.optimize import brentq  # on use, as elsewhere in stlc.plant

    return float(brentq(f, lo, hi, xtol=1e-15, rtol=4 * float(np.finfo(float).eps), maxiter=200))


def wtg_at_wind(w: WtgData, v: float, *, path: str, key: str) -> WtgData:
    """WTG `w` with its operating point set by wind speed `v` (m/s), from its file's DFIG data."""
    if w.reduced is not None:
        raise _fail(f"{w.name}'s AFR model is given in [{w.key}.reduced] (fixed numbers), which a wind speed "
                    "cannot move; give the WTG [wtg.dfig] without [wtg.reduced] (as plants/microgrid_dfig.toml "
                    "does) so that SMA derives it at each operating point", path, key)
    assert w.dfig_file is not None  # a WTG without [wtg.reduced] has [wtg.dfig]
    return replace(w, dfig=dfig_at_wind(w.dfig_file, v, path=path, key=key), wind_speed=float(v))
