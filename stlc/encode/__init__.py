"""STL + linear plant -> MILP IR (affine responses, interval bounds, one-directional encoding)."""

from stlc.encode.build import GUARD, Encoding, build_model, schedule_cost

__all__ = ["GUARD", "Encoding", "build_model", "schedule_cost"]
