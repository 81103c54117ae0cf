"""Parsed specs from the cache folder (stlc.dsl.ast_cache): a hit is the parser's own tree, spans,
comments and path included; a corrupt, truncated, foreign or stale file, or no cache folder,
means a parse, never a wrong tree or an error; a spec seen before costs no lark import."""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from stlc import diskcache
from stlc.dsl import ast_cache
from stlc.dsl.parse import parse_spec
from stlc.errors import SpecError

ROOT = Path(__file__).resolve().parents[2]
SPECS = sorted((ROOT / "specs").glob("*.stl"))
TEXTS = [
    "param fc = 0.4 Hz  # a comment\nrequirement nadir: always |df| <= fc\n",
    "set rounding = nearest\n# first\nrequirement r: always[0, 1 s] (df >= -0.5 Hz -> eventually[0, 200 ms] |df| <= 0.1 Hz)  # second\n",
    "requirement a: wtg1.on(-20 ms) or not (df(-500 ms) <= -0.2 Hz and -0.0 <= rocof)\n",
]


def same(a: object, b: object, where: str = "tree") -> None:
    """a and b are the same tree: the same types and every field equal, spans and the fields
    equality leaves out (compare=False) included, floats to the bit."""
    assert type(a) is type(b), (where, type(a), type(b))
    if dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, tuple | list):
        assert len(a) == len(b), where  # type: ignore[arg-type]
        for i, (x, y) in enumerate(zip(a, b)):  # type: ignore[call-overload]
            same(x, y, f"{where}[{i}]")
    elif isinstance(a, float):
        assert a.hex() == b.hex(), where  # type: ignore[attr-defined]
    else:
        assert a == b, (where, a, b)


@pytest.fixture
def cache_dir(tmp_path, monkeypatch):
    where = tmp_path / "cache"
    monkeypatch.setenv("STLC_CACHE_DIR", str(where))
    monkeypatch.setitem(ast_cache.stats, "stored", 0)  # what this "process" has stored
    ast_cache._table.cache_clear()
    yield where
    ast_cache._table.cache_clear()


def restart() -> None:
    """What a new process sees: the table written, then read again from the file."""
    table = ast_cache._table()
    assert table is not None and table.save()
    ast_cache._table.cache_clear()


def the_file(cache_dir: Path) -> Path:
    (found,) = cache_dir.glob("ast-*.marshal")
    return found


@pytest.mark.parametrize("text", [p.read_text(encoding="utf-8") for p in SPECS] + TEXTS)
def test_a_hit_is_the_parsers_own_tree(cache_dir, text):
    first = ast_cache.parse_spec(text, path="a.stl")
    same(first, parse_spec(text, path="a.stl"))
    restart()
    assert ast_cache.load(text, "b.stl") is not None  # a hit
    again = ast_cache.parse_spec(text, path="b.stl")
    same(again, parse_spec(text, path="b.stl"))  # the path is the caller's, as the parser sets it
    assert again.path == "b.stl"


def test_only_what_parses_is_kept_and_errors_are_the_parsers(cache_dir):
    bad = "requirement r: always |df| <= 0.5 Hz and\n"
    with pytest.raises(SpecError) as one:
        ast_cache.parse_spec(bad, path="x.stl")
    with pytest.raises(SpecError) as direct:
        parse_spec(bad, path="x.stl")
    assert one.value.diagnostics == direct.value.diagnostics
    assert ast_cache.load(bad) is None
    restart()
    table = ast_cache._table()
    assert table is not None and table._read() == {}  # nothing was put


def _stored(cache_dir: Path) -> tuple[Path, str]:
    ast_cache.parse_spec(TEXTS[0])
    restart()
    return the_file(cache_dir), TEXTS[0]


