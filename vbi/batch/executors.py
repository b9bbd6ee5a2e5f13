"""Where a study's batches run: one switch, the ``concurrent.futures`` interface behind it.

=====================  ===============================================================
``local``              a process pool of N workers on this machine (default: all cores),
                       BLAS threads capped to one per worker
``dask://HOST:PORT``   an existing Dask distributed scheduler (``Client.get_executor()``),
                       plain TCP
``dask+tls://H:PORT``  the same over TLS (:class:`TLSFiles`, or the ``distributed.comm.tls``
                       settings of the Dask configuration)
``dask-local``         a ``distributed.LocalCluster`` of N single-threaded worker processes
=====================  ===============================================================

A Dask scheduler must be trusted: Dask unpickles what it receives from the scheduler and its
workers, so whoever runs (or can pose as) the scheduler runs code in this process. Over plain
TCP anyone on the network path can; TLS with a CA of your own and client certificates
authenticates both ends. The address is checked in full (scheme, host name or IP address,
port 1-65535) before anything connects.

``local`` with one worker runs the batches in this process (no pool to start). Dask is an
optional extra (``pip install 'vbi-sim[dask]'``), imported only when asked for.

A local pool never outlives its batch: when the block that uses it raises (or is
interrupted), pending batches are cancelled and the worker processes terminated; and every
worker watches its batch parent (:func:`parent_alive`, twice a second) and exits by itself
once the parent is gone — killed, or a zombie — so that no worker is left holding the
parent's pipes.
"""

from __future__ import annotations

import contextlib
import ipaddress
import multiprocessing
import os
import re
import sys
import threading
import time
from collections.abc import Iterator
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from dataclasses import dataclass

from vbi.errors import InputError, Problem, UsageError, excerpt

__all__ = [
    "InlineExecutor",
    "Pool",
    "TLSFiles",
    "cap_blas_threads",
    "check_scheduler",
    "open_pool",
    "parent_alive",
    "parse_scheduler",
]

#: Seconds between a worker's looks at its batch parent.
WATCH_INTERVAL = 0.5

#: Environment variables that size the thread pools of BLAS/OpenMP libraries.
_THREAD_VARIABLES = (
    "OMP_NUM_THREADS",
    "OPENBLAS_NUM_THREADS",
    "MKL_NUM_THREADS",
    "BLIS_NUM_THREADS",
    "VECLIB_MAXIMUM_THREADS",
    "NUMEXPR_NUM_THREADS",
)

_LIMITS = []  # keeps the threadpoolctl limiter of this process alive


def cap_blas_threads() -> None:
    """Limit BLAS/OpenMP to one thread in this process (the pool's initializer)."""
    for name in _THREAD_VARIABLES:
        os.environ[name] = "1"
    from threadpoolctl import threadpool_limits

    _LIMITS.append(threadpool_limits(limits=1))


def _start_time(pid: int) -> str | None:
    """Start time of process ``pid`` (clock ticks since boot), None if unknown or gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            fields = f.read().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return fields[19] if len(fields) > 19 else None


def parent_alive(pid: int, start: str | None) -> bool:
    """Whether process ``pid`` (started at ``start``, see :func:`_start_time`) still runs.

    A zombie (dead, not yet reaped), a missing process and another process that took the
    pid over all count as gone. Without ``/proc`` (macOS), ``os.kill(pid, 0)`` decides.
    """
    if start is not None:
        try:
            with open(f"/proc/{pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except (OSError, IndexError):
            return False
        return fields[0] not in ("Z", "X", "x") and fields[19] == start
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _watch_parent(pid: int, start: str | None) -> None:
    while parent_alive(pid, start):
        time.sleep(WATCH_INTERVAL)
    os._exit(1)  # the batch parent is gone: nobody will read what this worker computes


def _init_worker(pid: int, start: str | None) -> None:
    """The pool's initializer: one BLAS thread, and a watchdog on the batch parent."""
    cap_blas_threads()
    threading.Thread(
        target=_watch_parent, args=(pid, start), name="vbi-parent-watch", daemon=True
    ).start()


