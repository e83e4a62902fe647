"""HDF5 conventions shared by every vtsafety file.

Every file has, on its root group:

* ``vts_kind`` — ``samples``, ``histories`` or ``evolution`` (files of the wrong kind are refused);
* ``vts_format`` — layout version (int);
* ``complete`` — True only once the writer finished; a file killed mid-write says False;
* provenance: ``vts_version``, ``created`` (UTC ISO 8601), ``host``, ``scenario_sha256``,
  ``seed`` (string: 128-bit seeds do not fit an HDF5 integer), and the scenario itself as the
  string dataset ``/scenario_yaml``.

Every dataset has ``units`` and ``description`` attributes, the description also as CF's
``long_name``; axes are HDF5 dimension scales so that xarray / h5netcdf open the files with named
dimensions.

Integrity (root attribute ``checksums``): every dataset of fixed-size values is chunked with
HDF5's Fletcher-32 filter, which HDF5 verifies on every chunk it reads; every text dataset of
variable length (names, units, the scenario) carries the SHA-256 of its content as attribute
``sha256``.  :func:`open_input` verifies all of them, except the bulk datasets above
:data:`EAGER_VERIFY_BYTES`, which are verified chunk by chunk as they are read; a failed check is
the one-line error "damaged ... file: dataset X".  Datasets created empty to be filled later
(the histories, their status) get their file space at creation (early allocation, fill values
written), so that filling them overwrites space the file already owns and a full disk cannot
strike in the middle of a run of uncompressed output.

Outputs that are written in one go go through :func:`atomic_output`: the data goes to
``NAME.partial`` in the same directory, is marked complete, closed and then renamed onto the final
name, so an existing output is never damaged by a failed or interrupted run.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import hashlib
import os
import socket
from pathlib import Path
from typing import Iterator, Sequence

import h5py
import numpy as np

from vtsafety import __version__
from vtsafety.errors import StoreError

FORMAT_VERSION = 2
"""Layout version written now.  2: histories.h5 states how its extremes were taken (attribute
``extremes``: at every time step of the evaluation signals) and evolution.h5 counts failed
samples as exceedance (``failure_treatment``, ``failed_count``, ``point_reason``).  Version 1 files
are read (the report marks what they lack); newer ones are refused."""
KINDS = ("samples", "histories", "evolution")
STRING_DTYPE = h5py.string_dtype(encoding="utf-8")
CHECKSUMS = "fletcher32 on fixed-size datasets, sha256 attribute on variable-length text"
"""Root attribute ``checksums`` of files written with integrity checks (files without it are read
unchecked: they predate the checks)."""
EAGER_VERIFY_BYTES = 16 * 2**20
"""Datasets up to this size are read and verified when a file is opened; larger ones as they are read."""
DISK_FULL_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG)


def sha256_text(text: str) -> str:
    """SHA-256 hex digest of a text (the scenario hash recorded in every file)."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def file_locking() -> bool | None:
    """HDF5 file locking as set by ``VTS_HDF5_LOCKING`` (``0``/``false`` disables it).

    Some network file systems refuse HDF5's locks (errno 37); users there set
    ``VTS_HDF5_LOCKING=false`` (or the HDF5 variable ``HDF5_USE_FILE_LOCKING=FALSE``).
    """
    value = os.environ.get("VTS_HDF5_LOCKING")
    if value is None:
        return None
    return value.strip().lower() not in ("0", "false", "no", "off")


def _open(path: Path, mode: str, cls: type = h5py.File) -> h5py.File:
    """Open with the project's settings.

    Files opened for writing get no raw-data chunk cache: every write then reaches the disk inside
    the call that makes it, so that a failure (a full disk) raises there.  With a cache the chunk
    would be written later, at a flush or when a handle is garbage-collected, and HDF5 2.0 crashes
    the process (segmentation fault) when it fails to write a cached chunk it is closing.
    """
    kwargs = {} if mode == "r" else {"rdcc_nbytes": 0}
    locking = file_locking()
    if locking is not None:
        kwargs["locking"] = locking
    return cls(path, mode, **kwargs)


def check_free_space(path: str | os.PathLike, expected_bytes: int) -> None:
    """Refuse to start when the output's file system has less room than ``expected_bytes``.

    A full disk destroys an open HDF5 file; checking first costs nothing.
    """
    import shutil

    parent = Path(path).parent if str(Path(path).parent) else Path(".")
    free = shutil.disk_usage(parent).free
    if expected_bytes > free:
        raise StoreError(
            f"{path}: needs about {expected_bytes / 2**20:.1f} MiB but only {free / 2**20:.1f} MiB are free on that disk"
        )


