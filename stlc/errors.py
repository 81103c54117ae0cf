"""The package's one exception hierarchy; each error knows where it points."""

from __future__ import annotations

from stlc.source import Diagnostic, Source


class StlcError(Exception):
    """Root of every error stlc raises on purpose."""

    exit_code = 2


class SpecError(StlcError, ValueError):
    """A spec that cannot be parsed or lowered; carries every diagnostic found."""

    def __init__(self, diagnostics: tuple[Diagnostic, ...] | list[Diagnostic], source: Source | None = None):
        self.diagnostics = tuple(diagnostics)
        self.source = source
        super().__init__(self.render())

    def render(self) -> str:
        return "\n".join(d.render(self.source) for d in self.diagnostics)


class PlantError(StlcError, ValueError):
    """A plant file that is malformed; names the file and the TOML key path."""

    def __init__(self, message: str, *, path: str = "<plant>", key: str = ""):
        self.path = path
        self.key = key
        self.detail = message
        where = f"{path}: {key}" if key else path
        super().__init__(f"{where}: error: {message}")


class TraceError(StlcError, ValueError):
    """A recorded trace that cannot be monitored (missing signal, non-uniform sampling)."""


class ScheduleError(StlcError, ValueError):
    """A schedule file that cannot be read or does not fit the plant."""


class EncodeError(StlcError, ValueError):
    """A formula the MILP encoder cannot express for this plant."""


class SolverError(StlcError, RuntimeError):
    """A backend failed (not: the problem is infeasible, which is a status)."""

    exit_code = 3


class ClusterError(StlcError, RuntimeError):
    """The Dask cluster asked for cannot be reached (an address that is not a scheduler's)."""


class SimulationError(StlcError, RuntimeError):
    """Numerical integration failed; says when and why."""

    exit_code = 3
