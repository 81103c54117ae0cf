"""docs/api.md's examples run as written: every ```python block, in order, in one namespace,
from the repository's root (their asserts are the checks)."""

from __future__ import annotations

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "api.md"


def blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)


def test_the_page_has_examples() -> None:
    found = blocks(PAGE.read_text(encoding="utf-8"))
    assert len(found) >= 6 and all("assert " in b for b in found)  # each example checks what it shows


def test_every_example_runs(monkeypatch, capsys) -> None:
    monkeypatch.chdir(ROOT)
    namespace: dict[str, object] = {"__name__": "api_md"}
    for i, code in enumerate(blocks(PAGE.read_text(encoding="utf-8")), 1):
        try:
            exec(compile(code, f"docs/api.md block {i}", "exec"), namespace)
        except Exception as exc:  # say which block failed
            raise AssertionError(f"docs/api.md block {i} failed: {exc!r}\n{code}") from exc
    assert os.getcwd() == str(ROOT)
