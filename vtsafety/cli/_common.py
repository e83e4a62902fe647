"""Shared command-line plumbing: consoles, error handling, exit codes.

Exit codes: 0 ok, 1 internal error, 2 usage/config/input error, 3 finished with failed samples,
130 interrupted.  Logs and progress go to stderr, results (paths, ``--json``) to stdout.
Command modules import numerical code lazily, inside the command, so that ``vts --help``,
``--version`` and ``vts config`` never trigger numba compilation.
"""

from __future__ import annotations

import functools
import os
import sys

import typer
from rich.console import Console

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_USAGE = 2
EXIT_FAILED_SAMPLES = 3
EXIT_INTERRUPTED = 130

err_console = Console(stderr=True, highlight=False, soft_wrap=True)


def is_interactive() -> bool:
    """True when stderr is a terminal and we are not in CI (rich progress is worth showing)."""
    if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
        return False
    return sys.stderr.isatty()


def fail(message: str, code: int = EXIT_USAGE) -> "typer.Exit":
    """Print one error line on stderr and return the ``typer.Exit`` to raise."""
    print_error(message)
    return typer.Exit(code)


def print_error(message: str) -> None:
    """Print ``error: <message>`` on stderr (message printed verbatim, never as rich markup)."""
    from rich.markup import escape

    err_console.print(f"[bold red]error:[/] {escape(message)}", markup=True, highlight=False)


def print_warning(message: str) -> None:
    """Print ``warning: <message>`` on stderr (message printed verbatim, never as rich markup)."""
    from rich.markup import escape

    err_console.print(f"[bold yellow]warning:[/] {escape(message)}", markup=True, highlight=False)


def split_list(values: list[str] | None) -> list[str]:
    """Values of a repeatable option that also takes comma lists: ``-i a,b -i c`` -> [a, b, c]."""
    out: list[str] = []
    for v in values or []:
        out.extend(part.strip() for part in v.split(",") if part.strip())
    return out


MIN_ADDRESS_SPACE = 2 * 2**30
"""Virtual memory below which the computing commands refuse to start (bytes).  numba's compiler,
HDF5 and BLAS reserve address space far beyond what they touch: on the quickstart study the
peak virtual size measured 0.55 GiB for sample, 0.71 GiB for simulate (0.88 GiB with --jobs 2),
0.51 GiB for evolve and 0.64 GiB for report (0.2-0.3 GiB resident); under ``ulimit -v`` of
0.3-0.7 GiB the libraries fail to load or to start a thread, in ways Python reports as a
traceback or not at all.  2 GiB leaves room for a paper-size study (evolve holds ~1 GiB)."""
COMPUTING_COMMANDS = frozenset({"sample", "simulate", "evolve", "report", "run", "contact"})


def check_address_space() -> None:
    """Refuse, with one line, an address-space limit (``ulimit -v``) too small to run at all."""
    import resource

    soft, _hard = resource.getrlimit(resource.RLIMIT_AS)
    if soft != resource.RLIM_INFINITY and soft < MIN_ADDRESS_SPACE:
        raise fail(f"the virtual memory limit (ulimit -v) is {soft / 2**20:.0f} MiB; vts needs at least "
                   f"{MIN_ADDRESS_SPACE / 2**30:.0f} GiB of address space (its resident memory is much smaller)",
                   EXIT_USAGE)


def _terminate(signum, frame):  # noqa: ARG001 - signal handler signature
    raise KeyboardInterrupt


def stop_on_sigterm() -> None:
    """Treat SIGTERM (what batch schedulers send) like Ctrl-C: the running command stops its
    worker pool, leaves its files resumable and exits 130.  Only in the main thread."""
    import signal
    import threading

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)


def handle_errors(func):
    """Turn :class:`~vtsafety.errors.VtsError` into one line + exit code, Ctrl-C and SIGTERM into 130."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        from vtsafety.errors import VtsError

        stop_on_sigterm()
        if func.__name__ in COMPUTING_COMMANDS:
            check_address_space()
        try:
            return func(*args, **kwargs)
        except VtsError as exc:
            raise fail(str(exc), exc.exit_code) from None
        except KeyboardInterrupt:
            raise fail("interrupted", EXIT_INTERRUPTED) from None
        except MemoryError:
            raise fail("out of memory (a memory limit such as ulimit -v, or the machine's memory); finished "
                       "outputs are kept, and a simulate run can continue with --resume", EXIT_USAGE) from None
        except (OSError, RuntimeError, ValueError) as exc:  # h5py reports failed writes as any of these
            from vtsafety.io.hdf5 import disk_full

            if disk_full(exc):
                where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
                why = getattr(exc, "strerror", None) or str(exc).splitlines()[0]
                raise fail(f"{where}disk full ({why}); finished outputs are kept, free some space and run again",
                           EXIT_USAGE) from None
            raise

    return wrapper
