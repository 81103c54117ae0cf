"""`stlc plant show --plot`: every signal with every input off and every Boolean input on."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib
import numpy as np
from click.testing import CliRunner

from stlc.cli import main
from stlc.plant import load_plant
from stlc.report.plot import plot_plant_response
from tests.plant.helpers import LINEAR, MICROGRID


def run(*args: object):
    r = CliRunner().invoke(main, [str(a) for a in args])
    assert "Traceback" not in r.output
    return r


def test_plot_is_written_beside_the_tables_and_the_json(tmp_path: Path) -> None:
    fig = tmp_path / "p.png"
    r = run("plant", "show", MICROGRID, "--plot", fig)
    assert r.exit_code == 0, r.output
    assert "Unsupported response" in r.stdout and f"plot written to {fig}" in r.stderr
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    fig.unlink()
    r = run("plant", "show", LINEAR, "--json", "--plot", fig)
    assert r.exit_code == 0, r.output
    json.loads(r.stdout)  # stdout stays JSON only
    assert fig.exists()


def test_bad_plot_paths_are_refused_before_anything_is_shown(tmp_path: Path) -> None:
    r = run("plant", "show", MICROGRID, "--plot", tmp_path / "p.jpg")
    assert r.exit_code == 2 and "must end in .png, .svg or .pdf" in r.stderr and r.stdout == ""
    r = run("plant", "show", MICROGRID, "--plot", MICROGRID / "x.png")
    assert r.exit_code == 2 and "is a file, not a folder" in r.stderr and r.stdout == ""
    r = run("plant", "show", MICROGRID, "--set", "schedule.horizon=1e6", "--plot", tmp_path / "p.png")
    assert r.exit_code == 2 and "schedule.horizon" in r.stderr and r.stdout == ""
    assert not list(tmp_path.iterdir())


def test_every_signal_has_a_panel_with_both_curves(tmp_path: Path) -> None:
    plant = load_plant(MICROGRID)
    responses = {"off": {n: np.zeros(5) for n in plant.signals}, "on": {n: np.ones(5) for n in plant.signals}}
    fig = tmp_path / "p.svg"
    with matplotlib.rc_context({"svg.fonttype": "none"}):  # text stays text, so the test can read it
        plot_plant_response(fig, responses, {n: s.unit for n, s in plant.signals.items()}, ts=0.1)
    svg = fig.read_text(encoding="utf-8")
    for name, sig in plant.signals.items():
        assert f">{name} [{sig.unit}]<" in svg, name
    assert ">off<" in svg and ">on<" in svg
