"""What bench/startup.py and bench/traces.py share: the same command, timed on this checkout and on
a baseline commit (a detached `git worktree` of it), interleaved so both see the same load.

A run is a fresh `python -m stlc ...` process: wall time from spawn to exit, its CPU time (user +
system, of that child alone, from os.wait4) and its peak RSS (ru_maxrss). Medians over the
repeats. On a shared machine the wall time grows with the load (each process gets a share of
the cores); the CPU time much less, so it is what a run would take on an idle core, within the
cost of contended caches (for a single-threaded run; pyarrow's CSV reader uses two threads).

Both trees are byte-compiled first (`compile_bytecode`), as an installed package is: this
sandbox sets PYTHONDONTWRITEBYTECODE=1, under which every run would compile stlc's ~150
modules from source again (0.07-0.1 s CPU for a `stlc monitor`), a cost no user with a
`pip install` pays. `--no-bytecode` in the benches measures that case instead.
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# The last commit of main before issue 19's start-up and trace-file work.
BASELINE = "299a4b2"


@dataclass(frozen=True)
class Run:
    wall: float
    cpu: float
    rss_mb: float
    code: int
    stdout: str
    stderr: str


def baseline_tree(rev: str) -> Path:
    """A detached worktree of `rev` (reused when it exists); remove it with `git worktree remove`."""
    sha = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", rev], capture_output=True, text=True,
                         check=True).stdout.strip()
    tree = Path(tempfile.gettempdir()) / f"stlc-baseline-{sha}"
    if not (tree / "stlc").is_dir():
        subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", str(tree), sha], check=True,
                       capture_output=True)
    return tree


def compile_bytecode(tree: Path) -> None:
    """Write the .pyc files of tree/stlc (ignored by git), as `pip install` does: Python reads them
    even under PYTHONDONTWRITEBYTECODE; a source newer than its .pyc is compiled again, in memory."""
    subprocess.run([sys.executable, "-m", "compileall", "-q", str(tree / "stlc")], check=True, capture_output=True)


def remove_bytecode(tree: Path) -> None:
    """Remove tree/stlc's .pyc files: each run then compiles the modules it imports from source."""
    for cache in (tree / "stlc").rglob("__pycache__"):
        for pyc in cache.glob("*.pyc"):
            pyc.unlink()


def prepare(trees: dict[str, Path], bytecode: bool) -> str:
    """Byte-compile (or strip) every tree the same way; the line to print about it."""
    for tree in trees.values():
        (compile_bytecode if bytecode else remove_bytecode)(tree)
    env = "PYTHONDONTWRITEBYTECODE=1" if os.environ.get("PYTHONDONTWRITEBYTECODE") else "bytecode writes allowed"
    return (f"# stlc byte-compiled in every tree first, as an install is ({env})" if bytecode else
            f"# --no-bytecode: stlc's .pyc files removed from every tree ({env}: "
            f"{'each run compiles from source' if 'DONT' in env else 'the first run writes them'})")


def remove_tree(tree: Path) -> None:
    subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(tree)], capture_output=True)


def run(tree: Path, args: list[str], cwd: Path | None = None) -> Run:
    """`python -m stlc ARGS` with `tree` first on the path (`python ARGS` when ARGS starts with '-c')."""
    env = dict(os.environ, PYTHONPATH=str(tree))
    with tempfile.TemporaryFile() as out, tempfile.TemporaryFile() as err:
        start = time.perf_counter()
        cmd = [sys.executable, *args] if args[:1] == ["-c"] else [sys.executable, "-m", "stlc", *args]
        proc = subprocess.Popen(cmd, stdout=out, stderr=err, env=env,
                                cwd=cwd or tree)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        return Run(wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024, proc.returncode, out.read().decode(), err.read().decode())


def interleaved(trees: dict[str, Path], args: list[str], repeats: int, ok: tuple[int, ...] = (0, 1)
                ) -> dict[str, list[Run]]:
    """Each tree's runs of the same command, alternating (A B A B ...) so that both meet the same load."""
    runs: dict[str, list[Run]] = {name: [] for name in trees}
    for _ in range(repeats):
        for name, tree in trees.items():
            r = run(tree, args)
            if r.code not in ok:
                raise SystemExit(f"{name}: stlc {' '.join(args)} exited {r.code}:\n{r.stderr[-2000:]}")
            runs[name].append(r)
    return runs


def instructions(tree: Path, args: list[str]) -> float:
    """Instructions (millions) one `python -m stlc ARGS` executes, counted by valgrind's
    cachegrind after a warm-up run: a figure the machine's load does not move (about 1.2 G
    per second of CPU on this VM, idle), for comparing two trees on a loaded machine."""
    run(tree, args)  # warm: byte-code and stlc's caches written, as for every run after the first
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [sys.executable, *args] if args[:1] == ["-c"] else [sys.executable, "-m", "stlc", *args]
    res = subprocess.run(["valgrind", "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null", *cmd],
                         capture_output=True, text=True, env=env, cwd=tree, timeout=1200)
    for line in res.stderr.splitlines():
        if "I   refs:" in line or "I refs:" in line:
            return int(line.split(":")[1].replace(",", "").strip()) / 1e6
    raise SystemExit(f"no instruction count from valgrind:\n{res.stderr[-2000:]}")


def median(values: list[float]) -> float:
    return statistics.median(values)


def machine() -> str:
    import platform

    return (f"{platform.machine()}, {os.cpu_count()} cores (shared), Python {platform.python_version()}, "
            f"{platform.system()} {platform.release()}, load average {os.getloadavg()[0]:.1f}")
