"""The one place that holds numba settings.

All numerical kernels use :func:`njit` from here, so that caching, fastmath and the error model
are set once.  ``NUMBA_CACHE_DIR`` gets a writable fallback before numba is imported, so that an
installation in a read-only location still caches compiled code, and a folder per version of the
package's sources (``src-<hash>``), so that code compiled from other sources never loads; the
first import of a new version removes old versions' folders beyond the most recently used few
(:func:`prune_cache`).
"""

from __future__ import annotations

import hashlib
import os
import tempfile


def _source_hash() -> str:
    """SHA-1 (12 hex digits) of every Python source of the package.

    numba's on-disk cache checks only the file a jitted function is defined in: code that a
    cached kernel inlines or calls from another file (e.g. a contact kernel from
    ``contact/points.py``) is not checked, and neither are the globals frozen into it.  After an
    upgrade in place, or on a machine that cached an older version at the same path, the old
    machine code would load silently.  Each version of the sources therefore gets its own cache
    folder."""
    root = os.path.dirname(os.path.abspath(__file__))
    digest = hashlib.sha1()
    for folder, dirs, files in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        for name in sorted(files):
            if name.endswith(".py"):
                path = os.path.join(folder, name)
                digest.update(os.path.relpath(path, root).encode())
                with open(path, "rb") as fh:
                    digest.update(fh.read())
    return digest.hexdigest()[:12]


SOURCE_HASH = _source_hash()


def _cache_dir() -> str:
    """``NUMBA_CACHE_DIR`` (or a writable default) with a folder per source version."""
    base = os.environ.get("NUMBA_CACHE_DIR")
    if base is None:
        base = os.path.join(os.path.expanduser("~"), ".cache", "vtsafety", "numba")
        try:
            os.makedirs(base, exist_ok=True)
            probe = os.path.join(base, ".write-probe")
            with open(probe, "w") as fh:
                fh.write("")
            os.remove(probe)
        except OSError:
            base = os.path.join(tempfile.gettempdir(), "vtsafety-numba")
    if os.path.basename(os.path.normpath(base)) == f"src-{SOURCE_HASH}":  # set so by a parent process
        return base
    folder = os.path.join(base, f"src-{SOURCE_HASH}")
    if not os.path.isdir(folder):  # the first import of these sources: drop old versions' code
        prune_cache(base, keep=KEEP_VERSIONS, min_age=PRUNE_AGE)
        try:
            os.makedirs(folder, exist_ok=True)
        except OSError:  # numba reports an unwritable cache itself
            pass
    return folder


#: source versions whose compiled code is kept in the cache folder (the most recently used)
KEEP_VERSIONS = 4
#: age (s) of its newest file below which a version's code is never removed: a study of an older
#: installation may still be running from it (if its code vanished, it would only recompile)
PRUNE_AGE = 86400.0


def prune_cache(base: str, keep: int = KEEP_VERSIONS, min_age: float = PRUNE_AGE) -> list[str]:
    """Remove the ``src-*`` folders of ``base`` beyond the ``keep`` most recently used ones whose
    newest file is older than ``min_age`` seconds; returns the folders removed.

    Each version of the sources compiles into its own folder (about 40 MB), so upgrades and edits
    would otherwise pile up.  Only folders named ``src-<12 hex digits>`` are touched: a
    ``NUMBA_CACHE_DIR`` shared with other projects keeps their caches."""
    import re
    import shutil
    import time

    try:
        names = [n for n in os.listdir(base) if re.fullmatch(r"src-[0-9a-f]{12}", n)]
    except OSError:
        return []

    def last_used(path: str) -> float:
        newest = os.path.getmtime(path)
        for folder, _, files in os.walk(path):
            for name in files:
                try:
                    newest = max(newest, os.path.getmtime(os.path.join(folder, name)))
                except OSError:
                    pass
        return newest

    ages = []
    for name in names:
        try:
            ages.append((last_used(os.path.join(base, name)), name))
        except OSError:
            continue
    ages.sort(reverse=True)
    now = time.time()
    removed = []
    for used, name in ages[keep:]:
        if now - used >= min_age:
            shutil.rmtree(os.path.join(base, name), ignore_errors=True)
            removed.append(name)
    return removed


