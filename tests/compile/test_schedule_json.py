"""schedule.json: the keys the issue names, a faithful round trip, clear errors."""

from __future__ import annotations

import json

import pytest
from stlc_fixtures import afr_plant, paper_spec

from stlc.errors import ScheduleError
from stlc.pipeline.compiler import compile_schedule
from stlc.schedule import read_schedule, to_json, write_schedule

KEYS = {"status", "objective", "effort", "startups", "ts", "horizon", "inputs", "signals", "robustness",
        "solver", "model", "spec", "plant", "margins"}


@pytest.fixture(scope="module")
def schedule():
    return compile_schedule(paper_spec(tls=False), afr_plant(horizon=2.0)).schedule


def test_keys_and_shapes(schedule, tmp_path):
    path = tmp_path / "s.json"
    write_schedule(path, schedule)
    data = json.loads(path.read_text())
    assert KEYS <= set(data)
    assert data["status"] == "optimal"
    assert set(data["inputs"]) == {"wtg1.on", "wtg2.on"}
    assert all(len(v) == 100 for v in data["inputs"].values())
    assert all(len(v) == 101 for v in data["signals"].values())
    assert set(data["solver"]) >= {"name", "time_s", "gap"}
    assert set(data["model"]) >= {"variables", "binaries", "constraints"}
    assert set(data["spec"]) >= {"path", "sha256", "params"} and set(data["plant"]) >= {"path", "sha256", "overrides"}


def test_round_trip(schedule, tmp_path):
    path = tmp_path / "s.json"
    write_schedule(path, schedule)
    back = read_schedule(path)
    assert back == schedule
    assert to_json(back) == to_json(schedule)


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d.pop("inputs"), "inputs: error: missing"),
    (lambda d: d.update(status="great"), "status: error"),
    (lambda d: d["inputs"].update({"wtg1.on": [0, 2]}), "inputs.wtg1.on"),
    (lambda d: d.update(ts=-1), "ts: error"),
])
def test_malformed_files_name_the_key(schedule, tmp_path, mutate, message):
    data = json.loads(to_json(schedule))
    mutate(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ScheduleError, match=message.replace(".", r"\.")):
        read_schedule(path)


def test_not_json(tmp_path):
    path = tmp_path / "bad.json"
    path.write_text("{\n  oops")
    with pytest.raises(ScheduleError, match=r"bad\.json:2:3: error: not valid JSON"):
        read_schedule(path)


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["plant"].update(overrides=["dg.tau=1"]), "plant.overrides: error: expected an object, got a list"),
    (lambda d: d["spec"].update(path=3), "spec.path: error: expected a string, got a number"),
    (lambda d: d.update(ts=float("nan")), "ts: error: expected a finite number"),
    (lambda d: d.update(horizon=float("nan")), "horizon: error: expected a finite number"),
    (lambda d: d.update(ts=True), "ts: error: expected a number, got a boolean"),
    (lambda d: d.update(effort="x"), "effort: error: expected a non-negative integer, got a string"),
    (lambda d: d["margins"].update(phi="big"), "margins.phi: error: expected a number"),
    (lambda d: d["robustness"].update(phi=[1]), "robustness.phi: error: expected a number"),
    (lambda d: d["signals"].update(df=["a"]), r"signals.df[0]: error: expected a number"),
    (lambda d: d["signals"].update(df=3), "signals.df: error: expected a list of numbers"),
    (lambda d: d.update(owners=[]), "owners: error: expected an object"),
])
def test_wrong_types_give_the_key_path_once(schedule, tmp_path, mutate, message):
    data = json.loads(to_json(schedule))
    mutate(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))  # json.dumps writes NaN as NaN, which json.loads accepts
    with pytest.raises(ScheduleError) as info:
        read_schedule(path)
    text = str(info.value)
    assert text.startswith(f"{path}: ") and message in text
    assert text.count(str(path)) == 1


def test_not_utf8(tmp_path):
    path = tmp_path / "bad.json"
    path.write_bytes(b'{"status": "\xff\xfe"}')
    with pytest.raises(ScheduleError, match=r"bad\.json: error: not UTF-8"):
        read_schedule(path)
