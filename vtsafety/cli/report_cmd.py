"""``vts report``: tables, figures, verdicts and summary.json from an evolution file."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from vtsafety.cli._common import err_console, handle_errors
from vtsafety.cli._common import split_list as _split


@handle_errors
def report(
    evolution_file: Annotated[Path, typer.Argument(help="Evolution file (HDF5) from `vts evolve`.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Report directory to create.")],
    compare: Annotated[Optional[list[str]], typer.Option("--compare", help="Evolution file(s) of the same indices and speeds to compare CDFs with (repeat or comma list); with two or more, the paper's Fig. 12 layout: e.g. a Monte Carlo file as the input and PDEM files of 100, 500 and 1000 points to compare.")] = None,
    fmt: Annotated[str, typer.Option("--format", help="Page format: html or md.")] = "html",
    indices: Annotated[Optional[list[str]], typer.Option("--indices", "-i", help="Indices to report (comma list or repeated); default all.")] = None,
    speeds: Annotated[Optional[list[str]], typer.Option("--speeds", help="Speeds to report in km/h (comma list); default all.")] = None,
    section: Annotated[Optional[float], typer.Option("--section", help="Mileage of the CDF section in m (nearest stored position); default mid-range.")] = None,
    required: Annotated[Optional[float], typer.Option("--required-reliability", help="Probability required for a pass; default the scenario's evaluation.required_reliability (0.997).")] = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Tables and summary only (no matplotlib needed).")] = False,
    force: Annotated[bool, typer.Option("--force", help="Replace an existing report directory (only once the new one is complete).")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No verdict lines on stderr.")] = False,
) -> None:
    """Write a self-contained report directory: page, summary.json, CSV tables, PNG/SVG figures.

    Prints one verdict line per index and speed on stderr and the directory on stdout.
    Exit codes: 0 ok (whatever the verdicts), 2 bad input or option.
    """
    from vtsafety.errors import ConfigError
    from vtsafety.report.build import build_report, load_summary
    from vtsafety.report.render import verdict_line

    sp = _split(speeds)
    try:
        speed_values = [float(v) for v in sp] if sp else None
    except ValueError:
        raise ConfigError(f"[speeds] not a list of numbers (km/h): {','.join(sp)}") from None

    def log(msg: str) -> None:
        if not quiet:
            err_console.print(msg, markup=False, highlight=False)

    compare_files = [Path(p) for p in _split(compare)] or None
    out = build_report(
        evolution_file, output, compare=compare_files, fmt=fmt, force=force, indices=_split(indices) or None,
        speeds=speed_values, section=section, required_reliability=required, plots=not no_plots, log=log,
    )  # fmt: skip
    if not quiet:
        summary = load_summary(out)
        lim = {d["name"]: d["limit"]["text"] for d in summary["indices"]}
        for r in summary["results"]:
            err_console.print(verdict_line(r, summary, lim[r["index"]]), markup=False, highlight=False)
        for c in summary.get("comparisons") or ([summary["comparison"]] if summary.get("comparison") else []):
            for name, d in c["max_cdf_difference"].items():
                txt = "n/a" if d is None else f"{d:.4f}"
                err_console.print(f"compare {Path(c['path']).name} ({c['method']}, {c['points']} points) {name}: "
                                  f"max CDF difference {txt}", markup=False, highlight=False)
        err_console.print(f"overall: {summary['overall']['verdict'].upper()}", markup=False, highlight=False)
    typer.echo(str(out))
