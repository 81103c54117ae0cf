"""Plants: TOML plant files, the AFR microgrid model, discretisation and model reduction."""

from stlc.plant.load import build_plant, load_plant, loads_plant
from stlc.plant.model import Input, LinearPlant, Signal, simulate

__all__ = ["Input", "LinearPlant", "Signal", "build_plant", "load_plant", "loads_plant", "simulate"]
