"""Case 3 as stlc builds it, reduced to arrays: rows on the aggregated counts n(j), settle chain.

Not a benchmark by itself: the other scripts in bench/case3 import `load_case`. Run
`PYTHONPATH=. python bench/case3/problem.py [horizon]` to print the structure it finds.

The reduction reads the IR that `stlc.encode.build_model` returns (same rows, same right-hand
sides, guard band included), so every figure the scripts measure is about the MILP stlc solves:

* every row on the counts is `sum_j A[r, j] n(j) >= lo[r]` (unconditional, or enforced by one
  literal of the settle chain);
* the literals form the monotone chain S(k) => S(k+1) (clause rows), so a schedule picks one
  settle step s* (the first k with S(k) = 1, or "none" past the chain) and the enforced rows
  become unconditional or vacuous;
* cost = effort * sum n + startup * sum_{j>=1} max(0, n(j) - n(j-1)) (layered order, exact).
"""

from __future__ import annotations

import re
import sys
from dataclasses import dataclass

import numpy as np

from stlc.dsl import load_spec
from stlc.encode import build_model
from stlc.plant.load import load_plant


@dataclass
class Case:
    T: int
    cap: int  # n(j) in 0..cap
    effort: float
    startup: float
    A: np.ndarray  # (R, T) coefficient of n(j) in row r
    lo: np.ndarray  # (R,)
    step: np.ndarray  # (R,) the row's time step k
    lit: list  # per row: None (unconditional) or (chain step K, positive?)
    bigm: np.ndarray  # (R,) big-M of enforced rows (0 for unconditional)
    chain: list  # chain steps K, ascending; S(K) literal
    enc: object
    plant: object
    spec: object

    def rows_for(self, s):
        """Row mask for settle step s (S(K) = [K >= s]); s = None: every S false."""
        keep = np.ones(len(self.lo), bool)
        for r, lt in enumerate(self.lit):
            if lt is None:
                continue
            K, pos = lt
            val = s is not None and K >= s
            keep[r] = val if pos else not val
        return keep

    def settle_options(self):
        return list(self.chain) + [None]

    def cost(self, n):
        n = np.asarray(n)
        return float(self.effort * n.sum() + self.startup * np.maximum(n[1:] - n[:-1], 0).sum())


def load_case(eps="-0.015", horizon=None, spec="specs/paper.stl", plant_path="plants/microgrid.toml") -> Case:
    over = {} if horizon is None else {"schedule.horizon": str(horizon)}
    plant = load_plant(plant_path, overrides=over)
    params = {} if eps is None else {"eps": str(eps)}
    core = load_spec(spec, ts=plant.ts, params=params, signal_units={n: s.unit for n, s in plant.signals.items()})
    enc = build_model(core, plant)
    m = enc.model
    T = enc.T
    nidx = {}
    zstep = {}
    for i, v in enumerate(m.vars):
        mt = re.fullmatch(r"n0\[(\d+)\]", v.name)
        if mt:
            nidx[i] = int(mt.group(1))
        mt = re.fullmatch(r"z\d+\.always@(\d+)", v.name)
        if mt:
            zstep[i] = int(mt.group(1))
    assert len(nidx) == T, "expected one aggregated group (n0)"
    A, lo, step, lit, bigm = [], [], [], [], []
    for r in m.rows:
        if r.origin.rule in ("aggregate", "symmetry-layered", "startup"):
            continue
        if r.origin.rule == "clause":  # (not z_a) or z_b with z_b the later step: the chain
            continue
        assert r.origin.rule == "pred", r.origin.rule
        row = np.zeros(T)
        for i, c in zip(r.index, r.coef):
            row[nidx[i]] += c
        A.append(row)
        lo.append(r.lo)
        step.append(r.origin.k)
        bigm.append(r.big_m)
        if r.enforce:
            assert len(r.enforce) == 1
            v, pos = r.enforce[0]
            lit.append((zstep[v], pos))
        else:
            lit.append(None)
    # the clause rows must be exactly the chain z(K) => z(K+1)
    chain = sorted(zstep.values())
    ncl = sum(1 for r in m.rows if r.origin.rule == "clause")
    assert ncl == len(chain) - 1
    cap = 2
    return Case(T, cap, float(plant.effort_weight), float(plant.startup_weight), np.array(A), np.array(lo),
                np.array(step), lit, np.array(bigm), chain, enc, plant, core)


if __name__ == "__main__":
    c = load_case(horizon=sys.argv[1] if len(sys.argv) > 1 else None)
    print("T", c.T, "rows", len(c.lo), "chain", c.chain[0], "..", c.chain[-1], "weights", c.effort, c.startup)
    for s in c.settle_options():
        print("s*", s, "rows", int(c.rows_for(s).sum()))


def row_reach(case: Case, rows) -> tuple:
    """The rows `rows` of the case: (A, lo, last step with a nonzero coefficient per row,
    suffix sums from step k on of the largest and of the smallest contributions the counts
    can still make), what the DP scripts prune with."""
    A = case.A[rows]
    lo = case.lo[rows]
    T, cap = case.T, case.cap
    R = len(lo)
    nz = np.abs(A) > 0
    last = np.where(nz.any(1), T - 1 - np.argmax(nz[:, ::-1], axis=1), -1)
    sufpos = np.zeros((T + 1, R))
    sufneg = np.zeros((T + 1, R))
    sufpos[:T] = np.cumsum((np.maximum(A, 0) * cap)[:, ::-1], axis=1)[:, ::-1].T
    sufneg[:T] = np.cumsum((np.minimum(A, 0) * cap)[:, ::-1], axis=1)[:, ::-1].T
    return A, lo, last, sufpos, sufneg
