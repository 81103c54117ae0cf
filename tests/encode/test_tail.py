"""The encoder past the horizon (issue 18 item 1, docs/semantics.md section 7).

A requirement is judged on the predicted response beyond the schedule's end (inputs off):
the tail's rows are the plant's exact affine map; past the settling time the bounds decide
every predicate, so a long window costs rows bounded by the settling time, not its length.
"""

from __future__ import annotations

import numpy as np
import pytest
from stlc_fixtures import random_plant
from stlc_oracle import all_schedules, batch_signals

from stlc.dsl import lower_text
from stlc.encode import build_model, predict_size
from stlc.encode.affine import PlantAffine
from stlc.encode.analysis import RobustnessBounds
from stlc.logic.formula import Pred
from stlc.pipeline.compiler import compile_schedule
from stlc.pipeline.explain import explain_infeasible
from stlc.pipeline.replay import Prediction, replay
from stlc.plant.load import load_plant
from stlc.solve import Status


@pytest.fixture(scope="module")
def microgrid():
    return load_plant("plants/microgrid.toml")


def _spec(text, plant):
    return lower_text(text, ts=plant.ts)


def test_tail_rows_are_the_plants_response_with_the_inputs_off():
    """Every row past the horizon, under every schedule, is the directly simulated value."""
    plant = random_plant(np.random.default_rng(3), 2, 4)
    E = 11
    aff = PlantAffine(plant, span=E)
    b = all_schedules(2, 4)
    sig = batch_signals(plant, b, E)
    for name in ("y0", "y1"):
        p = Pred(((name, 1.0),), 0.25)
        for i in (0, 5, 77, 255):
            assert aff.value(p, b[i]) == pytest.approx(sig[name][i] + 0.25, abs=1e-12)
        pr = aff.rows(p)  # the exact interval over all schedules, also past the horizon
        vals = sig[name] + 0.25
        assert np.allclose(pr.lo, vals.min(axis=0), atol=1e-12) and np.allclose(pr.hi, vals.max(axis=0), atol=1e-12)


def test_the_vacuous_window_is_infeasible_and_explained(microgrid):
    # before issue 18 this compiled at cost 0: its window lay past the 4 s horizon, empty
    spec = _spec("requirement settle: always[5 s, 10 s] |df| <= 0.3 Hz\n", microgrid)
    res = compile_schedule(spec, microgrid)
    assert res.status is Status.INFEASIBLE
    ex = explain_infeasible(spec, microgrid)
    assert ex.requirements == ["settle"] and ex.windows["settle"][0] == 250  # t = 5 s
    text = ex.render(spec, microgrid.ts)
    assert "t = 5 s" in text and "past the schedule's horizon of 4 s" in text


def _rows(plant, window: str) -> tuple[int, int]:
    spec = _spec(f"requirement sustain: always[0, {window}] df >= -0.5 Hz\n", plant)
    enc = build_model(spec, plant)
    return enc.model.stats().constraints, predict_size(spec, plant).rows


def test_rows_do_not_grow_with_the_window_past_settling(microgrid):
    """30 s and 90 s: the same rows (the tail is decided past settling), and the size the
    budget predicts follows the model, not the window; a window inside the horizon differs."""
    r30, est30 = _rows(microgrid, "30 s")
    r90, est90 = _rows(microgrid, "90 s")
    r4, _ = _rows(microgrid, "4 s")
    assert r30 == r90 and est30 == est90
    assert r30 > r4  # the tail is encoded: the dip after the support ends has rows
    # the bounds past settling: every step decided (no row, no literal could be made there)
    aff = PlantAffine(microgrid, span=4500)
    L, U = RobustnessBounds(aff, end=4500).seq(Pred((("df", 1.0),), 0.5))
    assert (L[1500:] > 1e-3).all()


def test_a_compiled_long_requirement_holds_on_the_predicted_tail(microgrid):
    spec = _spec("requirement nadir: always |df| <= 0.5 Hz\nrequirement sustain: always[0, 30 s] df >= -0.5 Hz\n",
                 microgrid)
    res = compile_schedule(spec, microgrid)
    assert res.status is Status.OPTIMAL
    b = res.schedule.matrix([u.name for u in microgrid.inputs])
    v = replay(spec, microgrid, b, Prediction(microgrid))
    assert v.monitor.requirements["sustain"].verdict == "holds"
    assert v.sim.diagnostics["judged_until"] == pytest.approx(30.0) and len(v.sim.samples["df"]) == 201
    assert res.schedule.robustness["sustain"] == pytest.approx(v.monitor.requirements["sustain"].robustness)
    # and its windows are not cut: on the 4 s alone the same requirement would be judged less
    short = _spec("requirement sustain: always[0, 4 s] df >= -0.5 Hz\n", microgrid)
    assert replay(short, microgrid, b, Prediction(microgrid)).monitor.requirements["sustain"].robustness >= \
        v.monitor.requirements["sustain"].robustness


def test_a_spec_judged_further_than_a_prediction_can_be_is_refused(microgrid):
    # lowered without a plant (no E123), or built by hand: the encoder refuses it before any
    # response is computed (was: numpy's ValueError for 1e300 s, 77 s and 830 MB for 19,000 s)
    from stlc.errors import EncodeError

    for window in ("1e300", "19000"):
        spec = _spec(f"requirement late: eventually[0, {window} s] |df| <= 0.05", microgrid)
        with pytest.raises(EncodeError, match=r"requirement 'late' is judged to step .*at most 100,000 steps"):
            compile_schedule(spec, microgrid)
    ok = _spec("requirement late: eventually[0, 1999 s] |df| <= 0.5", microgrid)  # 99,950 steps: built
    assert predict_size(ok, microgrid).steps == microgrid.steps