def _kind_of(path: Path) -> str | None:
    """The ``vts_kind`` of an existing file, or None when it is not a readable vtsafety file."""
    try:
        with _open(path, "r") as f:
            found = f.attrs.get("vts_kind")
    except Exception:  # noqa: BLE001 - anything unreadable is "not ours"
        return None
    if isinstance(found, bytes):
        found = found.decode(errors="replace")
    return str(found) if found is not None else None


def check_output_path(path: str | os.PathLike, *, force: bool, kind: str | None = None) -> Path:
    """Validate an output location before any work starts.

    Raises :class:`StoreError` when the file exists and ``force`` is false, when ``force`` would
    replace a file that is not a vtsafety file of ``kind`` (``--force`` replaces only what vts
    made), when the directory does not exist or is not writable, or when the path is a directory.
    """
    path = Path(path)
    if path.is_dir():
        raise StoreError(f"{path}: output path is a directory, expected a file name")
    if path.exists() and not force:
        raise StoreError(f"{path}: output exists; pass --force to overwrite it")
    if path.exists() and kind is not None:
        found = _kind_of(path)
        if found != kind:
            what = f"a vtsafety {found} file" if found else "not a (readable) vtsafety file"
            raise StoreError(f"{path}: exists and is {what}; --force replaces only a {kind} file that vts "
                             "wrote, so move or remove this one yourself")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise StoreError(f"{path}: output directory {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise StoreError(f"{path}: output directory {parent} is not writable")
    return path


def write_provenance(f: h5py.File, *, kind: str, scenario_yaml: str, seed: int | str | None) -> None:
    """Write kind, format, provenance attributes and the scenario text on the root group."""
    if kind not in KINDS:
        raise ValueError(f"unknown file kind {kind!r}")
    f.attrs["vts_kind"] = kind
    f.attrs["vts_format"] = FORMAT_VERSION
    f.attrs["complete"] = False
    f.attrs["vts_version"] = __version__
    f.attrs["created"] = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    f.attrs["host"] = socket.gethostname()
    f.attrs["scenario_sha256"] = sha256_text(scenario_yaml)
    f.attrs["seed"] = "" if seed is None else str(seed)
    f.attrs["checksums"] = CHECKSUMS
    ds = f.create_dataset("scenario_yaml", data=scenario_yaml, dtype=STRING_DTYPE)
    ds.attrs["units"] = ""
    ds.attrs["description"] = ds.attrs["long_name"] = "The fully resolved scenario this file was produced from (YAML text)"
    ds.attrs["sha256"] = content_sha256(ds)


def _variable_length(dtype: np.dtype) -> bool:
    return h5py.check_vlen_dtype(dtype) is not None or dtype.kind == "O"


def content_sha256(ds: h5py.Dataset) -> str:
    """SHA-256 of a dataset's content: shape, then each value (text as UTF-8, NUL-separated;
    numbers as little-endian bytes), so that the digest does not depend on the storage layout."""
    h = hashlib.sha256(repr(ds.shape).encode())
    if _variable_length(ds.dtype) or ds.dtype.kind == "S":
        values = ds.asstr()[()] if ds.dtype.kind in "OS" else ds[()]
        for value in np.asarray(values, dtype=object).ravel():
            h.update(str(value).encode("utf-8") + b"\0")
    else:
        h.update(np.ascontiguousarray(ds[()]).astype(ds.dtype.newbyteorder("<"), copy=False).tobytes())
    return h.hexdigest()


def _create(group: h5py.Group, name: str, data=None, *, shape=None, dtype=None, chunks=None, fillvalue=None,
            compression: str | None = None) -> h5py.Dataset:
    """Create a dataset with its integrity check (see the module notes)."""
    kwargs: dict = {}
    if compression:
        kwargs.update(compression=compression, shuffle=True)
    if data is not None:
        text = isinstance(data, str)
        data = data if text else np.asarray(data)
        if text or _variable_length(data.dtype) or data.ndim == 0 or data.size == 0:
            # text, scalars and empty arrays cannot carry a chunk filter: their content hash instead
            ds = group.create_dataset(name, data=data, dtype=STRING_DTYPE if text else None)
            ds.attrs["sha256"] = content_sha256(ds)
            return ds
        return group.create_dataset(name, data=data, chunks=chunks or True, fletcher32=True, **kwargs)
    dt = np.dtype(dtype)
    if _variable_length(dt) or not shape or 0 in shape:
        raise ValueError(f"{name}: datasets filled later must hold fixed-size values")
    dcpl = None
    if not compression:  # file space owned from the start: filling it cannot run out of disk
        dcpl = h5py.h5p.create(h5py.h5p.DATASET_CREATE)
        dcpl.set_alloc_time(h5py.h5d.ALLOC_TIME_EARLY)
    return group.create_dataset(name, shape=shape, dtype=dt, chunks=chunks or True, fillvalue=fillvalue,
                                fletcher32=True, dcpl=dcpl, **kwargs)


def add_dimension(
    group: h5py.Group, name: str, values: np.ndarray, *, units: str, description: str
) -> h5py.Dataset:
    """Create a coordinate dataset ``name`` and make it a dimension scale called ``name``."""
    ds = _create(group, name, np.asarray(values))
    ds.attrs["units"] = units
    ds.attrs["description"] = ds.attrs["long_name"] = description
    ds.make_scale(name)
    return ds


def add_dataset(
    group: h5py.Group,
    name: str,
    data: np.ndarray | None = None,
    *,
    units: str,
    description: str,
    dims: Sequence[str],
    shape: tuple[int, ...] | None = None,
    dtype=None,
    chunks=None,
    fillvalue=None,
    compression: str | None = None,
) -> h5py.Dataset:
    """Create a dataset with units, description and named dimensions.

    ``dims`` names one existing dimension scale (a dataset in ``group`` or the root) per axis;
    an axis with no scale gets only a label.
    """
    ds = _create(group, name, data, shape=shape, dtype=dtype, chunks=chunks, fillvalue=fillvalue,
                 compression=compression)
    if len(dims) != ds.ndim:
        raise ValueError(f"{name}: {len(dims)} dims for a {ds.ndim}-d dataset")
    ds.attrs["units"] = units
    ds.attrs["description"] = ds.attrs["long_name"] = description
    root = group.file
    for axis, dim in enumerate(dims):
        ds.dims[axis].label = dim
        scale = group.get(dim) if dim in group else root.get(dim)
        if isinstance(scale, h5py.Dataset) and scale.is_scale:
            ds.dims[axis].attach_scale(scale)
    return ds


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


@contextlib.contextmanager
def exclusive(path: str | os.PathLike) -> Iterator[None]:
    """Hold ``NAME.lock`` beside an output while a command writes it.

    A second command on the same output is refused with one line while the first one's process
    lives (same host); a lock left by a process that died is taken over.  The lock file holds
    ``pid host``.
    """
    path = Path(path)
    lock = path.with_name(path.name + ".lock")
    me = f"{os.getpid()} {socket.gethostname()}"
    for _ in range(3):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                pid_text, _, host = lock.read_text(encoding="utf-8").partition(" ")
                pid = int(pid_text)
            except (OSError, ValueError):
                pid, host = -1, ""
            if pid == os.getpid() and host.strip() == socket.gethostname():
                yield  # this process holds it already (an outer stage of the same command)
                return
            if host.strip() == socket.gethostname() and pid > 0 and pid != os.getpid() and not _pid_alive(pid):
                with contextlib.suppress(OSError):
                    lock.unlink()  # its process died: take over
                continue
            who = f"process {pid} on {host.strip()}" if pid > 0 else "another process"
            raise StoreError(f"{path}: {who} is writing this output (lock {lock.name}); wait for it, or "
                             "remove the lock if that process is gone") from None
        else:
            with os.fdopen(fd, "w", encoding="utf-8") as fh:
                fh.write(me)
            break
    else:
        raise StoreError(f"{path}: cannot take the lock {lock.name}")
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            if lock.read_text(encoding="utf-8") == me:
                lock.unlink()


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, *, force: bool, kind: str | None = None) -> Iterator[h5py.File]:
    """Write an HDF5 file under a unique temporary name and rename it onto ``path`` only on success.

    The output is locked (:func:`exclusive`) meanwhile.  On any exception the temporary file is
    removed and an existing ``path`` is left untouched.  The writer must call
    :func:`write_provenance`; ``complete`` is set to True here.
    """
    path = check_output_path(path, force=force, kind=kind)
    with exclusive(path):
        partial = path.with_name(f".{path.name}.{os.getpid()}.partial")
        try:
            f = _open(partial, "w")
        except OSError as exc:
            raise StoreError(f"{path}: cannot create output ({exc})") from None
        try:
            yield f
            try:
                f.attrs["complete"] = True
                f.flush()
                f.close()
            except (OSError, RuntimeError, ValueError) as exc:
                raise write_failed(path, exc) from None
            if path.exists() and not force:  # re-checked: something may have created it meanwhile
                raise StoreError(f"{path}: output exists; pass --force to replace it")
            os.replace(partial, path)
        except BaseException as exc:
            with contextlib.suppress(Exception):
                f.close()
            with contextlib.suppress(OSError):
                partial.unlink()
            if isinstance(exc, Exception) and disk_full(exc):  # h5py: OSError, RuntimeError or ValueError
                raise write_failed(path, exc) from None
            raise


