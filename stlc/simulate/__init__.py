"""Simulation models for verification: the model protocol, the nonlinear microgrid, the AFR adapter.

The models load their modules on first use: every compile re-checks its schedule through
stlc.simulate.base (the protocol and the sample grid), and importing the package must not
import the nonlinear microgrid's equations and integrator with it (a compile without --verify
runs neither).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from stlc.simulate.afr import AfrModel
    from stlc.simulate.base import Model, SimResult
    from stlc.simulate.microgrid import NonlinearMicrogrid

__all__ = ["AfrModel", "Model", "NonlinearMicrogrid", "SimResult", "make_model"]

_WHERE = {"AfrModel": "stlc.simulate.afr", "Model": "stlc.simulate.base", "SimResult": "stlc.simulate.base",
          "NonlinearMicrogrid": "stlc.simulate.microgrid"}


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'stlc.simulate' has no attribute {name!r}")
    value = getattr(importlib.import_module(_WHERE[name]), name)
    globals()[name] = value
    return value


def make_model(kind: str, plant, **kwargs):  # type: ignore[no-untyped-def]
    """The model named `kind` ("nonlinear" or "afr") for a loaded plant."""
    if kind == "nonlinear":
        from stlc.simulate.microgrid import NonlinearMicrogrid

        return NonlinearMicrogrid(plant, **kwargs)
    if kind == "afr":
        from stlc.simulate.afr import AfrModel

        return AfrModel(plant, **kwargs)
    raise ValueError(f"unknown model {kind!r} (expected 'nonlinear' or 'afr')")
