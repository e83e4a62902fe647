"""Progress reporting: rich bar on a terminal, plain parseable lines in CI and pipes (stderr)."""

from __future__ import annotations

import contextlib
import time
from typing import Callable, Iterator

from vtsafety.cli._common import err_console, is_interactive


@contextlib.contextmanager
def progress_reporter(label: str, *, quiet: bool = False, every_s: float = 30.0, every_fraction: float = 0.1,
                      unit: str | None = None) -> Iterator[Callable[[int, int, int], None]]:
    """Yield a callback ``(done, total, failed)``.

    On an interactive terminal it drives a rich progress bar with rate and ETA; otherwise it
    prints ``<label>: done/total (pct %), failed F, R/s, ETA Ts`` (``ETA unknown`` before the
    first item is done) at most every ``every_s`` seconds or ``every_fraction`` of the work, and
    once at the end.  Rates count from the first call with done = 0 (work starting, e.g. after
    compiling), not from entering the context.  With ``unit`` (work that
    cannot fail, e.g. ``"point-index evolutions"``) the failure count is left out.
    """
    if quiet:
        yield lambda done, total, failed: None
        return
    clock = {"t0": time.perf_counter()}  # reset by the first call with done = 0
    if is_interactive():
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

        columns = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                   TextColumn("failed {task.fields[failed]}"), TextColumn("{task.fields[rate]}"),
                   TimeElapsedColumn(), TimeRemainingColumn()]
        if unit:
            del columns[3]
        with Progress(*columns, console=err_console, redirect_stdout=False, redirect_stderr=False) as bar:
            task = bar.add_task(label, total=None, failed=0, rate="")

            def update(done: int, total: int, failed: int) -> None:
                if done == 0:  # work starts now (after any compiling): rates count from here
                    clock["t0"] = time.perf_counter()
                    bar.reset(task, total=total, failed=failed, rate="")
                    return
                elapsed = max(time.perf_counter() - clock["t0"], 1e-9)
                bar.update(task, completed=done, total=total, failed=failed, rate=f"{done / elapsed:.2f}/s")

            yield update
        return

    state = {"last_t": -1e9, "last_frac": -1.0, "done": 0, "total": 0, "failed": 0}

    def line(done: int, total: int, failed: int) -> None:
        elapsed = time.perf_counter() - clock["t0"]
        rate = done / elapsed if elapsed > 0 else 0.0
        pct = 100.0 * done / total if total else 100.0
        what = f" {unit}" if unit else f", failed {failed}"
        pace = f"{rate:.3g}/s, ETA {(total - done) / rate:.0f} s" if rate > 0 else "ETA unknown"
        err_console.print(f"{label}: {done}/{total} ({pct:.0f} %){what}, {pace}", markup=False, highlight=False)

    def update(done: int, total: int, failed: int) -> None:
        if done == 0:
            clock["t0"] = time.perf_counter()
        state.update(done=done, total=total, failed=failed)
        now = time.perf_counter()
        frac = done / total if total else 1.0
        if now - state["last_t"] >= every_s or frac - state["last_frac"] >= every_fraction:
            state["last_t"], state["last_frac"] = now, frac
            line(done, total, failed)

    yield update
    if state["total"] and state["last_frac"] < 1.0:
        line(state["done"], state["total"], state["failed"])