@pytest.mark.parametrize("damage", ["truncated", "flipped", "garbage", "empty"])
def test_a_damaged_file_means_a_parse(cache_dir, damage):
    path, text = _stored(cache_dir)
    data = path.read_bytes()
    path.write_bytes({"truncated": data[: len(data) // 2], "flipped": data[:-5] + bytes([data[-5] ^ 1]) + data[-4:],
                      "garbage": os.urandom(len(data)), "empty": b""}[damage])
    assert ast_cache.load(text) is None
    same(ast_cache.parse_spec(text), parse_spec(text))


def test_an_entry_naming_anything_but_the_ast_is_refused(cache_dir):
    """A whole file (right key, right check sum) whose entry names another class: not unpickled."""
    path, text = _stored(cache_dir)
    k = ast_cache.key()
    assert k is not None
    for foreign in (pickle.dumps((os.getcwd, ())), pickle.dumps(((Path("x"),), ())), b"not a pickle",
                    pickle.dumps(("not a tuple", ()))):
        assert diskcache.write_at(path, k, __import__("marshal").dumps({text: foreign}))
        ast_cache._table.cache_clear()
        assert ast_cache.load(text) is None
        same(ast_cache.parse_spec(text), parse_spec(text))


def test_another_keys_file_is_not_read(cache_dir, monkeypatch):
    path, text = _stored(cache_dir)
    k = ast_cache.key()
    assert k is not None
    # the same file name under another key (a colliding prefix, another Python): not read
    data = path.read_bytes()
    path.write_bytes(data.replace(k.encode(), ("0" * len(k)).encode(), 1))
    ast_cache._table.cache_clear()
    assert ast_cache.load(text) is None


def test_the_key_is_every_source_the_grammar_and_lark(tmp_path, monkeypatch):
    """A change to any file a parse depends on is another key (another file): a stale tree is never read."""
    base = ast_cache.key()
    assert base is not None
    copies = []
    for i, f in enumerate(ast_cache.sources()):
        copy = tmp_path / str(i) / Path(f).name
        copy.parent.mkdir()
        copy.write_bytes(Path(f).read_bytes())
        copies.append(str(copy))
    monkeypatch.setattr(ast_cache, "sources", lambda: copies)
    ast_cache.key.cache_clear()
    try:
        assert ast_cache.key() == base
        for copy in map(Path, copies):
            data = copy.read_bytes()
            copy.write_bytes(data + b" ")
            ast_cache.key.cache_clear()
            assert ast_cache.key() != base, copy
            copy.write_bytes(data)
        lark_init = ast_cache._lark_init()
        assert lark_init is not None and Path(lark_init).parent.name == "lark"
        fake = tmp_path / "lark" / "__init__.py"
        fake.parent.mkdir()
        fake.write_bytes(Path(lark_init).read_bytes().replace(b"__version__", b"__version__ = '0.0.1'  #"))
        monkeypatch.setattr(ast_cache, "_lark_init", lambda: str(fake))
        ast_cache.key.cache_clear()
        assert ast_cache.key() != base
    finally:
        ast_cache.key.cache_clear()


def _stlc_imports(module: str) -> set[str]:
    """The stlc modules `module`'s code imports, anywhere in it (a function's imports too)."""
    import ast

    def file_of(name: str) -> Path | None:
        base = ROOT.joinpath(*name.split("."))
        return base.with_suffix(".py") if base.with_suffix(".py").is_file() else (
            base / "__init__.py" if (base / "__init__.py").is_file() else None)

    found: set[str] = set()
    for node in ast.walk(ast.parse(file_of(module).read_text(encoding="utf-8"))):  # type: ignore[union-attr]
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "stlc"}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").split(".")[0] == "stlc":
            for a in node.names:  # `from stlc.dsl import ast` imports the submodule stlc.dsl.ast
                sub = f"{node.module}.{a.name}"
                found.add(sub if file_of(sub) is not None else node.module)  # type: ignore[arg-type]
    return found


def test_the_sources_are_what_the_parser_runs_and_reads():
    """Every stlc module whose code a parse can run (stlc.dsl.parse's imports, followed) is hashed
    into the key, and the grammar is the file the parser reads."""
    from stlc.dsl import grammar

    seen, todo = set(), ["stlc.dsl.parse"]
    while todo:
        name = todo.pop()
        if name not in seen:
            seen.add(name)
            todo.extend(_stlc_imports(name))
    hashed = {Path(f).resolve() for f in ast_cache.sources()}
    plumbing = {"stlc", "stlc.methodcache"}  # the package's start and the dataclasses' method cache
    for name in seen - plumbing:
        path = ROOT.joinpath(*name.split("."))
        path = path.with_suffix(".py") if path.with_suffix(".py").is_file() else path / "__init__.py"
        assert path.resolve() in hashed, name
    assert "stlc.dsl.grammar" in seen and "stlc.dsl.parse_errors" in seen and "stlc.source" in seen
    assert Path(ast_cache.sources()[-1]).read_text(encoding="utf-8") == grammar.grammar_text()


def test_no_cache_folder_means_every_spec_is_parsed(monkeypatch):
    monkeypatch.setenv("STLC_CACHE_DIR", "")
    ast_cache._table.cache_clear()
    try:
        assert ast_cache._table() is None
        same(ast_cache.parse_spec(TEXTS[1]), parse_spec(TEXTS[1]))
        assert ast_cache.load(TEXTS[1]) is None
        assert not ast_cache.store(TEXTS[1], parse_spec(TEXTS[1]))
    finally:
        ast_cache._table.cache_clear()


def test_a_process_keeps_at_most_max_entries_new_trees(cache_dir, monkeypatch):
    """A test run parses thousands of texts: the file (read at every start) stays small."""
    monkeypatch.setattr(ast_cache, "MAX_ENTRIES", 3)
    texts = [f"requirement r{i}: always df <= {i} Hz\n" for i in range(6)]
    for text in texts:
        ast_cache.parse_spec(text)
    restart()
    assert [ast_cache.load(t) is not None for t in texts] == [True] * 3 + [False] * 3


def test_a_spec_seen_before_is_monitored_without_lark(tmp_path):
    """The second `stlc monitor` of a spec reads its tree back: no lark, the same output."""
    t = np.arange(1000) * 0.02
    np.savez(tmp_path / "t.npz", t=t, df=0.4 * np.exp(-t / 2) * np.sin(3 * t))
    (tmp_path / "s.stl").write_text("requirement nadir: always |df| <= 0.5 Hz  # kept\n"
                                    "requirement rec: always (|df| >= 0.45 Hz -> eventually[0, 1 s] |df| <= 0.45 Hz)\n")
    probe = ("import json, sys\nsys.argv = ['stlc', 'monitor', 's.stl', 't.npz', '--json']\nfrom stlc.cli import main\n"
             "try:\n    main()\nexcept SystemExit as exc:\n    assert not exc.code, exc.code\n"
             "print('@@', json.dumps('lark' in sys.modules))")
    env = dict(os.environ, STLC_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=str(ROOT))
    runs = [subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=tmp_path, env=env,
                           timeout=120) for _ in range(2)]
    for r in runs:
        assert r.returncode == 0, r.stderr
    outs = [r.stdout.rpartition("@@")[0] for r in runs]
    lark = [json.loads(r.stdout.rpartition("@@")[2]) for r in runs]
    assert lark == [True, False]
    assert outs[0] == outs[1] and json.loads(outs[0])["nadir"]["satisfied"]
