"""Solver backends over the MILP IR: MathOpt (HiGHS, SCIP) and CP-SAT, behind one registry."""

from stlc.solve import cpsat as _cpsat  # noqa: F401  (registers "cpsat")
from stlc.solve import mathopt as _mathopt  # noqa: F401  (registers "highs", "scip")
from stlc.solve.base import Progress, SolveResult, Status, backend, backends, register

__all__ = ["Progress", "SolveResult", "Status", "backend", "backends", "register"]