def disk_full(exc: BaseException) -> bool:
    """True when ``exc`` says the disk (or the user's quota, or the file size limit) is full.

    h5py reports a failed write as an OSError, RuntimeError or ValueError whose text carries
    HDF5's ``errno = 28``.  The chain of exceptions is searched: after a failed write HDF5's next call
    (closing the file) often fails with an internal message that hides the first."""
    seen = 0
    while exc is not None and seen < 16:
        if isinstance(exc, OSError) and exc.errno in DISK_FULL_ERRNOS:
            return True
        text = str(exc)
        if any(f"errno = {code}," in text or os.strerror(code) in text for code in DISK_FULL_ERRNOS):
            return True
        exc = exc.__cause__ or exc.__context__
        seen += 1
    return False


def write_failed(path: str | os.PathLike, exc: BaseException) -> StoreError:
    """The one-line error for a failed write of ``path``."""
    if disk_full(exc):
        return StoreError(f"{path}: disk full ({_first_line(exc)}); free some space and run again")
    return StoreError(f"{path}: cannot write ({_first_line(exc)})")


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


def _damaged(filename: str, name: str, why: str) -> StoreError:
    return StoreError(f"{filename}: damaged file: dataset {name} {why}")


class _CheckedDataset(h5py.Dataset):
    """A dataset whose failed reads (Fletcher-32 mismatch, broken chunk index) are a StoreError."""

    def __getitem__(self, args, new_dtype=None):
        try:
            return super().__getitem__(args, new_dtype=new_dtype)
        except (OSError, RuntimeError) as exc:
            raise _damaged(self.file.filename, self.name, f"cannot be read ({_first_line(exc)})") from None


