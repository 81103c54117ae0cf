"""The dataclasses' generated methods from a cache (stlc.methodcache): the same classes and
methods as without it, only stlc's texts stored, and never a reason for a start-up to fail."""

from __future__ import annotations

import dataclasses
import json
import marshal
import os
import subprocess
import sys
from pathlib import Path

import pytest

from stlc import diskcache, methodcache

ROOT = Path(__file__).resolve().parents[1]

# A fresh interpreter imports some of stlc's classes and reports what the cache did, and each
# generated method's code and annotations, to compare with a run that had no cache.
PROBE = """
import builtins, json, sys, dataclasses
import stlc
if sys.argv[1] == "plain":  # stlc's classes made by the builtin exec: no cache at all
    dataclasses.exec = builtins.exec
import stlc.dsl.ast as a, stlc.logic.formula as f, stlc.source as s
from stlc import methodcache
out = {}
for mod in (a, f, s):
    for name, cls in sorted(vars(mod).items()):
        if isinstance(cls, type) and dataclasses.is_dataclass(cls) and cls.__module__ == mod.__name__:
            for meth in ("__init__", "__repr__", "__eq__", "__hash__", "__setattr__", "__delattr__"):
                fn = cls.__dict__.get(meth)
                fn = getattr(fn, "__wrapped__", fn)  # __repr__ is wrapped by reprlib's guard
                code = getattr(fn, "__code__", None)
                if code is not None:
                    out[f"{mod.__name__}.{name}.{meth}"] = [code.co_code.hex(), repr(code.co_consts),
                        code.co_names, code.co_varnames, code.co_filename, code.co_flags,
                        repr(fn.__annotations__), repr(fn.__defaults__), repr(fn.__kwdefaults__), fn.__qualname__]
x = a.Num(1.5, "Hz")
print(json.dumps({"stats": methodcache.stats, "methods": out, "repr": repr(x), "eq": x == a.Num(1.5, "Hz"),
                  "hash": hash(x) == hash(a.Num(1.5, "Hz"))}))
"""


def probe(cache: Path | str, plain: bool = False) -> dict:
    env = dict(os.environ, STLC_CACHE_DIR=str(cache), PYTHONPATH=str(ROOT))
    res = subprocess.run([sys.executable, "-c", PROBE, "plain" if plain else "cached"], capture_output=True, text=True, env=env, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout)


def cache_file(where: Path) -> Path:
    return where / methodcache.table.name


def test_a_second_start_compiles_nothing_and_makes_the_same_methods(tmp_path):
    where = tmp_path / "cache"
    uncached = probe(where, plain=True)
    assert uncached["stats"] == {"hits": 0, "misses": 0} and not where.exists()
    first = probe(where)
    assert first["stats"]["misses"] > 50 and cache_file(where).is_file()
    second = probe(where)
    assert second["stats"] == {"hits": first["stats"]["hits"] + first["stats"]["misses"], "misses": 0}
    assert len(uncached["methods"]) > 100
    for run in (first, second):
        assert run["methods"] == uncached["methods"]
        assert (run["repr"], run["eq"], run["hash"]) == ("Num(value=1.5, unit='Hz')", True, True)


