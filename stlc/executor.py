"""The Dask executor of the long commands: a LocalCluster of N single-threaded worker processes
(closed after), or the existing cluster at an address: the one executor `stlc sweep` and
`stlc replay` both run on. Generic: it knows nothing of what runs on it. Dask is imported only when a cluster is opened.
"""

from __future__ import annotations

import logging
import warnings
from typing import Any

from stlc.cpus import cpus


class cluster:
    """``with cluster(workers, address) as client:`` a `distributed.Client` on a LocalCluster of
    `workers` processes (default: the cores), or on the running cluster at `address`."""

    def __init__(self, workers: int | None = None, address: str | None = None):
        self.workers, self.address = workers, address
        self.cluster: Any = None
        self.client: Any = None

    def __enter__(self) -> Any:
        from distributed import Client, LocalCluster

        if self.address is not None:
            self.client = connect(Client, self.address)
        else:
            # With the dashboard off the scheduler still serves its HTTP routes, on 8787 or, when a
            # cluster already holds that port, on another one, with a warning that is not the user's news.
            warnings.filterwarnings("ignore", message=r"Port \d+ is already in use")
            self.cluster = LocalCluster(  # type: ignore[no-untyped-call]
                n_workers=self.workers or cpus(), threads_per_worker=1, processes=True,
                dashboard_address=None, silence_logs=logging.CRITICAL, scheduler_kwargs={"dashboard": False})
            self.client = Client(self.cluster)  # type: ignore[no-untyped-call]
        return self.client

    def __exit__(self, *exc: object) -> None:
        # The shutdown chatter (connections closed while workers stop) is not the user's news.
        logging.getLogger("distributed").setLevel(logging.CRITICAL)
        try:
            if self.client is not None:
                self.client.close()
        finally:
            if self.cluster is not None:
                self.cluster.close()


def connect(client_type: Any, address: str) -> Any:
    """A Client of the scheduler at `address`; a ClusterError, never Dask's traceback, when there
    is none: a malformed address, nothing listening, or something that is not a Dask scheduler
    (whose first bytes Dask reads as a message length: an exabyte array, a MemoryError)."""
    from stlc.errors import ClusterError

    try:
        return client_type(address, timeout="20s")
    except MemoryError as exc:
        _close_half_made(exc, client_type)
        why = "what answers there does not speak Dask's protocol"
    except (OSError, ValueError, TypeError) as exc:  # TimeoutError and refused connections are OSErrors
        _close_half_made(exc, client_type)
        why = str(exc) or type(exc).__name__
    raise ClusterError(f"error: cannot connect to the Dask scheduler at {address!r}: {why} "
                       "(expected tcp://HOST:PORT of a running `dask scheduler`)")


def _close_half_made(exc: BaseException, client_type: Any) -> None:
    """Close the Client whose constructor raised `exc`, now, while its event loop still runs.
    Left to the garbage collector, its __del__ closes it later: at a collection inside another
    Client's constructor, a deadlock on the loop runner's lock (seen in the test suite), or at
    the interpreter's exit, a 40 s wait on a loop that has stopped."""
    tb = exc.__traceback__
    while tb is not None:
        made = tb.tb_frame.f_locals.get("self")
        if isinstance(made, client_type):
            try:
                made.close(timeout=5)
            except Exception:  # noqa: BLE001 - closing what never opened; the error to report is exc
                made.status = "closed"  # so its __del__ does nothing
            return
        tb = tb.tb_next


def worker_count(client: Any, asked: int | None) -> int:
    try:
        return len(client.scheduler_info().get("workers", {})) or (asked or 0)
    except Exception:  # the count is for the report, not worth a failed run
        return asked or 0