def _checked_item(group: h5py.Group, name):
    try:
        obj = h5py.Group.__getitem__(group, name)
    except (OSError, RuntimeError, KeyError) as exc:
        if isinstance(exc, KeyError) and not (isinstance(name, str) and h5py.Group.__contains__(group, name)):
            raise
        raise _damaged(group.file.filename, f"{group.name.rstrip('/')}/{name}",
                       f"cannot be opened ({_first_line(exc)})") from None
    if isinstance(obj, h5py.Dataset):
        return _CheckedDataset(obj.id)
    if isinstance(obj, h5py.Group):
        return _CheckedGroup(obj.id)
    return obj


class _CheckedGroup(h5py.Group):
    def __getitem__(self, name):
        return _checked_item(self, name)


class CheckedFile(h5py.File):
    """An HDF5 file whose datasets turn failed integrity checks into one-line StoreErrors."""

    def __getitem__(self, name):
        return _checked_item(self, name)


def verify(f: h5py.File, path: str | os.PathLike, skip: Sequence[str] = ()) -> None:
    """Check every dataset's checksum (the bulk ones above EAGER_VERIFY_BYTES, and those named in
    ``skip``, are left to their reads).

    Files written before the checks (no ``checksums`` attribute) pass unchecked.
    """
    if "checksums" not in f.attrs:
        return
    problems: list[StoreError] = []

    def visit(name: str, obj) -> None:
        if problems or not isinstance(obj, h5py.Dataset) or name in skip:
            return
        try:
            stored = obj.attrs.get("sha256")
            if stored is not None:
                if isinstance(stored, bytes):
                    stored = stored.decode()
                if content_sha256(obj) != str(stored):
                    problems.append(_damaged(str(path), obj.name, "does not match its SHA-256"))
            elif obj.fletcher32:
                if obj.size * obj.dtype.itemsize <= EAGER_VERIFY_BYTES:
                    obj[()]  # HDF5 verifies each chunk's Fletcher-32 as it reads it
            else:
                problems.append(_damaged(str(path), obj.name, "carries no checksum"))
        except (OSError, RuntimeError, ValueError, UnicodeDecodeError) as exc:
            problems.append(_damaged(str(path), obj.name, f"cannot be read ({_first_line(exc)})"))

    try:
        h5py.File.visititems(f, visit)
    except (OSError, RuntimeError, KeyError) as exc:
        raise StoreError(f"{path}: damaged file: its structure cannot be read ({_first_line(exc)})") from None
    if problems:
        raise problems[0]


