"""Shared fixtures of the report tests: a plant with many WTGs, and verifications to draw."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PLANT = ROOT / "plants" / "microgrid.toml"


def many_wtg_plant(tmp_path: Path, n: int) -> Path:
    """plants/microgrid.toml with its first WTG repeated `n` times (wtg1 .. wtgN)."""
    src = PLANT.read_text(encoding="utf-8")
    start, end = src.index("[[wtg]]"), src.index("[contingency]")
    one = src[start:src.index("[[wtg]]", start + 1)]
    wtgs = "".join(one.replace('name = "wtg1"', f'name = "wtg{i}"') for i in range(1, n + 1))
    path = tmp_path / f"microgrid{n}.toml"
    path.write_text(src[:start] + wtgs + src[end:], encoding="utf-8")
    return path


@pytest.fixture
def plant50(tmp_path: Path) -> Path:
    return many_wtg_plant(tmp_path, 50)
