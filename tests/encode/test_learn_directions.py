"""The encoder's floors (stlc.encode.stl.learn) normalise each predicate once, not at every step a
window visits it: the rows are the same, the work is not repeated (case 1: 1,206 calls before)."""

from __future__ import annotations

from pathlib import Path

from stlc.encode.build import build_model
from stlc.encode.stl import learn
from stlc.milp.dump import dump
from stlc.pipeline import load_plant, load_spec

ROOT = Path(__file__).resolve().parents[2]


def test_each_predicate_is_normalised_once(monkeypatch):
    plant = load_plant(ROOT / "plants" / "microgrid.toml")
    spec = load_spec(ROOT / "specs" / "paper_no_tls.stl", plant)
    before = dump(build_model(spec.core, plant.linear).model)
    seen: list[object] = []
    real = learn._direction

    def counted(pred):  # type: ignore[no-untyped-def]
        seen.append(pred)
        return real(pred)

    monkeypatch.setattr(learn, "_direction", counted)
    after = dump(build_model(spec.core, plant.linear).model)
    assert after == before
    assert seen and len(seen) == len({id(p) for p in seen}) <= 20, len(seen)