def _terminate_workers(pool: ProcessPoolExecutor) -> None:
    """Cancel what is pending and end the pool's worker processes now."""
    pool.shutdown(wait=False, cancel_futures=True)
    processes = list((getattr(pool, "_processes", None) or {}).values())
    for process in processes:
        with contextlib.suppress(Exception):
            process.terminate()
    deadline = time.monotonic() + 5.0
    for process in processes:
        with contextlib.suppress(Exception):
            process.join(max(0.0, deadline - time.monotonic()))
            if process.is_alive():
                process.kill()
                process.join(1.0)


class InlineExecutor(Executor):
    """Runs each submitted call at once, in this process (one worker, nothing to start)."""

    def submit(self, fn, /, *args, **kwargs) -> Future:
        future: Future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except BaseException as exc:
            if isinstance(exc, KeyboardInterrupt | SystemExit):
                raise
            future.set_exception(exc)
        return future


@dataclass(frozen=True)
class Pool:
    """An open executor and what it is."""

    executor: Executor
    workers: int
    description: str


@dataclass(frozen=True)
class TLSFiles:
    """TLS files for a Dask scheduler (PEM): the CA that signed the scheduler's certificate,
    and this client's certificate and key (the key may be inside ``cert``)."""

    ca_file: str | None = None
    cert: str | None = None
    key: str | None = None

    def __bool__(self) -> bool:
        return any((self.ca_file, self.cert, self.key))


_LABEL = re.compile(r"(?!-)[A-Za-z0-9-]{1,63}(?<!-)")
_SCHEMES = {"dask://": "tcp", "dask+tls://": "tls"}
_EXPECTED = "expected local, dask-local, dask://HOST:PORT or dask+tls://HOST:PORT"


def _bad_scheduler(text: str, why: str) -> InputError:
    return UsageError(Problem("--scheduler", (), f"{why}; {_EXPECTED}, got {excerpt(text)}"))


def _check_host(text: str, host: str) -> str:
    """``host`` (a name, an IPv4 address or a bracketed IPv6 address) as written in a URL."""
    if host.startswith("[") and host.endswith("]"):
        try:
            ipaddress.IPv6Address(host[1:-1])
        except ValueError:
            raise _bad_scheduler(text, f"{host} is not an IPv6 address") from None
        return host
    with contextlib.suppress(ValueError):
        ipaddress.IPv4Address(host)
        return host
    if len(host) > 253 or not all(_LABEL.fullmatch(p) for p in host.rstrip(".").split(".")):
        raise _bad_scheduler(text, f"{host!r} is not a host name or IP address")
    return host


def parse_scheduler(text: str) -> tuple[str, str | None]:
    """``("local", None)``, ``("dask-local", None)`` or ``("dask", "tcp://HOST:PORT")``
    (``tls://`` for ``dask+tls://``); anything else is an :class:`InputError`."""
    if text in ("local", "dask-local"):
        return text, None
    prefix = next((p for p in _SCHEMES if text.startswith(p)), None)
    if prefix is None:
        raise _bad_scheduler(text, "unknown scheduler")
    scheme, address = _SCHEMES[prefix], text.removeprefix(prefix)
    host, sep, port = address.rpartition(":")
    if not sep or not host:
        raise _bad_scheduler(text, "no HOST:PORT")
    if not (port.isascii() and port.isdigit()) or not 1 <= int(port) <= 65535:
        raise _bad_scheduler(text, f"port {port!r} is not a number from 1 to 65535")
    host = _check_host(text, host)
    return "dask", f"{scheme}://{host}:{int(port)}"


