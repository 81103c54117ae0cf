"""The lexer's compiled patterns from the cache folder (stlc.dsl.lexer_cache): every pattern the
grammar's lexers compile is equal to re's (code and all), with or without a stored entry, and a
bad entry means re.compile, never a failure or a different pattern."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from lark import Lark

from stlc import diskcache
from stlc.dsl import grammar, lexer_cache

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def fresh_table(tmp_path, monkeypatch):
    """An empty table in a cache folder of the test's own, and a memo that knows nothing."""
    monkeypatch.setenv("STLC_CACHE_DIR", str(tmp_path))
    table = diskcache.Table(lexer_cache.table.name, lexer_cache.key(), lexer_cache.MAX_ENTRIES)
    monkeypatch.setattr(lexer_cache, "table", table)
    monkeypatch.setattr(lexer_cache.PATTERNS, "_memo", {})
    return table


def unattached():
    """The grammar's parser with its lexers on `re`, as lark makes it."""
    return Lark(grammar.grammar_text(), lexer_callbacks={"COMMENT": grammar._on_comment}, **grammar._OPTIONS)


def every_lexer_pattern() -> set[tuple[str, int]]:
    """What the grammar's per-state lexers ask `re` for when each builds its scanner."""
    asked: set[tuple[str, int]] = set()

    class Recorder:
        error = re.error

        def compile(self, pattern, flags=0):
            asked.add((pattern, flags))
            return re.compile(pattern, flags)

        def match(self, pattern, string, flags=0):
            return self.compile(pattern, flags).match(string)

    lexer = unattached().parser.lexer
    for basic in [*lexer.lexers.values(), lexer.root_lexer]:
        basic.re, basic._scanner = Recorder(), None
        assert basic.scanner is not None
    return asked


def test_every_pattern_is_re_s_from_a_miss_and_from_a_stored_entry(fresh_table):
    patterns = every_lexer_pattern()
    assert len(patterns) > 30  # the per-state alternations and each terminal's own pattern
    for p, f in patterns:
        assert lexer_cache.PATTERNS.compile(p, f) == re.compile(p, f)
    assert lexer_cache.stats["misses"] >= len(patterns)
    assert fresh_table.save()
    # a new process: the entries come from the file, and build the same patterns
    stored = diskcache.Table(fresh_table.name, fresh_table.key, lexer_cache.MAX_ENTRIES)
    lexer_cache.table = stored
    lexer_cache.PATTERNS._memo.clear()
    hits = lexer_cache.stats["hits"]
    for p, f in patterns:
        assert lexer_cache.PATTERNS.compile(p, f) == re.compile(p, f)
    assert lexer_cache.stats["hits"] - hits == len(patterns)


def test_an_entry_the_engine_rejects_means_re_compile(fresh_table):
    p = r"(?P<NUMBER>[0-9]+(\.[0-9]+)?)|(?P<NAME>[a-z_]+)"
    fresh_table.put((p, 0), (32, [999, 1, 2, 3], 2, {"NUMBER": 1, "NAME": 3}, (None, "NUMBER", None, "NAME")))
    fresh_table.put(("a+", 0), ("not", "a", "tuple", "of", "code"))
    assert lexer_cache.PATTERNS.compile(p) == re.compile(p)
    assert lexer_cache.PATTERNS.compile("a+") == re.compile("a+")
    assert lexer_cache.PATTERNS.match("a+", "aaa").group(0) == "aaa"
    assert fresh_table.get((p, 0))[1][0] != 999  # and the entry was mended
    with pytest.raises(re.error):
        lexer_cache.PATTERNS.compile("(unclosed")  # an invalid pattern fails as re's does


def test_the_parser_with_the_cache_parses_and_fails_as_lark_does(fresh_table):
    plain, cached = unattached(), unattached()
    assert lexer_cache.attach(cached) > 5
    assert lexer_cache.attach(cached) == 0  # once; nothing else is touched
    assert lexer_cache.attach(object()) == 0
    texts = [p.read_text(encoding="utf-8") for p in sorted((ROOT / "specs").glob("*.stl"))]
    assert len(texts) >= 3
    for text in texts:
        assert cached.parse(text) == plain.parse(text)
    for bad in ("requirement r: always |df| <= 0.5 Hz )\n", "requirement : x\n", "param = 3\n", "requirement r: §\n"):
        errors = []
        for p in (plain, cached):
            try:
                p.parse(bad)
                errors.append(None)
            except Exception as exc:  # noqa: BLE001 - lark's own exception, compared as text
                errors.append((type(exc).__name__, str(exc)))
        assert errors[0] == errors[1] and errors[0] is not None, bad


def test_a_second_start_compiles_no_lexer_pattern_and_reports_the_same(tmp_path):
    spec = tmp_path / "s.stl"
    spec.write_text("requirement nadir: always |df| <= 0.5 Hz\nrequirement r: always (df >= 0.45 Hz -> "
                    "eventually[0, 1 s] df <= 0.4 Hz)\nrequirement bad: always df <= ) 0.5 Hz\n")
    probe = ("import json, sys\nfrom stlc.dsl import lexer_cache\nfrom stlc.dsl.parse import parse_spec\n"
             "try:\n    parse_spec(open(sys.argv[1]).read(), path=sys.argv[1])\n    msg = None\n"
             "except Exception as exc:\n    msg = str(exc)\nprint(json.dumps([lexer_cache.stats, msg]))\n")
    env = dict(os.environ, STLC_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=str(ROOT))
    runs = []
    for _ in range(2):
        res = subprocess.run([sys.executable, "-c", probe, str(spec)], capture_output=True, text=True, env=env,
                             timeout=120)
        assert res.returncode == 0, res.stderr
        runs.append(json.loads(res.stdout))
    (first, msg1), (second, msg2) = runs
    assert first["misses"] > 5 and second == {"hits": first["misses"] + first["hits"], "misses": 0}
    assert msg1 == msg2 and msg1 is not None and "s.stl:3" in msg1

