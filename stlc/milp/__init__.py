"""The solver-neutral MILP intermediate representation and its text dump."""

from stlc.milp.dump import dump
from stlc.milp.ir import Lit, Model, ModelStats, Origin, Row, Var, VarKind

__all__ = ["Lit", "Model", "ModelStats", "Origin", "Row", "Var", "VarKind", "dump"]
