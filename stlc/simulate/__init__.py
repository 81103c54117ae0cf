"""Simulation models for verification: the model protocol, the nonlinear microgrid, the AFR adapter."""

from stlc.simulate.afr import AfrModel
from stlc.simulate.base import Model, SimResult
from stlc.simulate.microgrid import NonlinearMicrogrid

__all__ = ["AfrModel", "Model", "NonlinearMicrogrid", "SimResult", "make_model"]


def make_model(kind: str, plant, **kwargs):  # type: ignore[no-untyped-def]
    """The model named `kind` ("nonlinear" or "afr") for a loaded plant."""
    if kind == "nonlinear":
        return NonlinearMicrogrid(plant, **kwargs)
    if kind == "afr":
        return AfrModel(plant, **kwargs)
    raise ValueError(f"unknown model {kind!r} (expected 'nonlinear' or 'afr')")