@pytest.mark.parametrize("damage", ["truncate", "flip", "foreign", "garbage"])
def test_a_damaged_file_means_compiling_again(tmp_path, damage):
    where = tmp_path / "cache"
    clean = probe(where)
    path = cache_file(where)
    data = path.read_bytes()
    if damage == "truncate":
        path.write_bytes(data[: len(data) // 2])
    elif damage == "flip":  # one bit of the payload: the checksum no longer matches
        path.write_bytes(data[:-100] + bytes([data[-100] ^ 0x40]) + data[-99:])
    elif damage == "foreign":  # another interpreter's table
        head, rest = data.split(b"\n", 1)
        path.write_bytes(head.replace(b"cpython", b"otherpy") + b"\n" + rest)
    else:
        path.write_bytes(b"\x00" * 64)
    again = probe(where)
    assert again["stats"]["misses"] == clean["stats"]["misses"] and again["methods"] == clean["methods"]
    assert probe(where)["stats"]["misses"] == 0  # and the rebuilt table was written back


def test_a_valid_checksum_over_a_bad_payload_is_ignored(tmp_path, monkeypatch):
    monkeypatch.setenv("STLC_CACHE_DIR", str(tmp_path))
    table = diskcache.Table("t.marshal", "k", 10)
    assert diskcache.write("t.marshal", "k", b"not marshal data")
    assert table.get("a") is None
    assert diskcache.write("t.marshal", "k", marshal.dumps([1, 2]))
    assert diskcache.Table("t.marshal", "k", 10).get("a") is None
    assert diskcache.write("t.marshal", "k", marshal.dumps({"a": 1}))
    assert diskcache.Table("t.marshal", "k", 10).get("a") == 1
    assert diskcache.Table("t.marshal", "other key", 10).get("a") is None


def test_an_unwritable_folder_only_means_no_cache(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("in the way")
    for _ in range(2):
        run = probe(blocker / "cache")  # mkdir fails (even as root): nothing kept, nothing fails
        assert run["stats"]["misses"] > 50
    assert blocker.read_text() == "in the way"


def _point() -> type:
    @dataclasses.dataclass(frozen=True)
    class Point:
        x: int
        y: list[int]

    return Point


def test_other_packages_dataclasses_are_made_as_before_and_not_stored(tmp_path, monkeypatch):
    monkeypatch.setenv("STLC_CACHE_DIR", str(tmp_path))
    methodcache.install()
    assert dataclasses.exec is methodcache._exec  # type: ignore[attr-defined]
    before = dict(methodcache.stats)
    hooked = _point()
    assert methodcache.stats == before  # none of its texts went through the table
    with monkeypatch.context() as m:
        m.delattr(dataclasses, "exec")  # the builtin, as without stlc
        plain = _point()
    for meth in ("__init__", "__repr__", "__eq__", "__hash__", "__setattr__", "__delattr__"):
        got, want = (getattr(getattr(c, meth), "__wrapped__", getattr(c, meth)) for c in (hooked, plain))
        assert got.__code__.co_code == want.__code__.co_code, meth
        assert got.__code__.co_flags == want.__code__.co_flags, meth  # no future flag of ours leaked in
        assert got.__annotations__ == want.__annotations__, meth
    p = hooked(1, [2])
    assert repr(p) == f"{hooked.__qualname__}(x=1, y=[2])"
    assert p == hooked(1, [2]) and p != hooked(1, [3])
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.x = 3
    assert list(tmp_path.iterdir()) == []


def test_the_table_is_cut_to_what_was_used_past_its_bound_and_merged_with_other_writers(tmp_path, monkeypatch):
    monkeypatch.setenv("STLC_CACHE_DIR", str(tmp_path))
    other = diskcache.Table("t.marshal", "k", 3)
    other.put("theirs", 0)
    assert other.save()
    table = diskcache.Table("t.marshal", "k", 3)
    table.put("mine", 1)
    assert table.save()
    assert diskcache.Table("t.marshal", "k", 3)._read() == {"theirs": 0, "mine": 1}  # both kept
    for i in range(3):
        table.put(f"new {i}", i)
    assert table.get("mine") == 1
    assert table.save()  # five entries past a bound of 3: only what this process used stays
    assert diskcache.Table("t.marshal", "k", 3)._read() == {"mine": 1, "new 0": 0, "new 1": 1, "new 2": 2}


def test_a_module_s_part_keeps_the_texts_of_its_classes_as_last_imported(tmp_path, monkeypatch):
    monkeypatch.setenv("STLC_CACHE_DIR", str(tmp_path))
    table = diskcache.Table("m.marshal", "k", 10, autosave=False)
    code = compile("x = 1", "<string>", "exec")
    monkeypatch.setattr(methodcache, "table", table)
    monkeypatch.setattr(methodcache, "_modules", {"stlc.a": {"old field": code, "new field": code},
                                                  "stlc.b": {"untouched": code}})
    monkeypatch.setattr(methodcache, "_used", {"stlc.a": {"new field"}, "stlc.b": {"untouched"}})
    monkeypatch.setattr(methodcache, "_changed", {"stlc.a"})
    assert methodcache.save()
    stored = diskcache.Table("m.marshal", "k", 10)
    assert sorted(methodcache._unpack(stored.get("stlc.a"))) == ["new field"]
    assert stored.get("stlc.b") is None  # a module without misses is not rewritten


def test_a_table_writes_back_where_it_read_whatever_the_folder_is_by_then(tmp_path, monkeypatch):
    # a test's table saved at exit, after its STLC_CACHE_DIR was undone, wrote t.marshal into the
    # user's real cache folder
    monkeypatch.setenv("STLC_CACHE_DIR", str(tmp_path / "first"))
    table = diskcache.Table("t.marshal", "k", 10)
    table.put("a", 1)
    monkeypatch.setenv("STLC_CACHE_DIR", str(tmp_path / "later"))
    assert table.save()
    assert (tmp_path / "first" / "t.marshal").exists() and not (tmp_path / "later").exists()


def test_a_table_of_the_flat_layout_is_neither_read_nor_kept(tmp_path):
    """stlc before the split by module kept every class's {text: code} at the top level of the
    same file, under the same key: those entries were loaded at every start and written back at
    every exit, forever (712 of them, most of a start's cost of the cache). The layout is in the
    file's name now, so the old file is left alone and the table holds modules only."""
    where = tmp_path / "cache"
    where.mkdir()
    flat = {f"def __create_fn__():\n def f{i}(self):\n  return {i}\n return f{i}":
            compile(f"x = {i}", "<string>", "exec") for i in range(200)}
    old = where / f"methods-{sys.implementation.cache_tag}.marshal"
    assert diskcache.write_at(old, methodcache.key(), marshal.dumps(flat))
    before = old.read_bytes()
    probe(where)
    assert old.read_bytes() == before  # another layout's file: not rewritten
    stored = diskcache.Table(methodcache.table.name, methodcache.key(), 10, autosave=False)
    stored.path = where / methodcache.table.name
    entries = stored._read()
    assert entries and all(k.startswith("stlc") and type(v) is bytes for k, v in entries.items()), \
        sorted(entries)[:3]
