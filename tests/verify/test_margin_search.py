"""The margin search on a model whose mismatch is known: it must find the margin, to tol."""

from __future__ import annotations

from stlc.pipeline.margin import search_margin


def make(error: dict[str, float], infeasible_above: float = 1.0):
    """A fake compiler: the AFR robustness equals the margin; the nonlinear one is lower by `error`."""
    calls = []

    def compile_fn(m):
        calls.append(m)
        if any(v > infeasible_above for v in m.values()):
            return None, None, "infeasible"
        return dict(m), 10 + 100 * sum(m.values()), "optimal"  # cost grows with the margin

    def verify_fn(m):
        return {r: m[r] - error[r] for r in m}

    return compile_fn, verify_fn, calls


def test_finds_the_smallest_margin_within_tol() -> None:
    compile_fn, verify_fn, _ = make({"a": 0.0123, "b": -0.2})
    res = search_margin(["a", "b"], compile_fn, verify_fn, tol=1e-4)
    assert res.found
    assert 0.0123 <= res.margins["a"] <= 0.0123 + 1e-4
    assert res.margins["b"] == 0.0  # b passes untightened: no margin for it
    assert res.base_objective == 10 and res.added_cost is not None and 0 < res.added_cost < 1.3 + 0.02
    assert [s.phase for s in res.steps][:2] == ["start", "tighten"]
    assert res.steps[-1].phase == "bisect" or res.steps[-1].passed


def test_no_margin_needed() -> None:
    compile_fn, verify_fn, calls = make({"a": -0.1})
    res = search_margin(["a"], compile_fn, verify_fn)
    assert res.found and res.margins == {"a": 0.0} and len(calls) == 1


def test_infeasible_when_mismatch_exceeds_what_the_plant_can_do() -> None:
    compile_fn, verify_fn, _ = make({"a": 2.0}, infeasible_above=1.0)
    res = search_margin(["a"], compile_fn, verify_fn)
    assert not res.found and "infeasible" in res.reason