def _open_or_refuse(path: Path, mode: str) -> CheckedFile:
    """A :class:`CheckedFile`, or the one-line StoreError for a file HDF5 cannot open."""
    try:
        return _open(path, mode, CheckedFile)
    except OSError as exc:
        reason = "not an HDF5 file" if not h5py.is_hdf5(path) else f"unreadable HDF5 file ({_first_line(exc)})"
        raise StoreError(f"{path}: {reason}") from None


def open_checked(path: str | os.PathLike, mode: str = "r", skip: Sequence[str] = ()) -> CheckedFile:
    """Open a vtsafety file (``r`` or ``r+``) with checked reads and verify it (but ``skip``)."""
    f = _open_or_refuse(Path(path), mode)
    try:
        verify(f, path, skip)
    except BaseException:
        f.close()
        raise
    return f


def create_file(path: str | os.PathLike) -> h5py.File:
    """Create (truncate) an HDF5 file for writing, with the settings of :func:`_open`."""
    return _open(Path(path), "w")


def open_input(path: str | os.PathLike, *, kind: str, require_complete: bool = True) -> h5py.File:
    """Open a vtsafety HDF5 file for reading and check that it is of the expected kind.

    Raises :class:`StoreError` with one clear line for a missing file, a file that is not HDF5 or
    is corrupt, a file of another kind, or an incomplete file (when ``require_complete``).
    """
    path = Path(path)
    if not path.exists():
        raise StoreError(f"{path}: no such file")
    if path.is_dir():
        raise StoreError(f"{path}: is a directory, expected a {kind} file")
    f = _open_or_refuse(path, "r")
    try:
        try:
            found = f.attrs.get("vts_kind")
            complete = bool(f.attrs.get("complete", False))
        except (KeyError, OSError, RuntimeError, ValueError) as exc:
            raise StoreError(f"{path}: damaged HDF5 file ({exc})") from None
        if isinstance(found, bytes):
            found = found.decode()
        if found is None:
            raise StoreError(f"{path}: not a vtsafety file (no vts_kind attribute)")
        if found != kind:
            raise StoreError(f"{path}: is a {found} file, expected a {kind} file")
        version = f.attrs.get("vts_format")
        try:
            version = int(version)
        except (TypeError, ValueError):
            raise StoreError(f"{path}: damaged {kind} file (vts_format {version!r} is not a layout version)") from None
        if version > FORMAT_VERSION or version < 1:
            raise StoreError(f"{path}: {kind} file of layout version {version}; this vtsafety reads versions 1 "
                             f"to {FORMAT_VERSION} (a newer vtsafety wrote it?)")
        if require_complete and not complete:
            raise StoreError(f"{path}: incomplete {kind} file (the run that wrote it did not finish)")
        verify(f, path)
    except BaseException:
        f.close()
        raise
    return f


def read_scenario_yaml(f: h5py.File) -> str:
    """The scenario YAML text stored in a vtsafety file."""
    raw = f["scenario_yaml"][()]
    return raw.decode("utf-8") if isinstance(raw, bytes) else str(raw)


__all__ = [
    "FORMAT_VERSION",
    "STRING_DTYPE",
    "KINDS",
    "add_dataset",
    "add_dimension",
    "atomic_output",
    "check_free_space",
    "check_output_path",
    "content_sha256",
    "create_file",
    "disk_full",
    "file_locking",
    "open_checked",
    "open_input",
    "read_scenario_yaml",
    "sha256_text",
    "verify",
    "write_failed",
    "write_provenance",
]
