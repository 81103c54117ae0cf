"""Plants: TOML plant files, the AFR microgrid model, discretisation and model reduction."""

from stlc.plant.model import Input, LinearPlant, Signal, simulate

__all__ = ["Input", "LinearPlant", "Signal", "simulate"]
