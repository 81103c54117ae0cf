"""stlc.solve.mathopt hands MathOpt an empty SolverInitializerProto of its own making instead of
importing ortools.math_opt.python.init_arguments for it (issue 19, start-up): the two protos
must stay the same, or the backend would initialise its solvers differently."""

from __future__ import annotations

from ortools.math_opt import parameters_pb2
from ortools.math_opt.python import init_arguments


def test_the_empty_initialiser_is_what_the_python_api_would_send():
    ours = parameters_pb2.SolverInitializerProto()
    theirs = init_arguments.StreamableSolverInitArguments().to_proto()
    assert ours == theirs
    assert ours.SerializeToString(deterministic=True) == theirs.SerializeToString(deterministic=True)
