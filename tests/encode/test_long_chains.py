"""Long flat chains (stlc.dsl.chains) through the encoder: on small random plants, a spec whose
requirement is a run of 65 to 200 `and` / `or` operands (or a comparison of a long sum) has the
brute-force optimum over all schedules (test_bruteforce's check), and a long `and` chain of
per-WTG limits compiles on the microgrid to the schedule of its binding limits alone."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from stlc_fixtures import random_plant

from stlc.dsl import ast, lower_text
from stlc.logic.formula import CoreSpec
from stlc.pipeline import compile as compile_job
from stlc.pipeline.inputs import load_plant, spec_from_text
from tests.encode.test_bruteforce import SIZES, _check_optimum

ROOT = Path(__file__).resolve().parents[2]

_TERMS = [
    "y0 >= {c}", "y1 <= {c}", "eventually[0, 2] y0 >= {c}", "always[1, 2] y1 >= {c}", "not y0(-1 s) >= {c}",
    "|y0 - y1| <= {a}", "(y0 >= {c} until[0, 3] y1 >= {c})", "once[0, 2] y1 <= {c}", "u0", "not u1(-1 s)",
]


@st.composite
def chain_cases(draw):  # type: ignore[no-untyped-def]
    m, T = draw(st.sampled_from(SIZES))
    seed = draw(st.integers(0, 2**31 - 1))
    plant = random_plant(np.random.default_rng(seed), m, T, twins=m >= 2 and draw(st.booleans()))
    n = draw(st.integers(ast.FLAT_CHAIN + 1, 100))
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    kind = draw(st.sampled_from(["and", "or", "sum"]))
    if kind == "sum":
        terms = " + ".join(f"{rng.uniform(-1, 1):.3f} * y{rng.integers(2)}" for _ in range(n))
        body = f"({terms}) / {n} >= {rng.uniform(-0.5, 0.2):.3f}"
    else:
        picks = rng.integers(len(_TERMS), size=n)
        body = f" {kind} ".join(_TERMS[i].format(c=f"{rng.uniform(-1.5, 0.5):.3f}", a=f"{rng.uniform(0.5, 2):.3f}")
                                for i in picks)
    outer = draw(st.sampled_from(["{}", "always ({})", "eventually[0, 2] ({})", "always[0, 3] ({}) or y0 >= 0"]))
    text = f"requirement r: {outer.format(body)}\n"
    core = lower_text(text, ts=plant.ts)
    margin = draw(st.sampled_from([0.0, 0.0, -0.2]))
    return plant, CoreSpec(core.requirements, plant.ts), margin


@settings(max_examples=10, deadline=None)
@given(chain_cases())
def test_long_chains_equal_brute_force(case) -> None:  # type: ignore[no-untyped-def]
    _check_optimum(case)


def test_a_long_chain_of_per_wtg_limits_compiles_on_the_microgrid() -> None:
    """1,000 per-WTG limits in one `and`, two of them binding: the optimum of the binding two."""
    base = (ROOT / "specs/paper_no_tls.stl").read_text()
    terms = [f"wtg{i % 2 + 1}.dwr >= -{0.08 + i * 1e-4:.4f}" for i in range(1000)]
    long = base + "requirement limits: always (" + " and ".join(terms) + ")\n"
    short = base + "requirement limits: always (wtg1.dwr >= -0.08 and wtg2.dwr >= -0.0801)\n"
    plant = load_plant(ROOT / "plants/microgrid.toml")
    outcomes = [compile_job(spec_from_text(text, plant), plant) for text in (long, short)]
    a, b = (o.schedule for o in outcomes)
    assert a is not None and b is not None
    assert a.objective == b.objective
    assert np.array_equal(a.matrix(["wtg1.on", "wtg2.on"]), b.matrix(["wtg1.on", "wtg2.on"]))
    assert a.robustness["limits"] == b.robustness["limits"]
    assert a.objective == 97  # the limits bind: 87 without them (specs/paper_no_tls.stl)
    assert outcomes[0].record.model == outcomes[1].record.model  # the same size: one row per signal and step
