"""The report of a study: evolution.h5 -> tables, figures, verdicts, summary.json.

``build_report`` writes the report directory (``docs/report-format.md``).  Heavy modules
(h5py, matplotlib) load on first use, so importing :mod:`vtsafety.report` is cheap.
"""

from __future__ import annotations

__all__ = ["PAPER_LEVELS", "build_report", "load_summary", "read_evolution", "schema_path", "verdict"]

_WHERE = {
    "PAPER_LEVELS": "vtsafety.report.build",
    "build_report": "vtsafety.report.build",
    "load_summary": "vtsafety.report.build",
    "read_evolution": "vtsafety.report.data",
    "verdict": "vtsafety.report.analysis",
}


def schema_path():
    """Path of the JSON Schema of ``summary.json``."""
    from pathlib import Path

    return Path(__file__).with_name("summary.schema.json")


def __getattr__(name):
    if name in _WHERE:
        import importlib

        return getattr(importlib.import_module(_WHERE[name]), name)
    raise AttributeError(f"module 'vtsafety.report' has no attribute {name!r}")


from vtsafety._callable import make_callable  # noqa: E402

make_callable(__name__, "report")  # vts.report(...) is the API step even once this package is imported
