"""The parser's on-disk cache (stlc.dsl.parser_cache): keyed by what the tables depend on, written
atomically, and never a reason for a start-up to fail (unwritable folder, corrupt file)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from stlc.dsl import grammar, lexer_cache, parser_cache
from stlc.dsl.parse import parse_spec

ROOT = Path(__file__).resolve().parents[2]
SPEC = "param fc = 0.4 Hz  # a comment\nrequirement nadir: always |df| <= fc\n"


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    where = tmp_path / "cache"
    monkeypatch.setenv("STLC_CACHE_DIR", str(where))
    return where


def fresh_parser():
    """grammar.parser() without its in-process memo: what a new process does."""
    return grammar.parser.__wrapped__()


def the_key() -> str:
    return parser_cache.key(grammar.grammar_text(), repr(sorted(grammar._OPTIONS.items())) + " lexer_callbacks=COMMENT")


def test_the_key_is_the_grammar_the_options_and_the_versions(monkeypatch):
    text = grammar.grammar_text()
    base = parser_cache.key(text, "o")
    assert parser_cache.key(text, "o") == base
    assert parser_cache.key(text + "\n// changed\n", "o") != base
    assert parser_cache.key(text, "o2") != base
    monkeypatch.setattr(parser_cache, "LARK_VERSION", "0.0.1")
    assert parser_cache.key(text, "o") != base


def test_a_start_writes_the_tables_and_the_next_loads_them(cache_dir):
    p = fresh_parser()
    files = list(cache_dir.iterdir())
    assert [f.name for f in files] == [f"parser-{the_key()[:40]}.graph.pickle"]
    assert files[0].read_bytes().startswith(parser_cache.MAGIC + the_key().encode() + b"\n")
    assert oct(cache_dir.stat().st_mode & 0o777) == oct(0o700)
    loaded = parser_cache.load(the_key())
    assert loaded is not None
    text = "requirement r: always[0, 1 s] df <= 0.5 Hz  # kept\n"
    assert loaded.parse(text) == p.parse(text)
    # the loaded parser is the one a second start uses, and it still hands comments to `stlc fmt`
    assert fresh_parser().parse(text) == p.parse(text)
    assert [c.text for c in parse_spec(SPEC).comments] == ["# a comment"]


@pytest.mark.parametrize("damage", ["garbage", "truncated", "other key", "empty"])
def test_a_corrupt_cache_file_is_ignored_and_replaced(cache_dir, damage):
    fresh_parser()
    (path,) = cache_dir.iterdir()
    good = path.read_bytes()
    header = parser_cache.MAGIC + the_key().encode() + b"\n"
    damaged = {"garbage": header + b"\x80\x05not a pickle at all",
                      "truncated": good[: len(good) // 2],
                      "other key": parser_cache.MAGIC + b"0" * 64 + b"\n" + good[len(header):],
                      "empty": b""}[damage]
    path.write_bytes(damaged)
    assert parser_cache.load(the_key()) is None
    p = fresh_parser()  # builds it again
    assert p.parse(SPEC) is not None
    assert path.read_bytes() != damaged and parser_cache.load(the_key()) is not None  # and stores a good one


def test_an_unwritable_cache_folder_still_parses(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    monkeypatch.setenv("STLC_CACHE_DIR", str(blocker / "cache"))  # mkdir fails, even for root
    assert parser_cache.store(the_key(), fresh_parser()) is None
    assert fresh_parser().parse(SPEC) is not None
    assert blocker.read_text() == "not a folder"


def test_a_failed_write_leaves_the_old_file_and_no_temporary(cache_dir, monkeypatch):
    fresh_parser()
    (path,) = cache_dir.iterdir()
    good = path.read_bytes()
    real_fdopen = os.fdopen

    class HalfWritten:
        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.fh.close()

        def write(self, data):
            self.fh.write(data[: len(data) // 2])
            raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "fdopen", lambda fd, mode: HalfWritten(real_fdopen(fd, mode)))
    assert parser_cache.store(the_key(), fresh_parser()) is None
    assert list(cache_dir.iterdir()) == [path]  # the temporary file is gone
    assert path.read_bytes() == good  # readers never saw half a file


def test_the_stored_parser_parses_and_fails_as_lark_s_loaded_parser(cache_dir):
    """What a start unpickles is the parser Lark.load gives, object for object where it matters:
    the parse table's actions are lark's own Shift and Reduce (tested by identity), the lexers
    hold the `re` module, and every spec and every syntax error comes out the same."""
    import io
    import re

    from lark import Lark
    from lark.parsers.lalr_analysis import Reduce, Shift

    built = fresh_parser()
    saved = io.BytesIO()
    built.save(saved)
    saved.seek(0)
    lark_loaded = Lark.load(saved)
    ours = parser_cache.load(the_key())
    assert ours is not None and ours is not built
    table = ours.parser.parser.parser.parse_table
    actions = [action for state in table.states.values() for action, _ in state.values()]
    assert len(actions) > 1000 and all(a is Shift or a is Reduce for a in actions)
    lexers = [*ours.parser.lexer.lexers.values(), ours.parser.lexer.root_lexer]
    assert all(lx.re is re or lx.re is lexer_cache.PATTERNS for lx in lexers)
    texts = [p.read_text(encoding="utf-8") for p in sorted((ROOT / "specs").glob("*.stl"))]
    texts += [SPEC, "requirement r: always[0, 1 s] df <= 0.5 Hz  # kept\n"]
    for text in texts:
        assert ours.parse(text) == lark_loaded.parse(text)
    for bad in ("requirement r: always |df| <= 0.5 Hz )\n", "requirement : x\n", "param = 3\n",
                "requirement r: \u00a7\n", "requirement r: always df <=\n", "requirement r: eventually[0, 1 s df\n"):
        got = []
        for p in (lark_loaded, ours):
            with pytest.raises(Exception) as exc:  # noqa: PT011 - lark's own exception, compared below
                p.parse(bad)
            got.append((type(exc.value).__name__, str(exc.value), sorted(getattr(exc.value, "expected", ()) or ())))
        assert got[0] == got[1], bad


def test_an_empty_cache_dir_setting_turns_the_cache_off(tmp_path, monkeypatch):
    monkeypatch.setenv("STLC_CACHE_DIR", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    monkeypatch.setenv("HOME", str(tmp_path))
    assert parser_cache.folder() is None
    assert fresh_parser().parse(SPEC) is not None
    assert list(tmp_path.iterdir()) == []


def test_the_default_folder_is_the_users_cache(monkeypatch, tmp_path):
    monkeypatch.delenv("STLC_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert parser_cache.folder() == tmp_path / "xdg" / "stlc"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert parser_cache.folder() == tmp_path / "home" / ".cache" / "stlc"


@pytest.mark.parametrize("state", ["corrupt", "unwritable"])
def test_the_cli_works_whatever_the_cache(tmp_path, state):
    spec = tmp_path / "s.stl"
    spec.write_text(SPEC)
    if state == "corrupt":
        where = tmp_path / "cache"
        where.mkdir()
        (where / f"parser-{the_key()[:40]}.graph.pickle").write_bytes(b"junk")
    else:
        (tmp_path / "file").write_text("")
        where = tmp_path / "file" / "cache"
    env = dict(os.environ, STLC_CACHE_DIR=str(where), PYTHONPATH=str(ROOT))
    res = subprocess.run([sys.executable, "-m", "stlc", "lint", str(spec)], capture_output=True, text=True,
                         env=env, timeout=120)
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr and "ok" in res.stdout
