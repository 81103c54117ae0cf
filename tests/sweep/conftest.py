"""Sweep files for the tests: the paper's spec and microgrid, written into a temporary folder."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SPEC = ROOT / "specs" / "paper.stl"
PLANT = ROOT / "plants" / "microgrid.toml"


@pytest.fixture
def write_sweep(tmp_path: Path):
    """write_sweep(body, name="s.toml") -> the path of a sweep file holding the paper's spec and
    plant (absolute paths) and then `body`."""

    def write(body: str, name: str = "s.toml") -> Path:
        path = tmp_path / name
        path.write_text(f'spec = "{SPEC}"\nplant = "{PLANT}"\n{body}', encoding="utf-8")
        return path

    return write