# before numba is imported (it reads the variable once); worker processes inherit it
os.environ["NUMBA_CACHE_DIR"] = _cache_dir()

import numba  # noqa: E402

numba.config.CACHE_DIR = os.environ["NUMBA_CACHE_DIR"]  # also when numba was imported first

JIT_OPTIONS = {"cache": True, "fastmath": False, "error_model": "numpy", "nogil": True}

# No fastmath anywhere: numba optimises freshly compiled code and code loaded from its cache
# differently (cross-module inlining), and under fastmath flags (reassociation, fused
# multiply-add) that changes the last bits, so that a run in the parent process (compiled on
# the spot) and one in a worker (loaded from the cache) would differ.  IEEE arithmetic keeps
# every process bit-identical.


try:  # numba's private switch for code without reference counting
    from numba.core.cpu import CPUTargetOptions as _Options

    _NO_REFCOUNT = {"_nrt": False} if hasattr(_Options, "_nrt") else {}
except ImportError:  # pragma: no cover - other numba layouts
    _NO_REFCOUNT = {}
if not _NO_REFCOUNT:  # pragma: no cover - a numba without the switch: correct, but slower
    import warnings

    warnings.warn(
        f"numba {numba.__version__} has no '_nrt' option: the step kernels keep reference counting "
        "and a coupled run is about 20 % slower (see BENCHMARKS.md)",
        RuntimeWarning,
        stacklevel=2,
    )


#: Every dispatcher compiled without reference counting (``njit(refcount=False)``), for the check
#: that none of them returns an array (tests/test_no_refcount_kernels.py)
NO_REFCOUNT_KERNELS: list = []


def njit(*args, refcount: bool = True, **kwargs):
    """``numba.njit`` with the project's settings; use as ``@njit`` or ``@njit(inline=...)``.

    ``refcount=False`` compiles a kernel of the step loop without numba's reference counting
    (where numba offers it).  Such a kernel must not allocate or return arrays, nor call a plain
    ``@njit`` helper that allocates (numba compiles a callee with its first caller's flags); in
    exchange a call no longer pays an atomic increment and decrement for every array of the model
    NamedTuples it receives, which cost about 0.3 us per call of a track kernel (tens of
    arrays), more than the work of most of them.  tests/test_no_refcount_kernels.py checks all
    three rules; numba is pinned (pyproject.toml) to the range they were checked on.
    """
    options = dict(JIT_OPTIONS)
    if not refcount:
        options.update(_NO_REFCOUNT)
    options.update(kwargs)
    if args and callable(args[0]) and len(args) == 1:
        return _registered(numba.njit(**options)(args[0]), refcount)
    decorate = numba.njit(*args, **options)
    return lambda func: _registered(decorate(func), refcount)


def _registered(dispatcher, refcount: bool):
    if not refcount:
        NO_REFCOUNT_KERNELS.append(dispatcher)
    return dispatcher


def cache_is_warm(module: str, function: str) -> bool:
    """True when numba's on-disk cache holds compiled code of ``function`` of ``vtsafety.module``
    (e.g. ``"dynamics.kernel"``, ``"run_kernel"``); False on a first run, whose compilation takes
    about a minute.  Stale entries (after an upgrade) count as warm: numba recompiles them."""
    import glob

    package, _, leaf = module.rpartition(".")
    pattern = os.path.join(os.environ.get("NUMBA_CACHE_DIR", ""), f"{package or leaf}_*", f"{leaf}.{function}-*.nbi")
    return bool(glob.glob(pattern))


__all__ = ["njit", "JIT_OPTIONS", "NO_REFCOUNT_KERNELS", "SOURCE_HASH", "cache_is_warm", "prune_cache"]
