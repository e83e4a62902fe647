"""The one place that holds numba settings.

All numerical kernels use :func:`njit` from here, so that caching, fastmath and the error model
are set once.  ``NUMBA_CACHE_DIR`` gets a writable fallback before numba is imported, so that an
installation in a read-only location still caches compiled code.
"""

from __future__ import annotations

import os
import tempfile

if "NUMBA_CACHE_DIR" not in os.environ:
    _home_cache = os.path.join(os.path.expanduser("~"), ".cache", "vtsafety", "numba")
    try:
        os.makedirs(_home_cache, exist_ok=True)
        _probe = os.path.join(_home_cache, ".write-probe")
        with open(_probe, "w") as fh:
            fh.write("")
        os.remove(_probe)
        os.environ["NUMBA_CACHE_DIR"] = _home_cache
    except OSError:
        os.environ["NUMBA_CACHE_DIR"] = os.path.join(tempfile.gettempdir(), "vtsafety-numba")

import numba  # noqa: E402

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


__all__ = ["njit", "JIT_OPTIONS", "NO_REFCOUNT_KERNELS", "cache_is_warm"]
