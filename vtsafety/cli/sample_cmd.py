"""``vts sample``: draw the representative points of a scenario; ``vts sample-show``: export one."""

from __future__ import annotations

import json
import time
import warnings
from pathlib import Path
from typing import Annotated, Optional

import typer

from vtsafety.cli._common import err_console, handle_errors


@handle_errors
def sample(
    config: Annotated[Path, typer.Argument(help="Scenario YAML file.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="Samples file to write (HDF5).")],
    points: Annotated[Optional[int], typer.Option("--points", "-n", min=2, help="Number of points (overrides the scenario).")] = None,
    method: Annotated[Optional[str], typer.Option("--method", help="sobol or mc (overrides the scenario).")] = None,
    seed: Annotated[Optional[int], typer.Option("--seed", min=0, help="Root seed (overrides the scenario).")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing output.")] = False,
    as_json: Annotated[bool, typer.Option("--json", help="Print a JSON summary on stdout.")] = False,
) -> None:
    """Validate a scenario, draw its representative points and their probabilities, write samples.h5."""
    from vtsafety.config import load_scenario
    from vtsafety.errors import ConfigError
    from vtsafety.io.hdf5 import check_output_path
    from vtsafety.samples import create_sample_set, write_samples

    if method is not None and method not in ("sobol", "mc"):
        raise ConfigError(f"--method must be 'sobol' or 'mc', got {method!r}")
    scenario = load_scenario(config)
    check_output_path(output, force=force, kind="samples")  # fail before any work
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        samples = create_sample_set(scenario, points=points, method=method, seed=seed)
    for w in caught:
        err_console.print(f"warning: {w.message}", markup=False, highlight=False)
    write_samples(samples, output, force=force)
    elapsed = time.perf_counter() - start
    summary = {
        "output": str(output),
        "method": samples.method,
        "synthesis": samples.synthesis,
        "points": samples.n_points,
        "probability_sum": float(samples.probability.sum()),
        "probability_rel_error": samples.probability_rel_error,
        "seed": int(samples.seed),  # a JSON integer (up to 128 bits: exact in Python and jq, not in JavaScript)
        "scenario_sha256": samples.sha256,
        "seconds": round(elapsed, 3),
        "dimensions": 8 + len(samples.parameter_names),
        "parameters": [{"name": n, "units": u, "min": float(samples.parameter_value[:, j].min()),
                        "max": float(samples.parameter_value[:, j].max())}
                       for j, (n, u) in enumerate(zip(samples.parameter_names, samples.parameter_units))],
    }
    if as_json:
        typer.echo(json.dumps(summary))
    else:
        err_console.print(
            f"{samples.n_points} {samples.method} points, sum P = {summary['probability_sum']:.12f}, "
            f"P_k rel. error ~ {samples.probability_rel_error:.3f} ({elapsed:.2f} s)",
            markup=False, highlight=False,
        )
        for p in summary["parameters"]:
            err_console.print(f"  {p['name']}: {p['min']:.6g} .. {p['max']:.6g} {p['units']}", markup=False, highlight=False)
        typer.echo(str(output))


@handle_errors
def sample_show(
    samples_file: Annotated[Path, typer.Argument(help="Samples file (HDF5) written by `vts sample`.")],
    point: Annotated[int, typer.Option("--point", "-k", min=0, help="Point / sample index k.")],
    csv: Annotated[Optional[Path], typer.Option("--csv", help="Write the CSV here (default: stdout).")] = None,
    start: Annotated[float, typer.Option("--start", help="First mileage [m].")] = 0.0,
    stop: Annotated[Optional[float], typer.Option("--stop", help="Last mileage [m] (default: the run length).")] = None,
    spacing: Annotated[Optional[float], typer.Option("--spacing", min=1e-3, help="Mileage step [m] (default: the scenario's).")] = None,
    force: Annotated[bool, typer.Option("--force", help="Overwrite an existing CSV.")] = False,
) -> None:
    """Export one sample's four irregularities and the rail-level inputs as CSV (values in mm)."""
    from vtsafety.errors import StoreError
    from vtsafety.samples import export_irregularity_csv, read_samples

    samples = read_samples(samples_file)
    if point >= samples.n_points:
        raise StoreError(f"{samples_file}: --point {point} is outside 0..{samples.n_points - 1}")
    if csv is not None and csv.exists() and not force:
        raise StoreError(f"{csv}: output exists; pass --force to overwrite it")
    text = export_irregularity_csv(samples, point, None, start=start, stop=stop, spacing=spacing)
    if csv is None:
        typer.echo(text, nl=False)
    else:
        tmp = csv.with_name(csv.name + ".partial")
        tmp.write_text(text)
        tmp.replace(csv)
        typer.echo(str(csv))



