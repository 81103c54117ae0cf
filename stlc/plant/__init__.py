"""Plants: TOML plant files, the AFR microgrid model, discretisation and model reduction."""

from typing import Any

from stlc.plant.model import Input, LinearPlant, Signal, simulate

__all__ = ["Input", "LinearPlant", "Signal", "build_plant", "load_plant", "loads_plant", "simulate"]


def __getattr__(name: str) -> Any:
    # The loader pulls in the TOML schema and every plant kind; importing it on first use keeps
    # `stlc --help`, `stlc lint` and `stlc monitor` quick.
    if name in ("build_plant", "load_plant", "loads_plant"):
        from stlc.plant import load

        return getattr(load, name)
    raise AttributeError(f"module 'stlc.plant' has no attribute {name!r}")
