"""Solver backends over the MILP IR: MathOpt (HiGHS, SCIP) and CP-SAT, behind one registry.

A backend's module is imported when the backend is first asked for, and registers the real
factory then: CP-SAT's Python module imports pandas (0.5-1 s), so a HiGHS solve, `stlc lint`
and `stlc monitor` must not import it.
"""

import importlib

from stlc.solve.base import Backend, Progress, SolveResult, Status, backend, backends, register

__all__ = ["Progress", "SolveResult", "Status", "backend", "backends", "register"]


def _lazy(name: str, module: str) -> None:
    def factory() -> Backend:
        importlib.import_module(module)  # its register() replaces this factory
        return backend(name)

    register(name, factory)


_lazy("cpsat", "stlc.solve.cpsat")
_lazy("highs", "stlc.solve.mathopt")
_lazy("scip", "stlc.solve.mathopt")
