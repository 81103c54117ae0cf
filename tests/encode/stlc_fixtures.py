"""Hand-built plants and specs for the compiler tests (independent of the TOML and DSL front ends).

`afr_plant` assembles the paper's eq. (AFR) directly from its printed parameters; `random_plant`
makes small stable linear plants for brute-force comparisons.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from stlc.logic.formula import Always, And, CoreSpec, Eventually, Or, Pred, Requirement
from stlc.plant.model import Input, LinearPlant, Signal


def _zoh(A, B, E, ts):
    n, m, q = A.shape[0], B.shape[1], E.shape[1]
    M = np.zeros((n + m + q, n + m + q))
    M[:n, :n] = A
    M[:n, n : n + m] = B
    M[:n, n + m :] = E
    F = expm(M * ts)
    return F[:n, :n], F[:n, n : n + m], F[:n, n + m :]


def afr_plant(n_wtg: int = 2, horizon: float = 4.0, ts: float = 0.02, *, load_mw: float = 0.7) -> LinearPlant:
    H, tau_d, tau_g, R_D, f, k_d, k_dw = 4.0, 0.1, 0.5, 0.05, 60.0, 0.2, 0.222
    A_rd, B_rd, C_rd, D_rd, u_C = -0.2771, 2.5741, 0.2550, -2.3343, -0.05
    n = 3 + n_wtg
    A = np.zeros((n, n))
    B = np.zeros((n, n_wtg))
    E = np.zeros((n, 1))
    A[0, 1] = f / (2 * H)
    A[1, 1], A[1, 2] = -1 / tau_d, 1 / tau_d
    A[2, 2], A[2, 0] = -1 / tau_g, -1 / (f * R_D * tau_g)
    E[0, 0] = -f / (2 * H)
    for i in range(n_wtg):
        A[0, 3 + i] = f / (2 * H) * k_dw * C_rd
        B[0, i] = f / (2 * H) * k_dw * D_rd
        A[3 + i, 3 + i] = A_rd
        B[3 + i, i] = B_rd
    d = np.array([k_d * load_mw])
    Ad, Bd, Ed = _zoh(A, B, E, ts)
    steps = int(round(horizon / ts))
    states = ("df", "dPm", "dPv") + tuple(f"wtg{i + 1}.dwr" for i in range(n_wtg))
    units = ("Hz", "pu", "pu") + ("Hz",) * n_wtg
    signals = {}
    for j, (s, u) in enumerate(zip(states, units)):
        c = np.zeros(n)
        c[j] = 1.0
        signals[s] = Signal(s, u, c, np.zeros(n_wtg))
    for i in range(n_wtg):
        c = np.zeros(n)
        c[3 + i] = C_rd
        dd = np.zeros(n_wtg)
        dd[i] = D_rd
        signals[f"wtg{i + 1}.dPg"] = Signal(f"wtg{i + 1}.dPg", "pu", c, dd)
    inputs = tuple(Input(f"wtg{i + 1}.on", True, u_C, owner=f"wtg{i + 1}") for i in range(n_wtg))
    return LinearPlant(
        name="afr", states=states, state_units=units, inputs=inputs, A=A, B=B, E=E, d=d,
        Ad=Ad, Bd=Bd, Ed=Ed, x0=np.zeros(n), ts=ts, steps=steps, signals=signals,
        effort_weight=1.0, startup_weight=10.0, identical_groups=(tuple(range(n_wtg)),) if n_wtg > 1 else (),
        path="<afr>",
    )


def absle(sig: str, bound: float) -> And:
    """|sig| <= bound as two predicates."""
    return And((Pred(((sig, -1.0),), bound), Pred(((sig, 1.0),), bound)))


def paper_spec(n_wtg: int = 2, *, tls: bool = True, eps: float = 0.0, ts: float = 0.02) -> CoreSpec:
    reqs = [Requirement("freq_limit", Always(0, None, absle("df", 0.5)))]
    reqs += [Requirement(f"wtg{i + 1}_speed", Always(0, None, absle(f"wtg{i + 1}.dwr", 2.0))) for i in range(n_wtg)]
    if tls:
        fc = 0.45 + eps
        q = absle("df", fc)
        reqs.append(Requirement("recovery", Always(0, None, Or((q, Eventually(0, int(round(1.0 / ts)), Always(0, None, q)))))))
    return CoreSpec(tuple(reqs), ts, path="<paper>")


def random_plant(rng: np.random.Generator, m: int, T: int, n: int = 2, *, twins: bool = False) -> LinearPlant:
    """A small stable plant with m Boolean inputs and signals y0..y{n-1} (y0 has feed-through).

    With `twins`, the last two inputs are exact copies (an identical group, like two WTGs)."""
    A = rng.normal(size=(n, n)) * 0.6
    rad = max(abs(np.linalg.eigvals(A)))
    Ad = A / max(1.0, rad * 1.1)
    Bd = rng.normal(size=(n, m))
    Ed = rng.normal(size=(n, 1)) * 0.5
    signals = {}
    for j in range(n):
        c = np.zeros(n)
        c[j] = 1.0
        dd = rng.normal(size=m) * 0.5 if j == 0 else np.zeros(m)
        signals[f"y{j}"] = Signal(f"y{j}", "", c, dd)
    mags = [float(rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 1.5)) for _ in range(m)]
    if twins:
        Bd[:, m - 1] = Bd[:, m - 2]
        mags[m - 1] = mags[m - 2]
        for sig in signals.values():
            sig.d[m - 1] = sig.d[m - 2]
    inputs = tuple(Input(f"u{i}", True, mags[i], owner=f"u{i}") for i in range(m))
    return LinearPlant(
        name="rand", states=tuple(f"x{j}" for j in range(n)), state_units=("",) * n, inputs=inputs,
        A=Ad, B=Bd, E=Ed, d=np.array([1.0]), Ad=Ad, Bd=Bd, Ed=Ed, x0=rng.normal(size=n) * 0.3,
        ts=1.0, steps=T, signals=signals, effort_weight=1.0, startup_weight=float(rng.choice([0.0, 0.5, 2.0])),
        identical_groups=((m - 2, m - 1),) if twins else (), path="<rand>",
    )