def _security(distributed, address: str, tls: TLSFiles | None):
    """The ``distributed.Security`` of a connection to ``address``."""
    if not address.startswith("tls://"):
        if tls:
            raise UsageError(
                Problem(
                    "--tls-ca-file",
                    (),
                    "TLS files given for a plain TCP scheduler; write dask+tls://HOST:PORT",
                )
            )
        return None
    if not tls:
        return distributed.Security(require_encryption=True)  # the Dask configuration's
    for flag, name in (
        ("--tls-ca-file", tls.ca_file),
        ("--tls-cert", tls.cert),
        ("--tls-key", tls.key),
    ):
        if name is not None and not os.path.isfile(name):
            raise InputError(Problem(flag, (), f"file not found: {name}"))
    return distributed.Security(
        tls_ca_file=tls.ca_file,
        tls_client_cert=tls.cert,
        tls_client_key=tls.key,
        require_encryption=True,
    )


def _require_dask():
    try:
        import distributed
    except ImportError:
        raise InputError(
            Problem(
                "--scheduler",
                (),
                "Dask is not installed; the Dask schedulers need the dask extra: "
                "pip install 'vbi-sim[dask]'",
            )
        ) from None
    return distributed


def _process_context():
    """forkserver where it exists (no fork of a process with an open HDF5 file), else spawn."""
    if sys.platform != "win32" and "forkserver" in multiprocessing.get_all_start_methods():
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(["vbi.batch.worker", "vbi.simulate"])
        return ctx
    return multiprocessing.get_context("spawn")


def check_scheduler(scheduler: str, jobs: int | None, tls: TLSFiles | None = None) -> None:
    """Raise :class:`InputError` now if ``open_pool(scheduler, jobs, tls)`` would refuse
    them."""
    kind, address = parse_scheduler(scheduler)
    if jobs is not None and jobs < 1:
        raise UsageError(Problem("-j", (), f"must be a positive number of workers, got {jobs}"))
    if tls and kind != "dask":
        raise UsageError(Problem("--tls-ca-file", (), "TLS files are for dask+tls:// only"))
    if kind != "local":
        distributed = _require_dask()
        if address is not None:
            _security(distributed, address, tls)


@contextlib.contextmanager
def open_pool(
    scheduler: str = "local", jobs: int | None = None, tls: TLSFiles | None = None
) -> Iterator[Pool]:
    """An executor for ``scheduler`` with ``jobs`` workers (default: all cores).

    For ``dask://HOST:PORT`` the cluster decides the number of workers; ``jobs`` is ignored.
    ``tls`` are the TLS files of a ``dask+tls://`` scheduler.
    """
    check_scheduler(scheduler, jobs, tls)
    kind, address = parse_scheduler(scheduler)
    n = jobs or os.cpu_count() or 1
    if kind == "local":
        if n == 1:
            yield Pool(InlineExecutor(), 1, "1 worker (this process)")
            return
        parent = os.getpid()
        with ProcessPoolExecutor(
            max_workers=n,
            mp_context=_process_context(),
            initializer=_init_worker,
            initargs=(parent, _start_time(parent)),
        ) as pool:
            try:
                yield Pool(pool, n, f"{n} local worker processes")
            except BaseException:
                _terminate_workers(pool)
                raise
        return
    distributed = _require_dask()
    if kind == "dask-local":
        with (
            distributed.LocalCluster(
                n_workers=n,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=40,
            ) as cluster,
            distributed.Client(cluster) as client,
        ):
            yield Pool(client.get_executor(pure=False), n, f"Dask LocalCluster of {n} workers")
        return
    try:
        client = distributed.Client(
            address, timeout=10, security=_security(distributed, address, tls)
        )
    except (OSError, ValueError, TypeError) as exc:
        raise InputError(
            Problem("--scheduler", (), f"cannot reach the Dask scheduler at {address}: {exc}")
        ) from None
    with client:
        workers = len(client.scheduler_info().get("workers", {})) or 1
        yield Pool(
            client.get_executor(pure=False),
            workers,
            f"Dask scheduler {address} ({workers} workers)",
        )
