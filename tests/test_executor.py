"""One Dask executor: `stlc sweep` and `stlc replay` both open their cluster through
`stlc.executor.cluster` (local by default, `--scheduler ADDRESS` otherwise)."""

from __future__ import annotations

from pathlib import Path

import pytest

from stlc import executor

ROOT = Path(__file__).resolve().parents[1]


class Opened(Exception):
    pass


@pytest.fixture
def opened(monkeypatch):
    """Every cluster opened is recorded as (workers, address), then refused (no cluster starts)."""
    seen: list[tuple[int | None, str | None]] = []

    def enter(self):
        seen.append((self.workers, self.address))
        raise Opened

    monkeypatch.setattr(executor.cluster, "__enter__", enter)
    return seen


def test_sweep_runs_on_the_executor(opened, tmp_path):
    from stlc.sweep.file import load_sweep
    from stlc.sweep.run import run_sweep

    path = tmp_path / "s.toml"
    path.write_text(f'spec = "{ROOT / "specs" / "paper.stl"}"\nplant = "{ROOT / "plants" / "microgrid.toml"}"\n'
                    '[options]\nverify = "none"\n[[axis]]\nkey = "eps"\nvalues = [0.0]\n', encoding="utf-8")
    with pytest.raises(Opened):
        run_sweep(load_sweep(path), tmp_path / "out", workers=3, scheduler="tcp://127.0.0.1:1")
    assert opened == [(3, "tcp://127.0.0.1:1")]


def test_replay_runs_on_the_executor(opened):
    pytest.importorskip("stlc.plant.operating_point")
    from stlc.replay.run import prepare, run_replay

    with pytest.raises(Opened):
        run_replay(prepare(ROOT / "tests" / "replay" / "data" / "tiny.toml"), workers=None)
    assert opened == [(None, None)]


# In a process of its own, with a deadline: the failure this guards against is a hang.
_PROBE = """
import gc, socket, sys, threading
from stlc import executor
from stlc.errors import ClusterError

srv = socket.socket()  # answers every connection with bytes that are not Dask's
srv.bind(("127.0.0.1", 0))
srv.listen()

def serve():
    while True:
        try:
            conn, _ = srv.accept()
        except OSError:
            return
        with conn:
            conn.sendall(b"HTTP/1.1 400 Bad Request\\r\\n\\r\\n" + b"\\xff" * 64)

threading.Thread(target=serve, daemon=True).start()
gc.set_threshold(20)  # collections at every turn, inside Dask's constructors too
for _ in range(5):
    for address in ("nonsense", "tcp://[::1", f"tcp://127.0.0.1:{srv.getsockname()[1]}"):
        try:
            with executor.cluster(address=address):
                print("connected?", address)
        except ClusterError as exc:
            print(exc.exit_code, exc)
print("threads", threading.active_count())
"""


def test_an_address_with_no_scheduler_is_a_clean_error():
    """Dask's own traceback before; a server that is not a scheduler made Dask allocate an
    exabyte for its 'message length', which the CLI reported as out of memory (exit 3); and the
    Client each failure left half-made was closed by the garbage collector, inside the next
    Client's constructor: an AssertionError, or a deadlock that hung the suite."""
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-c", _PROBE], cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 16 and lines[-1] == "threads 2", r.stdout + r.stderr  # no event loop left running
    for i, why in enumerate(["missing port number", "invalid address", "does not speak Dask's protocol"] * 5):
        assert lines[i].startswith("2 error: cannot connect to the Dask scheduler at ") and why in lines[i], lines[i]
    assert "Traceback" not in r.stderr


def test_the_cli_says_so_with_exit_2(tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "stlc", "sweep", "run", "sweeps/paper.toml", "-o", str(tmp_path / "r"),
                        "--scheduler", "nonsense"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2, r.stderr
    assert "cannot connect to the Dask scheduler at 'nonsense'" in r.stderr and "Traceback" not in r.stderr
