"""Exception hierarchy of vtsafety.

Every error a user can cause derives from :class:`VtsError`; the command-line layer turns them
into one clear line on stderr and a documented exit code, never a traceback.
"""

from __future__ import annotations


class VtsError(Exception):
    """Base class of all vtsafety errors that a user can cause or act on."""

    exit_code = 1


class ConfigError(VtsError, ValueError):
    """A scenario or option is invalid.

    Typical causes: unknown key, wrong type, value out of range, unknown named choice
    (spectrum, profile, limiter), contradictory options, missing input file.  The message is
    located, e.g. ``[vehicle -> primary -> kpz] must be > 0``.
    """

    exit_code = 2


class StoreError(VtsError):
    """An HDF5 input or output file cannot be used.

    Typical causes: file missing, not an HDF5 file, truncated or corrupt, a file of the wrong
    kind (a histories file given where samples are expected), an incomplete file, an existing
    output that would be overwritten without ``--force``, an unwritable location.
    """

    exit_code = 2
