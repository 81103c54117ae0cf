"""`python -m stlc` (and the `stlc` command) end with stlc.__main__.run's quick exit: the same
status, output and atexit work as the interpreter's own shutdown, without tearing down every
module (docs/performance.md, start-up). Each case runs in a fresh process: run() ends it."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from stlc.__main__ import GC_THRESHOLD, exit_status

ROOT = Path(__file__).resolve().parents[1]


def stlc(*args: str | Path, env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "stlc", *map(str, args)], capture_output=True, text=True,
                          cwd=ROOT, timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT), **(env or {})})


def test_exit_status_is_the_interpreter_s():
    assert exit_status(None) == 0 and exit_status(0) == 0 and exit_status(2) == 2 and exit_status(True) == 1
    assert exit_status(256) == 0 and exit_status(-1) == 255  # as exit() truncates it


@pytest.mark.parametrize("code, want", [("sys.exit(3)", 3), ("sys.exit('went wrong')", 1), ("return None", 0)])
def test_run_waits_for_threads_runs_atexit_and_flushes(tmp_path, code, want):
    """What the interpreter's shutdown does that can be seen from outside, run() does too."""
    probe = f"""
import atexit, sys, threading, time
import stlc.cli, stlc.__main__
def fake_main():
    def late():
        time.sleep(0.3)
        open({str(tmp_path / "thread")!r}, "w").write("done")
    threading.Thread(target=late).start()  # not a daemon: waited for
    atexit.register(lambda: open({str(tmp_path / "atexit")!r}, "w").write("ran"))
    import gc
    open({str(tmp_path / "gc")!r}, "w").write(repr(gc.get_threshold()))
    sys.stdout.write("x" * 100000)  # buffered: flushed before the end
    {code}
stlc.cli.main = fake_main
stlc.__main__.run()
print("never")
"""
    res = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT, timeout=120,
                         env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert res.returncode == want, res.stderr
    assert res.stdout == "x" * 100000
    assert (tmp_path / "thread").read_text() == "done" and (tmp_path / "atexit").read_text() == "ran"
    assert (tmp_path / "gc").read_text() == repr(GC_THRESHOLD)  # raised before the command
    assert res.stderr == ("went wrong\n" if "went" in code else "")


def test_commands_keep_their_status_output_and_caches(tmp_path):
    from click.testing import CliRunner

    from stlc.cli import main

    spec = ROOT / "specs" / "paper.stl"
    bad = tmp_path / "bad.stl"
    bad.write_text("requirement r: always df <= \n")
    for args, status in ((["fmt", spec], 0), (["lint", bad], 1), (["lint", tmp_path / "missing.stl"], 2)):
        res = stlc(*args)
        inproc = CliRunner().invoke(main, [str(a) for a in args])
        assert (res.returncode, inproc.exit_code) == (status, status), res.stderr
        assert res.stdout == inproc.stdout  # every byte, flushed
    # the caches are written by atexit functions: the second start finds them
    cache = tmp_path / "cache"
    first = stlc("lint", spec, env={"STLC_CACHE_DIR": str(cache)})
    assert first.returncode in (0, 1) and any(p.name.startswith("methods-") for p in cache.iterdir())
    probe = ("import json, sys; sys.argv = ['stlc', 'lint', sys.argv[1]]\n"
             "from stlc import methodcache\nimport stlc.dsl.ast\nprint(json.dumps(methodcache.stats))")
    again = subprocess.run([sys.executable, "-c", probe, str(spec)], capture_output=True, text=True, cwd=ROOT,
                           timeout=120, env={**os.environ, "PYTHONPATH": str(ROOT), "STLC_CACHE_DIR": str(cache)})
    assert json.loads(again.stdout)["misses"] == 0, again.stderr

